#include "core/views/self_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "core/geometry/fundamental.h"
#include "core/util/error.h"

namespace sv::views {
namespace {

using Clock = std::chrono::steady_clock;

Eigen::Vector2d ImageCentre(const SceneView& v) {
  return {(v.width - 1) / 2.0, (v.height - 1) / 2.0};
}

double LargerSide(const SceneView& v) {
  return double(std::max(v.width, v.height));
}

// Observations of the calibrated views, by point: (index into `views`, pixel).
struct Track {
  PointId id = 0;
  std::vector<std::pair<int, Eigen::Vector2d>> obs;
};

std::vector<Track> CollectTracks(const Scene& scene, const std::vector<int>& views,
                                 const SelfCalibrationOptions& o) {
  std::map<PointId, Track> by_id;
  for (size_t k = 0; k < views.size(); ++k)
    for (const ViewPoint& p : scene.views[size_t(views[k])].points) {
      Track& t = by_id[p.id];
      t.id = p.id;
      t.obs.push_back({int(k), Eigen::Vector2d(p.x, p.y)});
    }
  std::vector<Track> out;
  for (auto& [id, t] : by_id)
    if (t.obs.size() >= 2) out.push_back(std::move(t));
  size_t total = 0;
  for (const Track& t : out)
    total += t.obs.size();
  if (o.max_observations < 0 || total <= size_t(o.max_observations)) return out;
  // Longest first (ties keep ascending ids): every view's own longest tracks, then the others
  // while the budget lasts.
  std::stable_sort(out.begin(), out.end(),
                   [](const Track& a, const Track& b) { return a.obs.size() > b.obs.size(); });
  std::vector<char> take(out.size(), 0);
  std::vector<int> per_view(views.size(), 0);
  size_t taken = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    bool needed = false;
    for (const auto& [k, x] : out[i].obs)
      needed = needed || per_view[size_t(k)] < o.min_tracks_per_view;
    if (!needed) continue;
    take[i] = 1;
    taken += out[i].obs.size();
    for (const auto& [k, x] : out[i].obs)
      ++per_view[size_t(k)];
  }
  for (size_t i = 0; i < out.size(); ++i)
    if (!take[i] && taken + out[i].obs.size() <= size_t(o.max_observations)) {
      take[i] = 1;
      taken += out[i].obs.size();
    }
  std::vector<Track> kept;
  for (size_t i = 0; i < out.size(); ++i)
    if (take[i]) kept.push_back(std::move(out[i]));
  std::sort(kept.begin(), kept.end(), [](const Track& a, const Track& b) { return a.id < b.id; });
  return kept;
}

// Linear triangulation from calibrated cameras (pixels), Euclidean; nullopt when the ray pair is
// degenerate or the point lies behind a camera.
std::optional<Eigen::Vector3d> Triangulate(const std::vector<MetricCamera>& cams,
                                           const std::vector<char>& registered, const Track& t) {
  Eigen::MatrixXd A(2 * t.obs.size(), 4);
  int rows = 0;
  for (const auto& [k, x] : t.obs) {
    if (!registered[size_t(k)]) continue;
    const MetricCamera& c = cams[size_t(k)];
    // Normalized image coordinates keep the system well conditioned.
    const Eigen::Vector2d n = (x - c.principal_point) / c.focal_px;
    Eigen::Matrix<double, 3, 4> P;
    P << c.R, c.t;
    A.row(rows++) = n.x() * P.row(2) - P.row(0);
    A.row(rows++) = n.y() * P.row(2) - P.row(1);
  }
  if (rows < 4) return std::nullopt;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X(3)) < 1e-12 * X.head<3>().norm()) return std::nullopt;
  const Eigen::Vector3d Xe = X.head<3>() / X(3);
  for (const auto& [k, x] : t.obs)
    if (registered[size_t(k)] && !(cams[size_t(k)].InCamera(Xe).z() > 0)) return std::nullopt;
  return Xe;
}

