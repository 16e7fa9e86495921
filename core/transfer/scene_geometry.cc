#include "core/transfer/scene_geometry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <span>
#include <utility>

#include "core/geometry/homography.h"
#include "core/geometry/projective.h"
#include "core/util/parallel.h"

namespace sv {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

// Robust noise scale from squared gold-standard residuals: each point keeps one degree of freedom
// (4 coordinates minus 3 of its triangulated point), and the median of chi^2_1 is 0.455.
double RobustSigma(const std::vector<double>& e2) {
  return std::sqrt(Median(e2) / 0.455);
}

// Sorts the pair's points, and the per-point results stored so far, back into id order
// (PairGeometry::Find).
void RestoreIdOrder(PairGeometry* pg) {
  const size_t n = pg->points.size();
  std::vector<size_t> perm(n);
  std::iota(perm.begin(), perm.end(), size_t{0});
  std::sort(perm.begin(), perm.end(),
            [&](size_t x, size_t y) { return pg->points[x].id < pg->points[y].id; });
  auto apply = [&](auto& v) {
    if (v.size() != n) return;
    auto copy = v;
    for (size_t i = 0; i < n; ++i)
      v[i] = copy[perm[i]];
  };
  apply(pg->points);
  apply(pg->X);
  apply(pg->X_covariance);
}

// The pair's geometry from its points, the first n of them detected (the estimation uses those),
// the others guided (they join the final reconstruction only).
void FitPair(const std::vector<ViewPoint>& va, const std::vector<ViewPoint>& vb, size_t n,
             const SceneGeometryOptions& opt, PairGeometry* pg,
             std::vector<std::string>* warnings) {
  const size_t n_all = pg->points.size();
  std::vector<Eigen::Vector2d> xa(n_all), xb(n_all);
  for (size_t i = 0; i < n_all; ++i) {
    xa[i] = {va[pg->points[i].index_a].x, va[pg->points[i].index_a].y};
    xb[i] = {vb[pg->points[i].index_b].x, vb[pg->points[i].index_b].y};
  }
  if (n < static_cast<size_t>(opt.min_shared_points)) return;
  const std::span<const Eigen::Vector2d> xa_est(xa.data(), n), xb_est(xb.data(), n);
  char buf[256];
  const auto F0 = EstimateFundamental8Point(xa_est, xb_est);
  const auto H = EstimateHomographyDlt(xa_est, xb_est);
  if (!F0) {
    // The linear system leaves F undetermined: exact planar (or rotation-only) data.
    pg->degenerate = true;
    if (H) pg->H_b_from_a = *H;
    std::snprintf(buf, sizeof(buf),
                  "views %d-%d: the %zu shared points do not determine F (coplanar or pure "
                  "rotation); a homography is the model",
                  pg->view_a, pg->view_b, n);
    warnings->push_back(buf);
    return;
  }
  auto fit = FitTwoView(xa_est, xb_est, *F0, /*compute_covariance=*/false);
  if (!fit) return;
  const double sigma0 = std::max(RobustSigma(fit->reprojection_px2), opt.min_sigma_px);
  std::vector<std::uint8_t> inlier(n_all, 1);
  bool outliers = false;
  for (size_t i = 0; i < n; ++i)
    if (SampsonDistance(fit->F_b_from_a, xa[i], xb[i]) > opt.outlier_sigmas * sigma0)
      outliers = true;
  Eigen::Matrix3d F = fit->F_b_from_a;
  if (outliers && n >= 15) {
    std::vector<std::uint8_t> mask;
    const auto Fr = EstimateFundamentalMagsac(xa_est, xb_est, std::max(3.0 * sigma0, 1.0), &mask);
    if (Fr) {
      pg->robust_used = true;
      F = *Fr;
    }
  }
  // Classify against the current F, refit on the inliers (twice: the refit sharpens sigma).
  double sigma = sigma0;
  for (int round = 0; round < 2; ++round) {
    std::vector<Eigen::Vector2d> ia, ib;
    for (size_t i = 0; i < n; ++i) {
      inlier[i] = SampsonDistance(F, xa[i], xb[i]) <= opt.outlier_sigmas * sigma;
      if (inlier[i]) {
        ia.push_back(xa[i]);
        ib.push_back(xb[i]);
      }
    }
    if (ia.size() < static_cast<size_t>(opt.min_shared_points)) break;
    auto refit = FitTwoView(ia, ib, F, /*compute_covariance=*/round == 1);
    if (!refit) break;
    F = refit->F_b_from_a;
    sigma = std::max(RobustSigma(refit->reprojection_px2), opt.min_sigma_px);
    fit = std::move(refit);
    if (round == 1) {
      // Final: store the reconstruction for the inliers, and for the guided points, which join
      // one last fit started at this F (they agree with it; sigma stays the detected points').
      std::vector<size_t> members;
      for (size_t i = 0; i < n; ++i)
        if (inlier[i]) members.push_back(i);
      pg->sigma_px = fit->sigma_px;
      const double s2 = fit->sigma_px * fit->sigma_px;
      if (n_all > n) {
        for (size_t i = n; i < n_all; ++i) {
          ia.push_back(xa[i]);
          ib.push_back(xb[i]);
        }
        if (auto joint = FitTwoView(ia, ib, F, /*compute_covariance=*/true)) {
          fit = std::move(joint);
          F = fit->F_b_from_a;
          for (size_t i = n; i < n_all; ++i) {
            members.push_back(i);
            inlier[i] = 1;
          }
        }
      }
      pg->P_a = fit->P_a;
      pg->P_b = fit->P_b;
      pg->X.assign(n_all, Eigen::Vector4d::Zero());
      pg->X_covariance.assign(n_all, Eigen::Matrix4d::Zero());
      for (size_t k = 0; k < members.size(); ++k) {
        pg->X[members[k]] = fit->X[k];
        pg->X_covariance[members[k]] = s2 * fit->X_covariance[k];
      }
      // The inlier set of this fit is final even if a point now drifts past the threshold.
      break;
    }
  }
  if (pg->X.empty()) return;
  pg->has_fundamental = true;
  pg->outlier_threshold_px = opt.outlier_sigmas * sigma;
  pg->F_b_from_a = F;
  pg->epipoles = FundamentalEpipoles(F);
  double ss = 0.0;
  std::vector<double> e2f, e2h;
  for (size_t i = 0; i < n_all; ++i) {
    PairPoint& p = pg->points[i];
    p.residual = EpipolarDistances(F, xa[i], xb[i]);
    p.sampson_px = SampsonDistance(F, xa[i], xb[i]);
    p.inlier = inlier[i];
    if (!p.inlier || i >= n) continue;  // RMS and model selection: detected points only.
    ++pg->num_inliers;
    ss += p.residual.in_a * p.residual.in_a + p.residual.in_b * p.residual.in_b;
    const Eigen::Vector3d ya = pg->P_a * pg->X[i], yb = pg->P_b * pg->X[i];
    e2f.push_back((ya.head<2>() / ya.z() - xa[i]).squaredNorm() +
                  (yb.head<2>() / yb.z() - xb[i]).squaredNorm());
  }
  pg->rms_epipolar_px = pg->num_inliers > 0 ? std::sqrt(ss / (2.0 * pg->num_inliers)) : 0.0;
  // Model selection on the inliers.
  std::vector<Eigen::Vector2d> ia, ib;
  for (size_t i = 0; i < n; ++i)
    if (inlier[i]) {
      ia.push_back(xa[i]);
      ib.push_back(xb[i]);
    }
  const auto Hi = EstimateHomographyDlt(ia, ib);
  if (Hi) {
    pg->H_b_from_a = *Hi;
    const Eigen::Matrix3d Hinv = Hi->inverse();
    double hs = 0.0;
    for (size_t i = 0; i < ia.size(); ++i) {
      const double db = HomographyTransferError(*Hi, ia[i], ib[i]);
      const double da = HomographyTransferError(Hinv, ib[i], ia[i]);
      // Geometric error of a homography correspondence ~ half of each one-way transfer error
      // squared per image.
      e2h.push_back(std::isfinite(da + db) ? (da * da + db * db) / 4.0 : 1e300);
      hs += db * db;
    }
    pg->homography_rms_px = std::sqrt(hs / static_cast<double>(ia.size()));
    pg->model = CompareFundamentalHomography(e2f, e2h, std::max(pg->sigma_px, opt.min_sigma_px));
    pg->degenerate = pg->model.homography_suffices;
  }
  if (pg->degenerate) {
    std::snprintf(buf, sizeof(buf),
                  "views %d-%d: a homography explains the %d shared points as well as F (RMS %.3g "
                  "px; GRIC %.1f <= %.1f): "
                  "planar scene or pure rotation, transferred by homography",
                  pg->view_a, pg->view_b, pg->num_inliers, pg->homography_rms_px,
                  pg->model.gric_homography, pg->model.gric_fundamental);
    warnings->push_back(buf);
  }
  if (pg->num_inliers < static_cast<int>(n)) {
    std::snprintf(buf, sizeof(buf),
                  "views %d-%d: %d of %zu shared points are off their epipolar lines by more than "
                  "%.3g px (outliers or T-junctions)",
                  pg->view_a, pg->view_b, static_cast<int>(n) - pg->num_inliers, n,
                  opt.outlier_sigmas * sigma);
    warnings->push_back(buf);
  }
}

// (id, index into the view's points), ascending id: the pairs' shared points by merging.
using IdIndex = std::vector<std::pair<PointId, int>>;

void ComputePair(const std::vector<ViewPoint>& va, const std::vector<ViewPoint>& vb,
                 const IdIndex& ia, const IdIndex& ib, const SceneGeometryOptions& opt,
                 PairGeometry* pg, std::vector<std::string>* warnings) {
  for (size_t i = 0, j = 0; i < ia.size() && j < ib.size();) {
    if (ia[i].first < ib[j].first) {
      ++i;
    } else if (ib[j].first < ia[i].first) {
      ++j;
    } else {
      pg->points.push_back({ia[i].first, ia[i].second, ib[j].second, {}, 0.0, false});
      ++i;
      ++j;
    }
  }
  // Observations found by guided matching (ViewPoint::guided) lie on the epipolar lines of the F
  // that placed them: they would only pull the fit towards itself and shrink the noise estimate
  // (which then calls detected points outliers). The geometry is estimated on the other points
  // (listed first below); guided ones join the final reconstruction only.
  const auto detected_end = std::stable_partition(
      pg->points.begin(), pg->points.end(),
      [&](const PairPoint& p) { return !va[p.index_a].guided && !vb[p.index_b].guided; });
  FitPair(va, vb, static_cast<size_t>(detected_end - pg->points.begin()), opt, pg, warnings);
  RestoreIdOrder(pg);
}

}  // namespace

