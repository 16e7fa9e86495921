// The all-seeds method (transfer.h), the homography model for degenerate pairs, and the F
// estimation between the novel view and a source view shared by the paper and epipolar methods.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/geometry/bundle.h"
#include "core/geometry/degeneracy.h"
#include "core/geometry/fundamental.h"
#include "core/geometry/homography.h"
#include "core/geometry/projective.h"
#include "core/transfer/internal.h"

namespace sv::transfer_internal {
namespace {

// Median of 2-D residual norms / 1.1774 (the median of a Rayleigh variable is 1.1774 sigma).
double RobustSigma2D(const std::vector<double>& norms) {
  return Median(norms) / 1.1774;
}

std::string PairName(const PairGeometry& p) {
  return "views " + std::to_string(p.view_a) + "-" + std::to_string(p.view_b);
}

// 12x12 map of the row-major entries of P under P -> A P (A 3x3).
Eigen::Matrix<double, 12, 12> LeftMultiplyMap(const Eigen::Matrix3d& A) {
  Eigen::Matrix<double, 12, 12> K = Eigen::Matrix<double, 12, 12>::Zero();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 4; ++c)
        K(4 * r + c, 4 * k + c) = A(r, k);
  return K;
}

// Refuses seed sets that do not determine a projective camera: all on one plane (a homography
// between the two source images explains them) or on one line of the novel image.
bool CheckSeedSpread(const Context& ctx, const PairGeometry& pair,
                     const std::vector<Eigen::Vector2d>& xa, const std::vector<Eigen::Vector2d>& xb,
                     const std::vector<Eigen::Vector2d>& xn, std::string* why_not) {
  char buf[400];
  const double floor_px = std::max(pair.sigma_px, ctx.NoiseFloor());
  const double line_rms = RmsDistanceFromBestLine(xn);
  const double line_thr = std::max(3.0 * floor_px, 0.5);
  if (line_rms < line_thr) {
    std::snprintf(buf, sizeof(buf),
                  "%s: the %zu seeds are (nearly) collinear in the novel view (RMS %.3g px from "
                  "one line, need >= %.3g px): "
                  "they do not determine the view",
                  PairName(pair).c_str(), xn.size(), line_rms, line_thr);
    *why_not = buf;
    return false;
  }
  if (xa.size() >= 5) {
    const auto H = EstimateHomographyDlt(xa, xb);
    double ss = 0.0;
    if (H)
      for (size_t i = 0; i < xa.size(); ++i) {
        const double e = HomographyTransferError(*H, xa[i], xb[i]);
        ss += std::isfinite(e) ? e * e : 1e12;
      }
    const double rms = H ? std::sqrt(ss / static_cast<double>(xa.size())) : 0.0;
    const double thr = 3.0 * floor_px;
    if (rms < thr) {
      std::snprintf(buf, sizeof(buf),
                    "%s: the %zu seeds are (nearly) coplanar: one homography maps them between the "
                    "source views with RMS "
                    "%.3g px (need >= %.3g px, 3 sigma of the pair); off-plane points would be "
                    "undetermined. Add seeds off "
                    "that plane",
                    PairName(pair).c_str(), xa.size(), rms, thr);
      *why_not = buf;
      return false;
    }
  }
  return true;
}

}  // namespace

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

const Seed* Context::FindSeed(PointId id) const {
  auto it = std::lower_bound(seeds.begin(), seeds.end(), id,
                             [](const Seed& s, PointId v) { return s.id < v; });
  if (it == seeds.end() || it->id != id) return nullptr;
  return &*it;
}

// The seeds `view` shows: their positions there (xs) and in the novel view (xn), and their ids.
struct ViewSeeds {
  std::vector<Eigen::Vector2d> xs, xn;
  std::vector<PointId> ids;
};
ViewSeeds SeedsInView(const Context& ctx, int view) {
  ViewSeeds out;
  for (const Seed& s : ctx.seeds) {
    const auto idx = ctx.geometry->views[view].Find(s.id);
    if (!idx) continue;
    out.xs.push_back(ctx.ViewPoint2(view, *idx));
    out.xn.emplace_back(s.x, s.y);
    out.ids.push_back(s.id);
  }
  return out;
}

