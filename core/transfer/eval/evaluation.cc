#include "core/transfer/eval/evaluation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/geometry/bundle.h"
#include "core/geometry/projective.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/vgg/vgg_text.h"

namespace sv::eval {
namespace {

std::string Name(int i) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%03d", i + 1);
  return buf;
}

}  // namespace

// The tables through core/vgg's strict readers (row positions matter: row k of nview-corners is
// scene point k), the image sizes from the image headers.
VggEvaluationSet LoadVggEvaluationSet(const std::filesystem::path& dir) {
  VggEvaluationSet set;
  const vgg::MatchTable nview = vgg::ReadMatchTable(dir / "2D" / "nview-corners", "corner");
  if (nview.rows.empty()) throw InputError((dir / "2D/nview-corners").string() + ": empty");
  for (size_t i = 0; i < nview.columns; ++i) {
    const auto cpath = dir / "2D" / (Name(static_cast<int>(i)) + ".corners");
    const vgg::NumberTable corners = vgg::ReadNumberTable(cpath, 2, "x y");
    SceneView view;
    view.image = "images/" + Name(static_cast<int>(i)) + ".jpg";
    int w = 0, h = 0;
    for (const char* ext : {".jpg", ".png", ".pgm"}) {
      const auto img = dir / "images" / (Name(static_cast<int>(i)) + ext);
      if (std::filesystem::exists(img) && ReadImageSize(img, &w, &h)) break;
    }
    view.width = w;
    view.height = h;
    for (size_t k = 0; k < nview.rows.size(); ++k) {
      const auto idx = nview.rows[k][i];
      if (!idx) continue;
      if (*idx >= static_cast<std::int64_t>(corners.rows.size()))
        throw InputError((dir / "2D/nview-corners").string() + ": row " + std::to_string(k) +
                         ": corner index " + std::to_string(*idx) + " out of range");
      const auto& c = corners.rows[static_cast<size_t>(*idx)];
      view.points.push_back({static_cast<PointId>(k), c[0], c[1]});
    }
    if (w == 0) {
      // No image: a frame that holds every point.
      double mx = 0, my = 0;
      for (const auto& p : view.points) {
        mx = std::max(mx, p.x);
        my = std::max(my, p.y);
      }
      view.width = static_cast<int>(mx) + 2;
      view.height = static_cast<int>(my) + 2;
    }
    set.scene.views.push_back(std::move(view));
    const auto ppath = dir / "2D" / (Name(static_cast<int>(i)) + ".P");
    const vgg::NumberTable P = vgg::ReadNumberTable(ppath, 4, "a 3x4 camera matrix");
    if (P.rows.size() != 3 || P.columns != 4)
      throw InputError(ppath.string() + ": not a 3x4 matrix");
    Matrix34d M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        M(r, c) = P.rows[size_t(r)][size_t(c)];
    set.P_true.push_back(M);
  }
  set.scene.name = dir.filename().string();
  return set;
}

Eigen::Vector4d TriangulateKnown(std::span<const Matrix34d> P, std::span<const Eigen::Vector2d> x) {
  // Condition: normalize each camera's image by a similarity around its observation.
  std::vector<Matrix34d> Pn(P.size());
  std::vector<Eigen::Vector2d> zero(P.size(), Eigen::Vector2d::Zero());
  BundleProblem prob;
  for (size_t i = 0; i < P.size(); ++i) {
    Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
    T(0, 2) = -x[i].x();
    T(1, 2) = -x[i].y();
    Pn[i] = T * P[i];
    Pn[i] /= Pn[i].norm();
    prob.cameras.push_back(P[i] / P[i].norm());
    prob.observations.push_back({static_cast<int>(i), 0, x[i]});
  }
  prob.points = {TriangulateLinear(Pn, zero)};
  prob.camera_fixed.assign(P.size(), 1);
  SolveBundle(prob);
  return prob.points[0];
}

Eigen::Vector2d OracleTransfer(std::span<const Matrix34d> P_src,
                               std::span<const Eigen::Vector2d> x_src, const Matrix34d& P_novel) {
  const Eigen::Vector4d X = TriangulateKnown(P_src, x_src);
  const Eigen::Vector3d y = P_novel * X;
  return y.head<2>() / y.z();
}

ErrorStats Stats(std::vector<double> e) {
  ErrorStats s;
  s.n = e.size();
  if (e.empty()) return s;
  std::sort(e.begin(), e.end());
  auto q = [&](double f) {
    const double pos = f * (e.size() - 1);
    const size_t i = static_cast<size_t>(pos);
    const double t = pos - i;
    return i + 1 < e.size() ? e[i] * (1 - t) + e[i + 1] * t : e[i];
  };
  s.median = q(0.5);
  s.p90 = q(0.9);
  double sum = 0, ss = 0;
  for (double v : e) {
    sum += v;
    ss += v * v;
  }
  s.mean = sum / e.size();
  s.rms = std::sqrt(ss / e.size());
  s.max = e.back();
  return s;
}

}  // namespace sv::eval