// The pairs of one scene, each fitted once (call_once), from a copy of the views' points (the
// scene itself may move or go away after construction).
class LazyPairs {
 public:
  LazyPairs(const Scene& scene, const SceneGeometryOptions& options) : options_(options) {
    const size_t n = scene.views.size();
    points_.resize(n);
    ids_.resize(n);
    for (size_t v = 0; v < n; ++v) {
      points_[v] = scene.views[v].points;
      ids_[v].reserve(points_[v].size());
      for (int i = 0; i < static_cast<int>(points_[v].size()); ++i)
        ids_[v].emplace_back(points_[v][size_t(i)].id, i);
      std::sort(ids_[v].begin(), ids_[v].end());
    }
    const std::vector<int> shared = scene.SharedPointCounts();
    for (size_t a = 0; a < n; ++a)
      for (size_t b = a + 1; b < n; ++b)
        if (shared[a * n + b] > 0)
          keys_.push_back({static_cast<int>(a), static_cast<int>(b), shared[a * n + b]});
    slots_ = std::make_unique<Slot[]>(keys_.size());
  }

  const std::vector<PairKey>& keys() const { return keys_; }

  // Index of the pair (a < b) in keys(), or -1.
  int IndexOf(int a, int b) const {
    const auto it = std::lower_bound(keys_.begin(), keys_.end(), std::pair(a, b),
                                     [](const PairKey& k, const std::pair<int, int>& key) {
                                       return std::pair(k.view_a, k.view_b) < key;
                                     });
    return it != keys_.end() && it->view_a == a && it->view_b == b
               ? static_cast<int>(it - keys_.begin())
               : -1;
  }

