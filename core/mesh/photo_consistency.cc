#include "core/mesh/photo_consistency.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "core/mesh/oriented_epipole.h"
#include "core/mesh/triangle_homography.h"

namespace sv::mesh {
namespace {

// Bilinear grey level at (x, y) (pixel centres at integers), or nullopt outside the image.
std::optional<double> Sample(const cv::Mat& g, double x, double y) {
  if (!(x >= 0 && y >= 0 && x <= g.cols - 1 && y <= g.rows - 1)) return std::nullopt;
  const int x0 = std::min(int(x), g.cols - 2 < 0 ? 0 : g.cols - 2);
  const int y0 = std::min(int(y), g.rows - 2 < 0 ? 0 : g.rows - 2);
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = g.ptr<uchar>(y0);
  const uchar* r1 = g.ptr<uchar>(std::min(y0 + 1, g.rows - 1));
  const int x1 = std::min(x0 + 1, g.cols - 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
}

}  // namespace

TriangleConsistency ScoreTriangleConsistency(const ViewTessellation& tess, const cv::Mat& grey_v,
                                             const std::vector<ConsistencyPartner>& partners,
                                             const ConsistencyOptions& options) {
  TriangleConsistency out;
  out.weight.assign(tess.triangles.size(), 1.0f);
  if (grey_v.empty() || grey_v.type() != CV_8U) return out;
  struct Epi {
    Eigen::Vector3d in_v, in_w;
    Eigen::Matrix3d F_v_from_w;
  };
  std::vector<Epi> epi;
  for (const auto& p : partners)
    epi.push_back(
        {NovelCentreInSrc(p.F_w_from_v), SrcCentreInNovel(p.F_w_from_v), p.F_w_from_v.transpose()});
  std::vector<double> a, b;
  for (size_t t = 0; t < tess.triangles.size(); ++t) {
    const auto& tri = tess.triangles[t];
    std::array<Eigen::Vector2d, 3> xv;
    for (int k = 0; k < 3; ++k)
      xv[k] = tess.vertices[size_t(tri.v[k])].x_in_src;
    const double area = 0.5 * std::abs(Orient2d(xv[0], xv[1], xv[2]));
    // Barycentric grid with about max_samples points strictly inside (0.5 px step at least).
    const int n =
        std::clamp(int(std::sqrt(2.0 * std::min<double>(options.max_samples, area))), 2, 64);
    double best = -1.0;
    for (size_t p = 0; p < partners.size(); ++p) {
      const auto& part = partners[p];
      if (part.grey.empty()) continue;
      std::array<Eigen::Vector2d, 3> xw;
      bool all = true;
      for (int k = 0; k < 3 && all; ++k) {
        const auto& x = part.x_in_w[size_t(tri.v[k])];
        all = x.has_value();
        if (all) xw[k] = *x;
      }
      if (!all) continue;
      // w_from_v: "dst" = this view, "src" = the partner (triangle_homography.h).
      const auto H = TriangleSrcFromDst(xv, xw, epi[p].in_v, epi[p].in_w, &epi[p].F_v_from_w);
      if (!H) continue;
      a.clear();
      b.clear();
      for (int i = 1; i < n; ++i)
        for (int j = 1; i + j < n; ++j) {
          const double u = double(i) / n, w = double(j) / n;
          const Eigen::Vector2d x = xv[0] + u * (xv[1] - xv[0]) + w * (xv[2] - xv[0]);
          const Eigen::Vector3d y = H->src_from_dst * x.homogeneous();
          if (!(y.z() > 0)) continue;
          const auto gv = Sample(grey_v, x.x(), x.y());
          const auto gw = Sample(part.grey, y.x() / y.z(), y.y() / y.z());
          if (!gv || !gw) continue;
          a.push_back(*gv);
          b.push_back(*gw);
        }
      if (int(a.size()) < options.min_samples) continue;
      double ma = 0, mb = 0;
      for (size_t i = 0; i < a.size(); ++i)
        ma += a[i], mb += b[i];
      ma /= double(a.size());
      mb /= double(b.size());
      double d = 0;
      for (size_t i = 0; i < a.size(); ++i)
        d += std::abs((a[i] - ma) - (b[i] - mb));
      d /= double(a.size());
      best = std::max(best, std::exp(-(d / options.tau_grey) * (d / options.tau_grey)));
    }
    if (best < 0) continue;
    ++out.scored;
    if (best < 0.5) ++out.inconsistent;
    out.weight[t] = float(options.floor_weight + (1.0 - options.floor_weight) * best);
  }
  return out;
}

}  // namespace sv::mesh