std::vector<PairSeed> PairSeeds(const Context& ctx, const PairGeometry& pair) {
  std::vector<PairSeed> out;
  for (const Seed& s : ctx.seeds) {
    const auto j = pair.Find(s.id);
    if (j && pair.points[*j].inlier) out.push_back({*j, &s});
  }
  return out;
}

bool RunAllSeedsPair(const Context& ctx, const PairGeometry& pair, int pair_index, PairLink* link,
                     Points* points, std::string* why_not) {
  const TransferOptions& opt = *ctx.options;
  link->view_a = pair.view_a;
  link->view_b = pair.view_b;
  link->model = "reconstruction";
  std::vector<PairSeed> ps = PairSeeds(ctx, pair);
  link->seeds = static_cast<int>(ps.size());
  char buf[400];
  if (ps.size() < static_cast<size_t>(kMinSeedsResection)) {
    std::snprintf(buf, sizeof(buf),
                  "%s share %zu seeds; the all-seeds method needs at least %d seeds seen in both "
                  "(the novel view's "
                  "projective camera has 11 degrees of freedom, each seed gives 2 equations)",
                  PairName(pair).c_str(), ps.size(), kMinSeedsResection);
    *why_not = buf;
    return false;
  }
  const size_t S = ps.size();
  std::vector<Eigen::Vector2d> xa(S), xb(S), xn(S), xn_norm(S);
  std::vector<Eigen::Vector4d> X(S);
  for (size_t k = 0; k < S; ++k) {
    const PairPoint& pp = pair.points[ps[k].j];
    xa[k] = ctx.ViewPoint2(pair.view_a, pp.index_a);
    xb[k] = ctx.ViewPoint2(pair.view_b, pp.index_b);
    xn[k] = {ps[k].seed->x, ps[k].seed->y};
    xn_norm[k] = (ctx.T_n * Homogeneous(xn[k])).head<2>();
    X[k] = pair.X[ps[k].j];
  }
  if (!CheckSeedSpread(ctx, pair, xa, xb, xn, why_not)) return false;

  // Robust linear resection: refit without seeds beyond outlier_sigmas robust sigmas.
  const double s_n = ctx.T_n(0, 0);
  const double floor_px = std::max(0.5 * pair.sigma_px, ctx.NoiseFloor());
  std::vector<char> inlier(S, 1);
  std::optional<Matrix34d> P;
  for (int round = 0; round < 4; ++round) {
    std::vector<Eigen::Vector4d> Xi;
    std::vector<Eigen::Vector2d> xi;
    for (size_t k = 0; k < S; ++k)
      if (inlier[k]) {
        Xi.push_back(X[k]);
        xi.push_back(xn_norm[k]);
      }
    P = ResectDlt(Xi, xi);
    if (!P) break;
    std::vector<double> r(S), r_in;
    for (size_t k = 0; k < S; ++k) {
      const Eigen::Vector3d y = *P * X[k];
      r[k] = y.z() != 0.0 ? (y.head<2>() / y.z() - xn_norm[k]).norm() / s_n : 1e300;
      if (inlier[k]) r_in.push_back(r[k]);
    }
    const double thr = opt.outlier_sigmas * std::max(RobustSigma2D(r_in), floor_px);
    std::vector<char> next(S);
    size_t n_in = 0;
    for (size_t k = 0; k < S; ++k)
      n_in += (next[k] = r[k] <= thr);
    if (n_in < static_cast<size_t>(kMinSeedsResection)) break;
    if (next == inlier) break;
    inlier = next;
  }
  if (!P) {
    std::snprintf(buf, sizeof(buf),
                  "%s: the seeds do not determine the novel camera (degenerate configuration)",
                  PairName(pair).c_str());
    *why_not = buf;
    return false;
  }
  for (size_t k = 0; k < S; ++k)
    if (!inlier[k]) link->rejected_seeds.push_back(ps[k].seed->id);

  // Joint ML refinement of the novel camera and the inlier seeds' points.
  BundleProblem prob;
  prob.cameras = {pair.P_a, pair.P_b, *P};
  prob.camera_fixed = {1, 1, 0};
  prob.camera_weight = {1.0, 1.0, 1.0 / s_n};
  std::vector<int> seed_point(S, -1);
  for (size_t k = 0; k < S; ++k) {
    if (!inlier[k]) continue;
    const int q = static_cast<int>(prob.points.size());
    seed_point[k] = q;
    prob.points.push_back(X[k]);
    prob.observations.push_back({0, q, xa[k]});
    prob.observations.push_back({1, q, xb[k]});
    prob.observations.push_back({2, q, xn_norm[k]});
  }
  const int n_in = static_cast<int>(prob.points.size());
  BundleOptions bo;
  bo.compute_covariance = true;
  bo.max_iterations = opt.refine ? 10 : 0;
  // The cost is ~ N sigma^2: a relative gain below 1e-7 moves no transferred point measurably.
  bo.relative_cost_tolerance = 1e-7;
  const BundleResult br = SolveBundle(prob, bo);
  const int dof = std::max(1, 3 * n_in - 11);
  const double sigma2 = std::max(br.final_cost / dof, 1e-30);
  const Matrix34d P_norm = prob.cameras[2];
  const Matrix34d P_pix = ctx.T_n_inv * P_norm;
  const Eigen::Matrix<double, 12, 12> K = LeftMultiplyMap(ctx.T_n_inv);
  const Eigen::Matrix<double, 12, 12> covP = sigma2 * K * br.camera_covariance[2] * K.transpose();
  link->P_novel = P_pix;
  link->iterations = br.iterations;
  link->P_novel_covariance = covP;
  double ss = 0.0;
  for (size_t k = 0; k < S; ++k) {
    if (!inlier[k]) continue;
    const Eigen::Vector3d y = P_pix * prob.points[seed_point[k]];
    ss += (y.head<2>() / y.z() - xn[k]).squaredNorm();
  }
  link->rms_px = std::sqrt(ss / n_in);

  // Every reconstructed point of the pair: x_novel ~ P_novel X, sigma by first-order propagation.
  std::vector<int> refined(pair.points.size(), -1);
  for (size_t k = 0; k < S; ++k)
    if (inlier[k]) refined[ps[k].j] = seed_point[k];
  for (size_t i = 0; i < pair.points.size(); ++i) {
    if (!pair.points[i].inlier) continue;
    TransferredPoint* tp = points->Get(pair.points[i].id);
    if (!tp) continue;
    const bool is_seed = refined[i] >= 0;
    const Eigen::Vector4d& Xi = is_seed ? prob.points[refined[i]] : pair.X[i];
    const Eigen::Matrix4d covX =
        is_seed ? Eigen::Matrix4d(sigma2 * br.point_covariance[refined[i]]) : pair.X_covariance[i];
    const Eigen::Vector3d y = P_pix * Xi;
    if (y.z() == 0.0) continue;
    const Eigen::Matrix2d cov = ProjectionCovariance(P_pix, covP, Xi, covX);
    Candidate c;
    c.x = y.head<2>() / y.z();
    c.sigma = std::sqrt(std::max(cov.trace() / 2.0, 1e-24));
    c.pair = pair_index;
    if (c.x.allFinite()) tp->candidates.push_back(c);
  }
  if (!link->rejected_seeds.empty()) {
    std::string ids;
    for (size_t k = 0; k < link->rejected_seeds.size() && k < 10; ++k)
      ids += (k ? ", " : "") + std::to_string(link->rejected_seeds[k]);
    std::snprintf(buf, sizeof(buf),
                  "%s: %zu seed(s) rejected as outliers (off the fitted view by > %.3g sigma): %s",
                  PairName(pair).c_str(), link->rejected_seeds.size(), opt.outlier_sigmas,
                  ids.c_str());
    ctx.warnings->push_back(buf);
  }
  return true;
}