  const PairGeometry& Get(int k) const {
    Slot& s = slots_[size_t(k)];
    std::call_once(s.once, [&] {
      const PairKey& key = keys_[size_t(k)];
      s.pair.view_a = key.view_a;
      s.pair.view_b = key.view_b;
      ComputePair(points_[size_t(key.view_a)], points_[size_t(key.view_b)],
                  ids_[size_t(key.view_a)], ids_[size_t(key.view_b)], options_, &s.pair,
                  &s.warnings);
      s.done.store(true, std::memory_order_release);
    });
    return s.pair;
  }

  bool Fitted(int k) const { return slots_[size_t(k)].done.load(std::memory_order_acquire); }
  const std::vector<std::string>& WarningsOf(int k) const { return slots_[size_t(k)].warnings; }

 private:
  struct Slot {
    std::once_flag once;
    std::atomic<bool> done{false};
    PairGeometry pair;
    std::vector<std::string> warnings;
  };
  SceneGeometryOptions options_;
  std::vector<std::vector<ViewPoint>> points_;
  std::vector<IdIndex> ids_;
  std::vector<PairKey> keys_;
  std::unique_ptr<Slot[]> slots_;
};

std::optional<size_t> PairGeometry::Find(PointId id) const {
  auto it = std::lower_bound(points.begin(), points.end(), id,
                             [](const PairPoint& p, PointId v) { return p.id < v; });
  if (it == points.end() || it->id != id) return std::nullopt;
  return static_cast<size_t>(it - points.begin());
}