// One reconstruction of the calibrated views at a given start.
struct State {
  std::vector<MetricCamera> cams;
  std::vector<char> registered;
  std::vector<int> track_of_point;  // bundle point -> track index
  MetricBundleProblem problem;
  double score = INFINITY;  // Truncated cost over every possible observation.
};

cv::Mat ToCv(const Eigen::Matrix3d& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

// Builds the bundle problem from the registered cameras and the triangulated tracks.
void BuildProblem(State* s, const std::vector<Track>& tracks, const std::vector<int>& group) {
  s->problem = {};
  s->problem.cameras = s->cams;
  s->problem.focal_group = group;
  s->track_of_point.clear();
  for (size_t ti = 0; ti < tracks.size(); ++ti) {
    const auto X = Triangulate(s->cams, s->registered, tracks[ti]);
    if (!X) continue;
    const int pi = int(s->problem.points.size());
    int n = 0;
    for (const auto& [k, x] : tracks[ti].obs)
      if (s->registered[size_t(k)]) {
        s->problem.observations.push_back({k, pi, x});
        ++n;
      }
    if (n < 2) {
      s->problem.observations.resize(s->problem.observations.size() - size_t(n));
      continue;
    }
    s->problem.points.push_back(*X);
    s->track_of_point.push_back(int(ti));
  }
}

// Truncated squared reprojection cost over every observation of every track: a track that does
// not triangulate costs the cap for each observation, so candidates are compared on the same data.
double Score(const std::vector<MetricCamera>& cams, const std::vector<Track>& tracks,
             double cap_px) {
  std::vector<char> all(cams.size(), 1);
  const double cap = cap_px * cap_px;
  double cost = 0.0;
  for (const Track& t : tracks) {
    const auto X = Triangulate(cams, all, t);
    for (const auto& [k, x] : t.obs) {
      if (!X) {
        cost += cap;
        continue;
      }
      cost += std::min(cap, (cams[size_t(k)].Project(*X) - x).squaredNorm());
    }
  }
  return cost;
}

// The reconstruction started from focal lengths `factor` x the larger side of each image.
std::optional<State> Reconstruct(const Scene& scene, const SceneGeometry& geometry,
                                 const std::vector<int>& views, const std::vector<Track>& tracks,
                                 int seed_a, int seed_b, double factor,
                                 const std::vector<int>& group, const SelfCalibrationOptions& o,
                                 int iterations) {
  State s;
  s.cams.resize(views.size());
  s.registered.assign(views.size(), 0);
  for (size_t k = 0; k < views.size(); ++k) {
    const SceneView& v = scene.views[size_t(views[k])];
    s.cams[k].focal_px = factor * LargerSide(v);
    s.cams[k].principal_point = ImageCentre(v);
    s.cams[k].width = v.width;
    s.cams[k].height = v.height;
  }
  // The seed pair's pose from its essential matrix.
  const int va = views[size_t(seed_a)], vb = views[size_t(seed_b)];
  const PairGeometry* pair = geometry.FindPair(va, vb);
  const auto F = geometry.Fundamental(va, vb);  // x_b^T F x_a = 0
  if (!pair || !F) return std::nullopt;
  const Eigen::Matrix3d Ka = s.cams[size_t(seed_a)].K(), Kb = s.cams[size_t(seed_b)].K();
  const Eigen::Matrix3d E = Kb.transpose() * *F * Ka;
  std::vector<cv::Point2d> na, nb;
  const SceneView& view_a = scene.views[size_t(va)];
  const SceneView& view_b = scene.views[size_t(vb)];
  for (const PairPoint& q : pair->points) {
    if (!q.inlier) continue;
    const ViewPoint& pa = view_a.points[size_t(va < vb ? q.index_a : q.index_b)];
    const ViewPoint& pb = view_b.points[size_t(va < vb ? q.index_b : q.index_a)];
    const Eigen::Vector2d xa =
        (Eigen::Vector2d(pa.x, pa.y) - s.cams[size_t(seed_a)].principal_point) /
        s.cams[size_t(seed_a)].focal_px;
    const Eigen::Vector2d xb =
        (Eigen::Vector2d(pb.x, pb.y) - s.cams[size_t(seed_b)].principal_point) /
        s.cams[size_t(seed_b)].focal_px;
    na.emplace_back(xa.x(), xa.y());
    nb.emplace_back(xb.x(), xb.y());
  }
  if (na.size() < 8) return std::nullopt;
  cv::Mat R_cv, t_cv, mask;
  int good = 0;
  try {
    good = cv::recoverPose(ToCv(E), na, nb, cv::Mat::eye(3, 3, CV_64F), R_cv, t_cv, mask);
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  if (good < 6) return std::nullopt;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(t_cv, t);
  s.cams[size_t(seed_b)].R = R;
  s.cams[size_t(seed_b)].t = t.normalized();
  s.registered[size_t(seed_a)] = s.registered[size_t(seed_b)] = 1;
  // The other views by PnP on the points triangulated so far, most shared points first.
  for (;;) {
    int best = -1;
    std::vector<cv::Point3d> best_X;
    std::vector<cv::Point2d> best_x;
    for (size_t k = 0; k < views.size(); ++k) {
      if (s.registered[k]) continue;
      std::vector<cv::Point3d> X;
      std::vector<cv::Point2d> x;
      for (const Track& tr : tracks) {
        const auto obs = std::find_if(tr.obs.begin(), tr.obs.end(),
                                      [&](const auto& p) { return p.first == int(k); });
        if (obs == tr.obs.end()) continue;
        const auto Xt = Triangulate(s.cams, s.registered, tr);
        if (!Xt) continue;
        X.emplace_back(Xt->x(), Xt->y(), Xt->z());
        x.emplace_back(obs->second.x(), obs->second.y());
      }
      if (X.size() >= 6 && X.size() > best_X.size()) {
        best = int(k);
        best_X = std::move(X);
        best_x = std::move(x);
      }
    }
    if (best < 0) break;
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    bool ok = false;
    try {
      ok = cv::solvePnPRansac(best_X, best_x, ToCv(s.cams[size_t(best)].K()), cv::noArray(), rvec,
                              tvec, false, 200,
                              0.01f * float(LargerSide(scene.views[size_t(views[size_t(best)])])),
                              0.999, inliers, cv::SOLVEPNP_EPNP);
      if (ok && inliers.size() >= 6) {
        std::vector<cv::Point3d> Xi;
        std::vector<cv::Point2d> xi;
        for (int i : inliers) {
          Xi.push_back(best_X[size_t(i)]);
          xi.push_back(best_x[size_t(i)]);
        }
        cv::solvePnP(Xi, xi, ToCv(s.cams[size_t(best)].K()), cv::noArray(), rvec, tvec, true,
                     cv::SOLVEPNP_ITERATIVE);
      }
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok) {
      s.registered[size_t(best)] = 2;  // Tried and failed: not registered, not retried.
      continue;
    }
    cv::Mat Rm;
    cv::Rodrigues(rvec, Rm);
    Eigen::Matrix3d Rv;
    Eigen::Vector3d tv;
    cv::cv2eigen(Rm, Rv);
    cv::cv2eigen(tvec, tv);
    s.cams[size_t(best)].R = Rv;
    s.cams[size_t(best)].t = tv;
    s.registered[size_t(best)] = 1;
  }
  for (char& r : s.registered)
    if (r == 2) r = 0;
  for (char r : s.registered)
    if (!r) return std::nullopt;  // Every view must be placed.
  // The bundle holds its camera 0 fixed: express everything in that view's frame.
  const Eigen::Matrix3d R0 = s.cams[0].R;
  const Eigen::Vector3d t0 = s.cams[0].t;
  for (MetricCamera& c : s.cams) {
    // x_c = R X + t with X = R0^T (Y - t0): in view 0's frame Y.
    c.t = c.t - c.R * R0.transpose() * t0;
    c.R = c.R * R0.transpose();
  }
  BuildProblem(&s, tracks, group);
  MetricBundleOptions bo;
  bo.huber_px = o.huber_px;
  bo.max_iterations = iterations;
  SolveMetricBundle(s.problem, bo);
  s.cams = s.problem.cameras;
  s.score = Score(s.cams, tracks, o.truncation_px);
  return s;
}

// Drops observations beyond the outlier threshold and points left with fewer than two.
int DropOutliers(MetricBundleProblem* p, double threshold_px) {
  std::vector<MetricObservation> kept;
  int dropped = 0;
  for (const MetricObservation& o : p->observations) {
    if (MetricResidual(*p, o).norm() > threshold_px ||
        !(p->cameras[size_t(o.camera)].InCamera(p->points[size_t(o.point)]).z() > 0)) {
      ++dropped;
      continue;
    }
    kept.push_back(o);
  }
  p->observations = std::move(kept);
  return dropped;
}

double RobustSigma(const MetricBundleProblem& p) {
  std::vector<double> r;
  for (const MetricObservation& o : p.observations)
    r.push_back(MetricResidual(p, o).norm());
  if (r.empty()) return 0.0;
  std::nth_element(r.begin(), r.begin() + long(r.size() / 2), r.end());
  // The median norm of a 2-D Gaussian residual is sigma sqrt(2 ln 2).
  return r[r.size() / 2] / std::sqrt(2.0 * std::log(2.0));
}

// The Huber cost the bundle adjustment minimizes (squared residual norms below `delta`).
double RobustCost(const MetricBundleProblem& p, double delta) {
  double c = 0.0;
  for (const MetricObservation& o : p.observations) {
    const double r2 = MetricResidual(p, o).squaredNorm();
    c += r2 <= delta * delta ? r2 : 2.0 * delta * std::sqrt(r2) - delta * delta;
  }
  return c;
}

template <typename T>
T Median(std::vector<T> v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

const char* FocalModelName(FocalModel m) {
  switch (m) {
    case FocalModel::kAuto:
      return "auto";
    case FocalModel::kShared:
      return "shared";
    case FocalModel::kPerView:
      return "per-view";
  }
  return "?";
}

const CalibratedView* SelfCalibration::Find(int view) const {
  for (const CalibratedView& c : cameras)
    if (c.view == view) return &c;
  return nullptr;
}

BougnouxFocals BougnouxFocalLengths(const Eigen::Matrix3d& F, const Eigen::Vector2d& pa,
                                    const Eigen::Vector2d& pb) {
  // f_a^2 = -(p_b^T [e_b]x I F p_a p_a^T F^T p_b) / (p_b^T [e_b]x I F I F^T p_b), I = diag(1,1,0),
  // e_b the epipole in b (F^T e_b = 0); f_b by exchanging the views (F -> F^T).
  const Eigen::Matrix3d I = Eigen::Vector3d(1, 1, 0).asDiagonal();
  const auto one = [&](const Eigen::Matrix3d& F_ba, const Eigen::Vector3d& p_a,
                       const Eigen::Vector3d& p_b) -> std::optional<double> {
    const Eigen::Vector3d e_b = FundamentalEpipoles(F_ba).in_b;
    const double num = p_b.transpose() * CrossMatrix(e_b) * I * F_ba * p_a * p_a.transpose() *
                       F_ba.transpose() * p_b;
    const double den = p_b.transpose() * CrossMatrix(e_b) * I * F_ba * I * F_ba.transpose() * p_b;
    if (!(std::abs(den) > 0)) return std::nullopt;
    const double f2 = -num / den;
    if (!(f2 > 0) || !std::isfinite(f2)) return std::nullopt;
    return std::sqrt(f2);
  };
  BougnouxFocals out;
  out.a = one(F, pa.homogeneous(), pb.homogeneous());
  out.b = one(F.transpose(), pb.homogeneous(), pa.homogeneous());
  return out;
}

SelfCalibration SelfCalibrate(const Scene& scene, const SceneGeometry& geometry,
                              const SelfCalibrationOptions& o) {
  const auto t0 = Clock::now();
  SelfCalibration out;
  const int n = int(scene.views.size());
  std::vector<int> views = o.views;
  if (views.empty())
    for (int v = 0; v < n; ++v)
      views.push_back(v);
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  for (int v : views)
    if (v < 0 || v >= n)
      throw InputError("self-calibration: view " + std::to_string(v) +
                           " does not exist (the scene has views 0.." + std::to_string(n - 1) + ")",
                       "sources");
  out.views = views;
  const auto finish = [&](std::string reason) {
    out.ok = false;
    out.reason = std::move(reason);
    out.compute_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return out;
  };
  if (views.size() < 2) return finish("self-calibration needs at least two views");
  // Seed pair: the non-degenerate pair with a fundamental matrix and the most inliers (the first
  // in (a, b) order among equals). Pairs are visited by decreasing shared points, and one that
  // shares fewer points than the best has inliers is not fitted: the same choice as visiting
  // every pair, without fitting all of a large scene's lazy pairs (1,225 at 50 views).
  std::vector<std::pair<int, int>> order;  // (a, b) indices into views
  std::map<std::pair<int, int>, int> shared;
  for (const PairKey& k : geometry.pair_keys())
    shared[{k.view_a, k.view_b}] = k.shared_points;
  for (size_t a = 0; a < views.size(); ++a)
    for (size_t b = a + 1; b < views.size(); ++b)
      order.emplace_back(int(a), int(b));
  const auto shared_of = [&](const std::pair<int, int>& ab) {
    const int va = views[size_t(ab.first)], vb = views[size_t(ab.second)];
    const auto it = shared.find({std::min(va, vb), std::max(va, vb)});
    return it == shared.end() ? 0 : it->second;
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](const auto& x, const auto& y) { return shared_of(x) > shared_of(y); });
  int seed_a = -1, seed_b = -1, best_inliers = 0;
  for (const auto& [a, b] : order) {
    if (shared_of({a, b}) < best_inliers) break;  // Sorted: no later pair can win.
    const PairGeometry* p = geometry.FindPair(views[size_t(a)], views[size_t(b)]);
    if (!p || !p->has_fundamental || p->degenerate) continue;
    if (p->num_inliers > best_inliers || (p->num_inliers == best_inliers && best_inliers > 0 &&
                                          std::pair(a, b) < std::pair(seed_a, seed_b))) {
      best_inliers = p->num_inliers;
      seed_a = a;
      seed_b = b;
    }
  }
  if (seed_a < 0)
    return finish(
        "no pair of the views has a usable fundamental matrix (fewer than 8 shared points, or "
        "a homography explains every pair: a planar scene or a pure rotation has no metric "
        "reconstruction)");
  const std::vector<Track> tracks = CollectTracks(scene, views, o);

  // Focal-length groups: one per image size (shared), or one per view.
  std::vector<int> shared_group(views.size());
  {
    std::map<std::pair<int, int>, int> by_size;
    for (size_t k = 0; k < views.size(); ++k) {
      const SceneView& v = scene.views[size_t(views[k])];
      const auto key = std::make_pair(v.width, v.height);
      if (!by_size.count(key)) by_size[key] = int(by_size.size());
      shared_group[k] = by_size[key];
    }
  }
  std::vector<int> per_view_group(views.size());
  for (size_t k = 0; k < views.size(); ++k)
    per_view_group[k] = int(k);
  const std::vector<int>& first_group =
      o.focal == FocalModel::kPerView ? per_view_group : shared_group;

  // Candidate start focal lengths, as factors of the larger image side.
  std::vector<double> factors;
  for (int g = 0; g < o.grid; ++g)
    factors.push_back(o.min_focal_factor * std::pow(o.max_focal_factor / o.min_focal_factor,
                                                    o.grid > 1 ? double(g) / (o.grid - 1) : 0.0));
  factors.push_back(1.2);
  {
    const int va = views[size_t(seed_a)], vb = views[size_t(seed_b)];
    const auto F = geometry.Fundamental(va, vb);
    const auto b = BougnouxFocalLengths(*F, ImageCentre(scene.views[size_t(va)]),
                                        ImageCentre(scene.views[size_t(vb)]));
    if (b.a) factors.push_back(*b.a / LargerSide(scene.views[size_t(va)]));
    if (b.b) factors.push_back(*b.b / LargerSide(scene.views[size_t(vb)]));
    if (b.a && b.b)
      factors.push_back(std::sqrt(*b.a * *b.b / LargerSide(scene.views[size_t(va)]) /
                                  LargerSide(scene.views[size_t(vb)])));
  }
  std::optional<State> best;
  for (double f : factors) {
    if (!(f > 0.05 && f < 20.0)) continue;
    auto s = Reconstruct(scene, geometry, views, tracks, seed_a, seed_b, f, first_group, o, 15);
    if (s && (!best || s->score < best->score)) {
      best = std::move(s);
      out.start_focal_factor = f;
    }
  }
  if (!best) return finish("no focal length of the search gave a reconstruction of every view");

  // Full refinement, robust first. One focal length per view is kept only when the cost drop
  // beats its extra parameters (BIC: ln(number of residuals) per parameter, in units of the noise
  // variance); decided before outliers are dropped, since a wrong model makes outliers of good
  // points.
  MetricBundleProblem& p = best->problem;
  MetricBundleOptions bo;
  bo.huber_px = o.huber_px;
  bo.max_iterations = 100;
  SolveMetricBundle(p, bo);
  out.focal_model = o.focal == FocalModel::kPerView ? FocalModel::kPerView : FocalModel::kShared;
  if (per_view_group != first_group && o.focal == FocalModel::kAuto && views.size() >= 3) {
    MetricBundleProblem q = p;
    q.focal_group = per_view_group;
    SolveMetricBundle(q, bo);
    const double cost_shared = RobustCost(p, o.huber_px), cost_per = RobustCost(q, o.huber_px);
    const int residuals = 2 * int(q.observations.size());
    int groups_shared = 0;
    for (int g : shared_group)
      groups_shared = std::max(groups_shared, g + 1);
    const int extra = int(views.size()) - groups_shared;
    const int params = 6 * int(views.size()) - 7 + 3 * int(q.points.size()) + int(views.size());
    const double kMinSigma = 0.05;  // px: exact synthetic data still has rounding.
    const double sigma2 =
        std::max(cost_per / std::max(1, residuals - params), kMinSigma * kMinSigma);
    if ((cost_shared - cost_per) / sigma2 > extra * std::log(double(residuals))) {
      p = std::move(q);
      out.focal_model = FocalModel::kPerView;
    }
  }
  const double threshold = std::max(o.min_outlier_px, 5.0 * RobustSigma(p));
  out.outliers = DropOutliers(&p, threshold);
  bo.huber_px = 0.0;
  bo.max_iterations = 200;
  SolveMetricBundle(p, bo);
  // Reject a solution with points behind cameras or a degenerate focal length.
  for (const MetricCamera& c : p.cameras)
    if (!(c.focal_px > 0) || !std::isfinite(c.focal_px))
      return finish("the bundle adjustment diverged (non-positive focal length)");

  out.cameras.resize(views.size());
  std::vector<double> sq(views.size(), 0.0);
  std::vector<int> cnt(views.size(), 0);
  double total = 0.0;
  for (const MetricObservation& ob : p.observations) {
    const double r2 = MetricResidual(p, ob).squaredNorm();
    sq[size_t(ob.camera)] += r2;
    ++cnt[size_t(ob.camera)];
    total += r2;
  }
  for (size_t k = 0; k < views.size(); ++k) {
    out.cameras[k].view = views[k];
    out.cameras[k].camera = p.cameras[k];
    out.cameras[k].observations = cnt[k];
    out.cameras[k].rms_px = cnt[k] ? std::sqrt(sq[k] / cnt[k]) : 0.0;
  }
  out.observations = int(p.observations.size());
  out.rms_px = out.observations ? std::sqrt(total / out.observations) : 0.0;
  std::vector<int> obs_per_point(p.points.size(), 0);
  for (const MetricObservation& ob : p.observations)
    ++obs_per_point[size_t(ob.point)];
  for (size_t k = 0; k < p.points.size(); ++k)
    if (obs_per_point[k] >= 2) out.points[tracks[size_t(best->track_of_point[k])].id] = p.points[k];
  if (out.points.size() < 6) return finish("fewer than 6 points survive the metric reconstruction");

  // The scene frame.
  std::vector<double> xs, ys, zs;
  for (const auto& [id, X] : out.points) {
    xs.push_back(X.x());
    ys.push_back(X.y());
    zs.push_back(X.z());
  }
  out.target = {Median(xs), Median(ys), Median(zs)};
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  std::vector<double> dist;
  for (const CalibratedView& c : out.cameras) {
    up -= c.camera.R.row(1).transpose();
    dist.push_back((c.camera.Center() - out.target).norm());
  }
  out.up = up.normalized();
  out.unit = Median(dist);
  for (const CalibratedView& c : out.cameras) {
    const double factor = c.camera.focal_px / double(std::max(c.camera.width, c.camera.height));
    if (factor < o.min_focal_factor * 0.8 || factor > o.max_focal_factor * 1.25)
      out.warnings.push_back("view " + std::to_string(c.view) + ": focal length " +
                             std::to_string(int(std::lround(c.camera.focal_px))) +
                             " px is outside the searched range; the calibration may be wrong");
  }
  // How well the data determine the focal lengths, for half a pixel of noise at least: an arc of
  // two views aimed at one point from equal distances does not (Sturm 2001).
  const double sigma = std::max(0.5, out.rms_px / std::sqrt(2.0));
  const std::vector<double> sd = FocalStandardDeviations(p, sigma);
  for (size_t k = 0; k < views.size(); ++k) {
    out.cameras[k].focal_sigma_px = sd[k];
    if (!(sd[k] <= 0.05 * p.cameras[k].focal_px)) {
      out.warnings.push_back(
          "view " + std::to_string(views[k]) +
          ": the focal length is not determined by these views (+-" +
          (std::isfinite(sd[k])
               ? std::to_string(int(std::lround(100 * sd[k] / p.cameras[k].focal_px))) + "%"
               : std::string("inf")) +
          " for " + std::to_string(sigma).substr(0, 4) +
          " px of noise): photos aimed at one point from equal distances are degenerate; add a "
          "view from another distance or height");
      break;
    }
  }
  out.ok = true;
  out.compute_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return out;
}

nlohmann::json SelfCalibrationToJson(const SelfCalibration& c) {
  nlohmann::json j = {{"ok", c.ok}};
  if (!c.ok) j["reason"] = c.reason;
  nlohmann::json views = nlohmann::json::array();
  for (const CalibratedView& v : c.cameras) {
    const Eigen::Vector3d C = v.camera.Center();
    views.push_back(
        {{"view", v.view},
         {"focal_px", v.camera.focal_px},
         {"focal_sigma_px", std::isfinite(v.focal_sigma_px) ? nlohmann::json(v.focal_sigma_px)
                                                            : nlohmann::json(nullptr)},
         {"rms_px", v.rms_px},
         {"observations", v.observations},
         {"center", {C.x(), C.y(), C.z()}}});
  }
  j["views"] = std::move(views);
  j["calibrated_views"] = c.views;
  if (c.ok) {
    j["rms_px"] = c.rms_px;
    j["observations"] = c.observations;
    j["outliers"] = c.outliers;
    j["points"] = c.points.size();
    j["focal_model"] = FocalModelName(c.focal_model);
  }
  j["warnings"] = c.warnings;
  j["compute_ms"] = c.compute_ms;
  return j;
}

std::shared_ptr<const SelfCalibration> CalibrationCache::Get(const Scene& scene,
                                                             const SceneGeometry& geometry,
                                                             std::vector<int> views) const {
  if (views.empty())
    for (int v = 0; v < int(scene.views.size()); ++v)
      views.push_back(v);
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  std::lock_guard<std::mutex> lock(mutex_);  // Rare and slow: one at a time is fine.
  auto it = cache_.find(views);
  if (it != cache_.end()) return it->second;
  SelfCalibrationOptions o = options_;
  o.views = views;
  auto c = std::make_shared<const SelfCalibration>(SelfCalibrate(scene, geometry, o));
  cache_[views] = c;
  return c;
}

}  // namespace sv::views