bool RunHomographyPair(const Context& ctx, const PairGeometry& pair, int pair_index, PairLink* link,
                       Points* points, std::string* why_not) {
  link->view_a = pair.view_a;
  link->view_b = pair.view_b;
  link->model = "homography";
  const double floor_px = std::max(0.5 * pair.sigma_px, ctx.NoiseFloor());
  int used = 0;
  double rms_sum = 0.0;
  for (int side = 0; side < 2; ++side) {
    const int view = side == 0 ? pair.view_a : pair.view_b;
    auto [xs, xn, ids] = SeedsInView(ctx, view);
    if (xs.size() < static_cast<size_t>(kMinSeedsHomography)) continue;
    if (RmsDistanceFromBestLine(xn) < std::max(3.0 * floor_px, 0.5)) continue;
    std::vector<char> inlier(xs.size(), 1);
    std::optional<Eigen::Matrix3d> H;
    double sigma = floor_px;
    for (int round = 0; round < 4; ++round) {
      std::vector<Eigen::Vector2d> a, b;
      for (size_t k = 0; k < xs.size(); ++k)
        if (inlier[k]) {
          a.push_back(xs[k]);
          b.push_back(xn[k]);
        }
      H = EstimateHomographyDlt(a, b);
      if (!H) break;
      std::vector<double> r(xs.size()), r_in;
      for (size_t k = 0; k < xs.size(); ++k) {
        r[k] = HomographyTransferError(*H, xs[k], xn[k]);
        if (inlier[k]) r_in.push_back(r[k]);
      }
      sigma = std::max(RobustSigma2D(r_in), floor_px);
      std::vector<char> next(xs.size());
      size_t n_in = 0;
      for (size_t k = 0; k < xs.size(); ++k)
        n_in += (next[k] = r[k] <= ctx.options->outlier_sigmas * sigma);
      if (n_in < static_cast<size_t>(kMinSeedsHomography) || next == inlier) break;
      inlier = next;
    }
    if (!H) continue;
    double ss = 0.0;
    int n_in = 0;
    for (size_t k = 0; k < xs.size(); ++k) {
      if (!inlier[k]) {
        if (std::find(link->rejected_seeds.begin(), link->rejected_seeds.end(), ids[k]) ==
            link->rejected_seeds.end())
          link->rejected_seeds.push_back(ids[k]);
        continue;
      }
      const double e = HomographyTransferError(*H, xs[k], xn[k]);
      ss += e * e;
      ++n_in;
    }
    const double rms = std::sqrt(ss / std::max(1, n_in - 4));
    (side == 0 ? link->H_novel_from_a : link->H_novel_from_b) = *H;
    link->homography_fitted[size_t(side)] = true;
    rms_sum += rms;
    ++used;
    for (const PairPoint& pp : pair.points) {
      TransferredPoint* tp = points->Get(pp.id);
      if (!tp) continue;
      const Eigen::Vector3d y =
          *H * Homogeneous(ctx.ViewPoint2(view, side == 0 ? pp.index_a : pp.index_b));
      const auto x = Dehomogenize(y);
      if (!x) continue;
      Candidate c;
      c.x = *x;
      c.sigma = std::max(rms, 1e-12);
      c.pair = pair_index;
      c.direction = side;
      tp->candidates.push_back(c);
    }
  }
  if (used == 0) {
    *why_not = PairName(pair) + ": degenerate pair (homography model) but neither view shares " +
               std::to_string(kMinSeedsHomography) + " non-collinear seeds with the novel view";
    return false;
  }
  link->rms_px = rms_sum / used;
  ctx.warnings->push_back(
      PairName(pair) +
      ": a homography explains their points as well as F (planar scene or pure "
      "rotation): transferred by one homography per source view fitted to the seeds");
  return true;
}