std::optional<Eigen::Matrix3d> SceneGeometry::Fundamental(int from, int to) const {
  const PairGeometry* p = FindPair(from, to);
  if (p == nullptr || !p->has_fundamental) return std::nullopt;
  if (p->view_a == from) return p->F_b_from_a;
  return Eigen::Matrix3d(p->F_b_from_a.transpose());
}

const std::vector<PairKey>& SceneGeometry::pair_keys() const {
  static const std::vector<PairKey> kNone;
  return pairs_ ? pairs_->keys() : kNone;
}

const PairGeometry* SceneGeometry::FindPair(int a, int b) const {
  if (!pairs_) return nullptr;
  if (a > b) std::swap(a, b);
  const int k = pairs_->IndexOf(a, b);
  return k < 0 ? nullptr : &pairs_->Get(k);
}

std::vector<const PairGeometry*> SceneGeometry::Pairs() const {
  std::vector<const PairGeometry*> out;
  if (!pairs_) return out;
  const int n = static_cast<int>(pairs_->keys().size());
  out.resize(size_t(n));
  ParallelFor(n, [&](int k) { out[size_t(k)] = &pairs_->Get(k); });
  return out;
}

std::vector<const PairGeometry*> SceneGeometry::FittedPairs() const {
  std::vector<const PairGeometry*> out;
  if (!pairs_) return out;
  for (int k = 0; k < static_cast<int>(pairs_->keys().size()); ++k)
    if (pairs_->Fitted(k)) out.push_back(&pairs_->Get(k));
  return out;
}

std::vector<std::string> SceneGeometry::Warnings() const {
  std::vector<std::string> out;
  if (!pairs_) return out;
  for (int k = 0; k < static_cast<int>(pairs_->keys().size()); ++k)
    if (pairs_->Fitted(k))
      out.insert(out.end(), pairs_->WarningsOf(k).begin(), pairs_->WarningsOf(k).end());
  return out;
}

SceneGeometry ComputeSceneGeometry(const Scene& scene, const SceneGeometryOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SceneGeometry g;
  g.views.resize(scene.views.size());
  for (size_t v = 0; v < scene.views.size(); ++v) {
    std::vector<Eigen::Vector2d> pts;
    pts.reserve(scene.views[v].points.size());
    g.views[v].index.reserve(scene.views[v].points.size());
    for (int i = 0; i < static_cast<int>(scene.views[v].points.size()); ++i) {
      const auto& p = scene.views[v].points[i];
      pts.emplace_back(p.x, p.y);
      g.views[v].index.emplace(p.id, i);
    }
    g.views[v].T = NormalizingTransform(pts);
  }
  auto pairs = std::make_shared<LazyPairs>(scene, options);
  g.pairs_ = pairs;
  // Pairs are independent (each fit is deterministic): fitted on a few threads, whatever the order.
  if (options.eager) (void)g.Pairs();
  g.compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return g;
}

}  // namespace sv
