#include "core/views/view_seeds.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/geometry/bundle.h"
#include "core/geometry/projective.h"
#include "core/pipeline/novel_view.h"
#include "core/transfer/transfer.h"
#include "core/util/error.h"

namespace sv::views {
namespace {

struct SeedPoint {
  PointId id = 0;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
};

Eigen::Vector2d ScaledPoint(const SceneView& v, const ViewPoint& p, int W, int H) {
  return (ScaledFromOriginal(v.width, v.height, W, H) * Eigen::Vector3d(p.x, p.y, 1.0))
      .hnormalized();
}

// Ids of the points that views a and b both see and their pair does not call outliers.
std::vector<PointId> PairInliers(const Scene& scene, const SceneGeometry& g, int a, int b) {
  std::vector<PointId> out;
  const PairGeometry* p = g.FindPair(a, b);
  if (p && p->has_fundamental) {
    for (const PairPoint& q : p->points)
      if (q.inlier) out.push_back(q.id);
    return out;
  }
  return scene.SharedPoints(size_t(a), size_t(b));
}

bool InsideWithMargin(const Eigen::Vector2d& x, int W, int H, double margin) {
  return x.x() >= -0.5 - margin * W && x.x() <= W - 0.5 + margin * W &&
         x.y() >= -0.5 - margin * H && x.y() <= H - 0.5 + margin * H;
}

nlohmann::json SeedsJson(const std::vector<SeedPoint>& seeds) {
  nlohmann::json list = nlohmann::json::array();
  for (const SeedPoint& s : seeds)
    list.push_back({{"id", s.id}, {"x", s.x.x()}, {"y", s.x.y()}});
  return list;
}

// 3-D points for the one-camera check: the calibration's metric points when there is one, else
// the projective reconstruction of the pair (a, b).
std::map<PointId, Eigen::Vector4d> CheckPoints(const SceneGeometry& g,
                                               const SelfCalibration* calibration, int a, int b) {
  std::map<PointId, Eigen::Vector4d> out;
  if (calibration && calibration->ok) {
    for (const auto& [id, X] : calibration->points)
      out[id] = X.homogeneous();
    return out;
  }
  const PairGeometry* p = g.FindPair(a, b);
  if (p && p->HasReconstruction())
    for (size_t k = 0; k < p->points.size(); ++k)
      if (p->points[k].inlier) out[p->points[k].id] = p->X[k];
  return out;
}

nlohmann::json OneCameraReport(const std::map<PointId, Eigen::Vector4d>& points,
                               const std::vector<SeedPoint>& seeds, double noise_px, bool* valid) {
  std::vector<Eigen::Vector4d> X;
  std::vector<Eigen::Vector2d> x;
  for (const SeedPoint& s : seeds)
    if (auto it = points.find(s.id); it != points.end()) {
      X.push_back(it->second);
      x.push_back(s.x);
    }
  const OneCameraFit fit = FitOneCamera(X, x);
  *valid = fit.ok && fit.rms_px <= 3.0 * std::max(noise_px, 0.05);
  if (!fit.ok) return {{"ok", false}, {"points", fit.points}};
  return {{"ok", true}, {"points", fit.points}, {"rms_px", fit.rms_px}, {"max_px", fit.max_px}};
}

// The noise scale of the used pairs (px), for judging the one-camera residual.
double PairNoise(const SceneGeometry& g, const std::vector<int>& views) {
  double s = 0.0;
  for (size_t a = 0; a < views.size(); ++a)
    for (size_t b = a + 1; b < views.size(); ++b)
      if (const PairGeometry* p = g.FindPair(views[a], views[b]); p && p->has_fundamental)
        s = std::max(s, p->sigma_px);
  return s;
}

void RequireSeeds(const std::vector<SeedPoint>& seeds, const std::string& what) {
  if (int(seeds.size()) < kMinSeedsResection)
    throw GeometryError("view: " + what + " gives " + std::to_string(seeds.size()) +
                            " seed point(s); at least " + std::to_string(kMinSeedsResection) +
                            " are needed to specify a view",
                        "view");
}

Eigen::Matrix3d Interpolate(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb, double t) {
  const Eigen::AngleAxisd rel(Rb * Ra.transpose());
  return Eigen::AngleAxisd(t * rel.angle(), rel.axis()).toRotationMatrix() * Ra;
}

// K of a calibrated view in pixels of the requested size.
Eigen::Matrix3d ScaledK(const SceneView& v, const MetricCamera& c, int W, int H) {
  return ScaledFromOriginal(v.width, v.height, W, H) * c.K();
}

const CalibratedView& Calibrated(const SelfCalibration& c, int view, const std::string& field) {
  const CalibratedView* cv = c.Find(view);
  if (!cv)
    throw GeometryError("view: view " + std::to_string(view) +
                            " is not among the self-calibrated views " +
                            nlohmann::json(c.views).dump() + " (the request's sources)",
                        field);
  return *cv;
}

std::string Fixed(double v, int digits = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Seitz-Dyer view morphing of the seeds (header): returns the seeds, fills the report's
// "rectification" and the virtual camera.
std::vector<SeedPoint> RectifiedSeeds(const ViewContext& ctx, const SelfCalibration& calib,
                                      const BetweenSpec& b, int W, int H, nlohmann::json* report,
                                      MetricCamera* virtual_camera) {
  const Scene& scene = ctx.scene;
  const MetricCamera& ci = Calibrated(calib, b.i, "view.between[0]").camera;
  const MetricCamera& cj = Calibrated(calib, b.j, "view.between[1]").camera;
  const SceneView& vi = scene.views[size_t(b.i)];
  const SceneView& vj = scene.views[size_t(b.j)];
  const Eigen::Matrix3d Ki = ScaledK(vi, ci, W, H), Kj = ScaledK(vj, cj, W, H);
  const Eigen::Vector3d Ci = ci.Center(), Cj = cj.Center();
  const std::string pair = "views " + std::to_string(b.i) + " and " + std::to_string(b.j);
  const auto refuse = [&](const std::string& why) {
    throw GeometryError(
        "view: " + pair + " cannot be rectified: " + why + "; use \"method\": \"direct\"",
        "view.method");
  };
  if ((Cj - Ci).norm() < 1e-9 * calib.unit)
    refuse("the two cameras share one centre (no baseline)");
  // The rectified frame: x along the baseline, y as close as possible to the views' mean down
  // axis, z forward.
  const Eigen::Vector3d ex = (Cj - Ci).normalized();
  const Eigen::Vector3d down = (ci.R.row(1) + cj.R.row(1)).transpose().normalized();
  const Eigen::Vector3d forward = (ci.R.row(2) + cj.R.row(2)).transpose();
  Eigen::Vector3d x = ex;
  Eigen::Vector3d z = x.cross(down);
  if (z.norm() < 1e-6) refuse("the baseline is parallel to the views' vertical axis");
  if (z.dot(forward) < 0) {
    x = -ex;
    z = x.cross(down);
  }
  z.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_rect;
  R_rect.row(0) = x.transpose();
  R_rect.row(1) = y.transpose();
  R_rect.row(2) = z.transpose();
  const double f_rect = std::sqrt(Ki(0, 0) * Kj(0, 0));
  Eigen::Matrix3d K_rect;
  K_rect << f_rect, 0, (W - 1) / 2.0, 0, f_rect, (H - 1) / 2.0, 0, 0, 1;
  const Eigen::Matrix3d Hi = K_rect * R_rect * ci.R.transpose() * Ki.inverse();
  const Eigen::Matrix3d Hj = K_rect * R_rect * cj.R.transpose() * Kj.inverse();

  // Every part of both images must stay in front of the rectified plane: the line where the
  // prewarp sends pixels to infinity passes through the epipole, so an epipole inside an image
  // always crosses it.
  const std::array<Eigen::Vector3d, 4> corners = {
      Eigen::Vector3d(-0.5, -0.5, 1), Eigen::Vector3d(W - 0.5, -0.5, 1),
      Eigen::Vector3d(-0.5, H - 0.5, 1), Eigen::Vector3d(W - 0.5, H - 0.5, 1)};
  for (const auto& [view, Hv, K, Rv, C_other] :
       {std::tuple{b.i, Hi, Ki, ci.R, Cj}, std::tuple{b.j, Hj, Kj, cj.R, Ci}}) {
    bool crosses = false;
    for (const auto& c : corners)
      crosses = crosses || !((Hv * c).z() > 0);
    if (!crosses) continue;
    const Eigen::Vector3d e = K * Rv * (C_other - (view == b.i ? Ci : Cj));
    std::string where;
    if (std::abs(e.z()) > 1e-12) {
      const Eigen::Vector2d ep = e.hnormalized();
      const bool inside =
          ep.x() >= -0.5 && ep.x() <= W - 0.5 && ep.y() >= -0.5 && ep.y() <= H - 0.5;
      where = " (the epipole, the image of view " + std::to_string(view == b.i ? b.j : b.i) +
              "'s centre, is at (" + Fixed(ep.x()) + ", " + Fixed(ep.y()) + ")" +
              (inside ? ", inside the image" : "") + ")";
    }
    refuse("view " + std::to_string(view) +
           " has an epipole inside or too close to its image, so no parallel view of it exists" +
           where);
  }
  // Mirror: a prewarp that flips an image, or rectified x of one view decreasing with the other's.
  const auto jacobian_det = [&](const Eigen::Matrix3d& Hv) {
    const Eigen::Vector3d c((W - 1) / 2.0, (H - 1) / 2.0, 1.0);
    const Eigen::Vector3d h = Hv * c;
    Eigen::Matrix2d J;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d d = Hv.col(k);
      J.col(k) = (d.head<2>() * h.z() - h.head<2>() * d.z()) / (h.z() * h.z());
    }
    return J.determinant();
  };
  if (jacobian_det(Hi) <= 0 || jacobian_det(Hj) <= 0)
    refuse("the rectification mirrors an image (the views face opposite ways along the baseline)");

  const std::vector<PointId> ids = PairInliers(scene, ctx.geometry, b.i, b.j);
  std::vector<Eigen::Vector2d> ri, rj;
  std::vector<PointId> kept_ids;
  for (PointId id : ids) {
    const auto a = vi.FindPoint(id), c = vj.FindPoint(id);
    if (!a || !c) continue;
    const Eigen::Vector3d hi = Hi * ScaledPoint(vi, vi.points[*a], W, H).homogeneous();
    const Eigen::Vector3d hj = Hj * ScaledPoint(vj, vj.points[*c], W, H).homogeneous();
    if (!(hi.z() > 0) || !(hj.z() > 0)) continue;
    ri.push_back(hi.hnormalized());
    rj.push_back(hj.hnormalized());
    kept_ids.push_back(id);
  }
  if (ri.size() < 6) refuse("fewer than 6 of their shared points rectify");
  // Row alignment and the x relation x_j ~ a x_i + b y_i + c (a <= 0: mirrored).
  double y_sq = 0.0;
  Eigen::MatrixXd A(ri.size(), 3);
  Eigen::VectorXd bx(ri.size());
  for (size_t k = 0; k < ri.size(); ++k) {
    y_sq += (ri[k].y() - rj[k].y()) * (ri[k].y() - rj[k].y());
    A.row(long(k)) << ri[k].x(), ri[k].y(), 1.0;
    bx(long(k)) = rj[k].x();
  }
  const double y_rms = std::sqrt(y_sq / double(ri.size()));
  const Eigen::Vector3d fit = A.colPivHouseholderQr().solve(bx);
  if (fit(0) <= 0) refuse("the rectified views are mirrored (x of one decreases with the other's)");
  const double scale = double(W) / vi.width;
  const double tolerance = std::max(2.0, 5.0 * PairNoise(ctx.geometry, {b.i, b.j}) * scale);
  if (y_rms > tolerance)
    refuse("the self-calibration does not align their rows (" + Fixed(y_rms, 2) +
           " px RMS, accepted " + Fixed(tolerance, 2) + ")");

  // The virtual camera at t: centre on the baseline, rotation and focal length interpolated.
  const double t = b.t;
  Eigen::Matrix3d Kt = Ki;
  Kt(0, 0) = std::pow(Ki(0, 0), 1.0 - t) * std::pow(Kj(0, 0), t);
  Kt(1, 1) = std::pow(Ki(1, 1), 1.0 - t) * std::pow(Kj(1, 1), t);
  Kt.block<2, 1>(0, 2) = (1.0 - t) * Ki.block<2, 1>(0, 2) + t * Kj.block<2, 1>(0, 2);
  const Eigen::Matrix3d Rt = Interpolate(ci.R, cj.R, t);
  const Eigen::Matrix3d Ht = Kt * Rt * R_rect.transpose() * K_rect.inverse();
  std::vector<SeedPoint> seeds;
  for (size_t k = 0; k < ri.size(); ++k) {
    const Eigen::Vector2d xr = (1.0 - t) * ri[k] + t * rj[k];
    const Eigen::Vector3d h = Ht * xr.homogeneous();
    if (!(h.z() > 0)) continue;  // Behind the virtual camera.
    seeds.push_back({kept_ids[k], h.hnormalized()});
  }
  virtual_camera->R = Rt;
  virtual_camera->t = -Rt * ((1.0 - t) * Ci + t * Cj);
  virtual_camera->focal_px = Kt(0, 0);
  virtual_camera->principal_point = Kt.block<2, 1>(0, 2);
  virtual_camera->width = W;
  virtual_camera->height = H;
  (*report)["rectification"] = {{"row_rms_px", y_rms},
                                {"x_scale", fit(0)},
                                {"points", ri.size()},
                                {"frame", "quasi-Euclidean (self-calibrated rotations, one K)"}};
  return seeds;
}

std::vector<SeedPoint> DirectSeeds(const Scene& scene, const SceneGeometry& g,
                                   const std::vector<std::pair<int, double>>& weights, int W,
                                   int H) {
  // The points every weighted view sees, inliers of each pair among them.
  std::set<PointId> ids;
  bool first = true;
  for (size_t a = 0; a < weights.size(); ++a)
    for (size_t b = a + 1; b < weights.size(); ++b) {
      const auto v = PairInliers(scene, g, weights[a].first, weights[b].first);
      std::set<PointId> s(v.begin(), v.end());
      if (first) {
        ids = std::move(s);
        first = false;
      } else {
        std::set<PointId> both;
        std::set_intersection(ids.begin(), ids.end(), s.begin(), s.end(),
                              std::inserter(both, both.begin()));
        ids = std::move(both);
      }
    }
  if (weights.size() == 1) {
    for (const ViewPoint& p : scene.views[size_t(weights[0].first)].points)
      ids.insert(p.id);
  }
  std::vector<SeedPoint> seeds;
  for (PointId id : ids) {
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    bool all = true;
    for (const auto& [v, w] : weights) {
      const SceneView& sv = scene.views[size_t(v)];
      const auto k = sv.FindPoint(id);
      if (!k) {
        all = false;
        break;
      }
      x += w * ScaledPoint(sv, sv.points[*k], W, H);
    }
    if (all) seeds.push_back({id, x});
  }
  return seeds;
}

// Points two of `views` see (what their pairs can transfer).
std::set<PointId> Transferable(const Scene& scene, const std::vector<int>& views) {
  std::map<PointId, int> count;
  for (int v : views)
    for (const ViewPoint& p : scene.views[size_t(v)].points)
      ++count[p.id];
  std::set<PointId> out;
  for (const auto& [id, n] : count)
    if (n >= 2) out.insert(id);
  return out;
}

void Finish(ViewSeeds* out, const ViewContext& ctx, std::vector<SeedPoint> seeds,
            const std::optional<std::string>& method, const SelfCalibration* calib, int check_a,
            int check_b, const std::string& what) {
  // Seeds far outside the frame say nothing about the view and a seeds document refuses them.
  std::vector<SeedPoint> kept;
  for (const SeedPoint& s : seeds)
    if (InsideWithMargin(s.x, out->width, out->height, kInterpolatedSeedMargin)) kept.push_back(s);
  std::sort(kept.begin(), kept.end(),
            [](const SeedPoint& a, const SeedPoint& b) { return a.id < b.id; });
  RequireSeeds(kept, what);
  out->document = {{"width", out->width},
                   {"height", out->height},
                   {"seeds", SeedsJson(kept)},
                   {"sources", out->sources}};
  if (method) out->document["method"] = *method;
  bool valid = false;
  const double noise = PairNoise(ctx.geometry, out->sources) * double(out->width) /
                       ctx.scene.views[size_t(out->sources[0])].width;
  out->report["one_camera"] =
      OneCameraReport(CheckPoints(ctx.geometry, calib, check_a, check_b), kept, noise, &valid);
  out->report["physically_valid"] = valid;
  out->report["seeds"] = kept.size();
  out->report["sources"] = out->sources;
  out->report["width"] = out->width;
  out->report["height"] = out->height;
  if (!out->report.contains("warnings")) out->report["warnings"] = nlohmann::json::array();
}

}  // namespace

OneCameraFit FitOneCamera(const std::vector<Eigen::Vector4d>& X,
                          const std::vector<Eigen::Vector2d>& x) {
  OneCameraFit fit;
  fit.points = int(X.size());
  if (X.size() < 6) return fit;
  const Eigen::Matrix3d T = NormalizingTransform(x);
  std::vector<Eigen::Vector2d> xn(x.size());
  for (size_t k = 0; k < x.size(); ++k)
    xn[k] = (T * x[k].homogeneous()).hnormalized();
  const auto Pn = ResectDlt(X, xn);
  if (!Pn) return fit;
  BundleProblem p;
  p.cameras = {*Pn};
  p.camera_weight = {1.0 / T(0, 0)};  // Residuals in pixels.
  p.points = X;
  p.point_fixed.assign(X.size(), 1);
  for (size_t k = 0; k < X.size(); ++k)
    p.observations.push_back({0, int(k), xn[k]});
  BundleOptions o;
  o.max_iterations = 50;
  SolveBundle(p, o);
  fit.P = T.inverse() * p.cameras[0];
  double sq = 0.0;
  for (size_t k = 0; k < X.size(); ++k) {
    const Eigen::Vector3d h = fit.P * X[k];
    const double e = (h.hnormalized() - x[k]).norm();
    sq += e * e;
    fit.max_px = std::max(fit.max_px, e);
  }
  fit.rms_px = std::sqrt(sq / double(X.size()));
  fit.ok = std::isfinite(fit.rms_px);
  return fit;
}

std::shared_ptr<const SelfCalibration> RequestCalibration(const ViewContext& ctx,
                                                          const ViewRequest& request) {
  auto c = ctx.calibrations.Get(ctx.scene, ctx.geometry,
                                request.sources ? *request.sources : std::vector<int>{});
  if (!c->ok)
    throw GeometryError(
        std::string("view: a \"") + ViewFormName(request.view) +
            "\" view needs the scene's self-calibration, which failed: " + c->reason,
        "view");
  return c;
}

MetricCamera NovelCamera(const Scene& scene, const SelfCalibration& calib, const ViewSpec& spec,
                         int W, int H) {
  MetricCamera cam;
  cam.width = W;
  cam.height = H;
  cam.principal_point = {(W - 1) / 2.0, (H - 1) / 2.0};
  if (const auto* c = std::get_if<CameraSpec>(&spec)) {
    const MetricCamera& ref = Calibrated(calib, c->relative_to, "view.camera.relative_to").camera;
    double unit = calib.unit;
    if (c->unit_view)
      unit =
          (Calibrated(calib, *c->unit_view, "view.camera.unit_view").camera.Center() - ref.Center())
              .norm();
    cam.R = c->rotation * ref.R;
    cam.t = c->rotation * ref.t + unit * c->translation;
    cam.focal_px = c->focal_px
                       ? *c->focal_px
                       : ref.focal_px * double(W) / scene.views[size_t(c->relative_to)].width;
    return cam;
  }
  const auto* o = std::get_if<OrbitSpec>(&spec);
  if (!o) throw std::logic_error("NovelCamera: not a camera or orbit view");
  const MetricCamera& ref = Calibrated(calib, o->from, "view.orbit.from").camera;
  constexpr double kDeg = M_PI / 180.0;
  const Eigen::Vector3d right = ref.R.row(0).transpose();
  const Eigen::Matrix3d Q = (Eigen::AngleAxisd(o->azimuth_deg * kDeg, calib.up) *
                             Eigen::AngleAxisd(-o->elevation_deg * kDeg, right))
                                .toRotationMatrix();
  cam.R = ref.R * Q.transpose();
  Eigen::Vector3d C = calib.target + Q * (ref.Center() - calib.target);
  C += calib.unit * (o->dolly * cam.R.row(2).transpose() + o->pan.x() * cam.R.row(0).transpose() +
                     o->pan.y() * cam.R.row(1).transpose());
  cam.t = -cam.R * C;
  cam.focal_px =
      o->focal_px ? *o->focal_px : ref.focal_px * double(W) / scene.views[size_t(o->from)].width;
  return cam;
}

ViewSeeds SeedsFromCamera(const ViewContext& ctx,
                          std::shared_ptr<const SelfCalibration> calibration,
                          const MetricCamera& camera,
                          const std::optional<std::vector<int>>& sources,
                          const std::optional<std::string>& method, const std::string& form) {
  const Scene& scene = ctx.scene;
  const SelfCalibration& calib = *calibration;
  ViewSeeds out;
  out.width = camera.width;
  out.height = camera.height;
  out.camera = camera;
  out.calibration = calibration;
  out.report = {{"form", form}, {"warnings", nlohmann::json::array()}};
  // The calibrated points in front of the camera and inside the frame plus a margin.
  const double near = 1e-3 * calib.unit;
  std::vector<SeedPoint> visible;
  std::vector<Eigen::Vector3d> visible_X;
  for (const auto& [id, X] : calib.points) {
    const Eigen::Vector3d xc = camera.InCamera(X);
    if (!(xc.z() > near)) continue;
    const Eigen::Vector2d x = camera.Project(X);
    if (!InsideWithMargin(x, camera.width, camera.height, kCameraSeedMargin)) continue;
    visible.push_back({id, x});
    visible_X.push_back(X);
  }
  if (int(visible.size()) < kMinSeedsResection)
    throw GeometryError("view: the camera sees " + std::to_string(visible.size()) +
                            " of the scene's " + std::to_string(calib.points.size()) +
                            " reconstructed points in front of it and inside its frame (plus " +
                            std::to_string(int(kCameraSeedMargin * 100)) + "%); at least " +
                            std::to_string(kMinSeedsResection) +
                            " are needed: it looks away from the scene or is too close",
                        "view");
  {
    // Not coplanar: the points' spread in their least direction.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& X : visible_X)
      mean += X;
    mean /= double(visible_X.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& X : visible_X)
      cov += (X - mean) * (X - mean).transpose();
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
    if (!(ev(0) > 1e-8 * ev(2)))
      throw GeometryError(
          "view: the points the camera sees are coplanar; a view needs points off one plane",
          "view");
  }
  // Sources: given, else the nearest calibrated views that cover the view.
  const Eigen::Vector3d Cn = camera.Center();
  const Eigen::Vector3d zn = camera.R.row(2).transpose();
  std::string reason;
  if (sources) {
    out.sources = *sources;
    reason = "given by the request";
  } else {
    std::vector<std::pair<double, int>> ranked;
    for (const CalibratedView& v : calib.cameras) {
      const double d = (v.camera.Center() - Cn).norm() / calib.unit;
      const double angle = std::acos(std::clamp(zn.dot(v.camera.R.row(2).transpose()), -1.0, 1.0));
      ranked.push_back({d + angle, v.view});
    }
    std::sort(ranked.begin(), ranked.end());
    double coverage = 0.0;
    for (const auto& [score, v] : ranked) {
      if (out.sources.size() >= 2 &&
          (coverage >= 0.9 || int(out.sources.size()) >= kMaxAutoSources))
        break;
      out.sources.push_back(v);
      const auto t = Transferable(scene, out.sources);
      int covered = 0;
      for (const SeedPoint& s : visible)
        covered += int(t.count(s.id));
      coverage = double(covered) / double(visible.size());
    }
    reason =
        "the calibrated views nearest the camera (centre distance in scene units plus the "
        "angle between viewing directions in radians), added until the points two of them "
        "see cover " +
        std::to_string(int(std::lround(coverage * 100))) + "% of the view";
  }
  out.report["sources_reason"] = reason;
  const auto transferable = Transferable(scene, out.sources);
  std::vector<SeedPoint> seeds;
  for (const SeedPoint& s : visible)
    if (transferable.count(s.id)) seeds.push_back(s);
  const Eigen::Vector3d Cu = (Cn - calib.target) / calib.unit;
  out.report["camera"] = {{"focal_px", camera.focal_px},
                          {"center_scene_units", {Cu.x(), Cu.y(), Cu.z()}},
                          {"points_in_view", visible.size()}};
  out.report["calibration"] = {{"views", calib.views},
                               {"rms_px", calib.rms_px},
                               {"focal_model", FocalModelName(calib.focal_model)}};
  Finish(&out, ctx, std::move(seeds), method, &calib, -1, -1,
         "the camera (seen by two of the sources " + nlohmann::json(out.sources).dump() + ")");
  return out;
}

ViewSeeds SeedsForView(const ViewContext& ctx, const ViewRequest& req) {
  const Scene& scene = ctx.scene;
  const int ref = ReferenceView(req.view);
  const int W = req.width ? *req.width : scene.views[size_t(ref)].width;
  const int H = req.height ? *req.height : scene.views[size_t(ref)].height;
  std::shared_ptr<const SelfCalibration> calib;
  if (NeedsCalibration(req.view)) calib = RequestCalibration(ctx, req);

  if (std::holds_alternative<CameraSpec>(req.view) || std::holds_alternative<OrbitSpec>(req.view)) {
    const MetricCamera cam = NovelCamera(scene, *calib, req.view, W, H);
    return SeedsFromCamera(ctx, calib, cam, req.sources, req.method, ViewFormName(req.view));
  }
  ViewSeeds out;
  out.width = W;
  out.height = H;
  out.calibration = calib;
  out.report = {{"form", ViewFormName(req.view)}, {"warnings", nlohmann::json::array()}};
  if (const auto* b = std::get_if<BetweenSpec>(&req.view)) {
    out.report["method"] = InterpolationMethodName(b->method);
    out.report["t"] = b->t;
    std::vector<SeedPoint> seeds;
    if (b->method == InterpolationMethod::kRectified) {
      MetricCamera virtual_camera;
      seeds = RectifiedSeeds(ctx, *calib, *b, W, H, &out.report, &virtual_camera);
      out.camera = virtual_camera;
    } else {
      seeds = DirectSeeds(scene, ctx.geometry, {{b->i, 1.0 - b->t}, {b->j, b->t}}, W, H);
    }
    if (req.sources) {
      out.sources = *req.sources;
      out.report["sources_reason"] = "given by the request";
    } else {
      out.sources = b->t <= 0.5 ? std::vector<int>{b->i, b->j} : std::vector<int>{b->j, b->i};
      out.report["sources_reason"] = "the two views interpolated, nearest first";
    }
    if (b->t < -0.5 || b->t > 1.5)
      out.report["warnings"].push_back("t = " + Fixed(b->t, 2) +
                                       " extrapolates far beyond the two views: expect distortion");
    Finish(&out, ctx, std::move(seeds), req.method, calib.get(), b->i, b->j,
           "interpolating views " + std::to_string(b->i) + " and " + std::to_string(b->j) +
               " (the points both see)");
    return out;
  }
  const auto& blend = std::get<BlendSpec>(req.view);
  std::vector<std::pair<int, double>> weights;
  for (size_t v = 0; v < blend.weights.size(); ++v)
    if (blend.weights[v] != 0.0) weights.push_back({int(v), blend.weights[v]});
  std::vector<SeedPoint> seeds = DirectSeeds(scene, ctx.geometry, weights, W, H);
  std::vector<std::pair<int, double>> by_weight = weights;
  std::sort(by_weight.begin(), by_weight.end(),
            [](const auto& a, const auto& b) { return std::abs(a.second) > std::abs(b.second); });
  if (req.sources) {
    out.sources = *req.sources;
    out.report["sources_reason"] = "given by the request";
  } else {
    for (const auto& [v, w] : by_weight)
      if (out.sources.size() < 4) out.sources.push_back(v);
    if (out.sources.size() < 2) {
      // One weighted view (a photo itself): the nearest other view by shared points joins it.
      int best = -1;
      size_t shared = 0;
      for (int v = 0; v < int(scene.views.size()); ++v) {
        if (v == out.sources[0]) continue;
        const size_t s = scene.SharedPoints(size_t(v), size_t(out.sources[0])).size();
        if (s > shared) {
          shared = s;
          best = v;
        }
      }
      if (best >= 0) out.sources.push_back(best);
    }
    out.report["sources_reason"] =
        "the weighted views, largest weight first (at most 4), with the view sharing the most "
        "points when only one is weighted";
  }
  const int a = by_weight[0].first;
  const int b = by_weight.size() > 1 ? by_weight[1].first : out.sources.back();
  Finish(&out, ctx, std::move(seeds), req.method, nullptr, a, b,
         "blending the weighted views (the points all of them see)");
  return out;
}

}  // namespace sv::views