bool EstimateSourceLink(const Context& ctx, int view, SourceLink* link,
                        std::vector<PointId>* rejected, std::string* why_not) {
  link->view = view;
  auto [xs, xn, ids] = SeedsInView(ctx, view);
  link->shared_seeds = static_cast<int>(xs.size());
  char buf[400];
  if (xs.size() < static_cast<size_t>(kMinSeedsFundamental)) {
    std::snprintf(
        buf, sizeof(buf),
        "source view %d shares %zu seeds with the novel view; this method needs at least %d per "
        "source view "
        "(the fundamental matrix has 7 degrees of freedom; the linear 8-point algorithm needs 8)",
        view, xs.size(), kMinSeedsFundamental);
    *why_not = buf;
    return false;
  }
  const auto F0 = EstimateFundamental8Point(xs, xn);
  if (!F0) {
    std::snprintf(buf, sizeof(buf),
                  "source view %d: its %zu seeds do not determine the fundamental matrix with the "
                  "novel view (coplanar or "
                  "collinear seeds)",
                  view, xs.size());
    *why_not = buf;
    return false;
  }
  const double floor_px = ctx.NoiseFloor();
  auto fit = FitTwoView(xs, xn, *F0, false, 15);
  if (!fit) {
    *why_not = "source view " + std::to_string(view) + ": the fundamental matrix fit failed";
    return false;
  }
  Eigen::Matrix3d F = fit->F_b_from_a;  // novel_from_src
  std::vector<double> sd(xs.size());
  for (size_t k = 0; k < xs.size(); ++k)
    sd[k] = SampsonDistance(F, xs[k], xn[k]);
  double sigma = std::max(Median(sd) / 0.6745, floor_px);
  bool outliers = false;
  for (double d : sd)
    outliers |= d > ctx.options->outlier_sigmas * sigma;
  std::vector<char> inlier(xs.size(), 1);
  if (outliers) {
    if (xs.size() >= 15) {
      std::vector<std::uint8_t> mask;
      const auto Fr = EstimateFundamentalMagsac(xs, xn, std::max(3.0 * sigma, 1.0), &mask);
      if (Fr) F = *Fr;
    }
    for (size_t k = 0; k < xs.size(); ++k)
      inlier[k] = SampsonDistance(F, xs[k], xn[k]) <= ctx.options->outlier_sigmas * sigma;
    std::vector<Eigen::Vector2d> a, b;
    for (size_t k = 0; k < xs.size(); ++k)
      if (inlier[k]) {
        a.push_back(xs[k]);
        b.push_back(xn[k]);
      }
    if (a.size() >= static_cast<size_t>(kMinSeedsFundamental)) {
      const auto F1 = EstimateFundamental8Point(a, b);
      if (F1) {
        auto refit = FitTwoView(a, b, *F1, false, 15);
        if (refit) F = refit->F_b_from_a;
      }
    }
    for (size_t k = 0; k < xs.size(); ++k)
      if (!inlier[k]) rejected->push_back(ids[k]);
  }
  link->F_novel_from_src = F / F.norm();
  const Epipoles e = FundamentalEpipoles(link->F_novel_from_src);
  link->epipole_in_src = e.in_a;
  link->epipole_in_novel = e.in_b;
  double ss = 0.0;
  int n = 0;
  for (size_t k = 0; k < xs.size(); ++k) {
    if (!inlier[k]) continue;
    const EpipolarResidual r = EpipolarDistances(link->F_novel_from_src, xs[k], xn[k]);
    ss += r.in_a * r.in_a + r.in_b * r.in_b;
    ++n;
  }
  link->rms_epipolar_px = n ? std::sqrt(ss / (2.0 * n)) : 0.0;
  return true;
}

void SourceLinkFromCamera(const Context& ctx, int view, const Matrix34d& P_src,
                          const Matrix34d& P_novel, int shared_seeds, SourceLink* link) {
  link->view = view;
  link->shared_seeds = shared_seeds;
  link->F_novel_from_src = FundamentalFromCameras(P_src, P_novel);
  link->epipole_in_src = (P_src * CameraCentre(P_novel)).normalized();
  link->epipole_in_novel = (P_novel * CameraCentre(P_src)).normalized();
  double ss = 0.0;
  int n = 0;
  for (const Seed& s : ctx.seeds) {
    const auto idx = ctx.geometry->views[view].Find(s.id);
    if (!idx) continue;
    const EpipolarResidual r =
        EpipolarDistances(link->F_novel_from_src, ctx.ViewPoint2(view, *idx), {s.x, s.y});
    ss += r.in_a * r.in_a + r.in_b * r.in_b;
    ++n;
  }
  link->rms_epipolar_px = n ? std::sqrt(ss / (2.0 * n)) : 0.0;
}

}  // namespace sv::transfer_internal
