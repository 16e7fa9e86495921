#include "core/views/metric_bundle.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace sv::views {
namespace {

Eigen::Matrix3d Cross(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// The residual's cost and IRLS weight under the Huber loss on its norm.
struct Robust {
  double cost = 0.0;
  double weight = 1.0;
};
Robust Huber(double squared, double delta) {
  if (delta <= 0.0 || squared <= delta * delta) return {squared, 1.0};
  const double s = std::sqrt(squared);
  return {2.0 * delta * s - delta * delta, delta / s};
}

// Where each camera's parameters live in the reduced (camera-side) system.
struct Layout {
  std::vector<int> pose;   // first of 6 (rotation vector, translation), -1 when fixed
  std::vector<int> focal;  // per camera: its group's parameter, -1 when fixed
  int size = 0;
};

Layout MakeLayout(const MetricBundleProblem& p) {
  Layout l;
  const int n = int(p.cameras.size());
  l.pose.assign(size_t(n), -1);
  l.focal.assign(size_t(n), -1);
  for (int c = 1; c < n; ++c) {
    l.pose[size_t(c)] = l.size;
    l.size += 6;
  }
  if (p.refine_focal) {
    std::vector<int> group_param;
    for (int c = 0; c < n; ++c) {
      const int g = p.focal_group.empty() ? c : p.focal_group[size_t(c)];
      if (g >= int(group_param.size())) group_param.resize(size_t(g) + 1, -1);
      if (group_param[size_t(g)] < 0) group_param[size_t(g)] = l.size++;
      l.focal[size_t(c)] = group_param[size_t(g)];
    }
  }
  return l;
}

double TotalCost(const MetricBundleProblem& p, const std::vector<char>& used, double delta) {
  double cost = 0.0;
  for (const MetricObservation& o : p.observations)
    if (used[size_t(o.point)]) cost += Huber(MetricResidual(p, o).squaredNorm(), delta).cost;
  return cost;
}

// Gauss-Newton normal equations with IRLS weights: U (camera side), V per point, W the coupling.
struct NormalEquations {
  Eigen::MatrixXd U;
  Eigen::VectorXd gc;
  std::vector<Eigen::Matrix3d> V;
  std::vector<Eigen::Vector3d> gp;
  std::vector<Eigen::MatrixXd> W;
};

NormalEquations BuildNormalEquations(const MetricBundleProblem& problem, const Layout& layout,
                                     const std::vector<char>& used, double delta) {
  const int nc = layout.size;
  const size_t np = problem.points.size();
  NormalEquations ne;
  ne.U = Eigen::MatrixXd::Zero(nc, nc);
  ne.gc = Eigen::VectorXd::Zero(nc);
  ne.V.assign(np, Eigen::Matrix3d::Zero());
  ne.gp.assign(np, Eigen::Vector3d::Zero());
  ne.W.assign(np, Eigen::MatrixXd::Zero(nc, 3));
  for (const MetricObservation& o : problem.observations) {
    if (!used[size_t(o.point)]) continue;
    const MetricCamera& cam = problem.cameras[size_t(o.camera)];
    const Eigen::Vector3d& X = problem.points[size_t(o.point)];
    const Eigen::Vector3d RX = cam.R * X;
    const Eigen::Vector3d xc = RX + cam.t;
    if (!(xc.z() > 1e-12)) continue;  // Behind the camera: no usable linearization.
    const double iz = 1.0 / xc.z();
    Eigen::Matrix<double, 2, 3> d_xc;
    d_xc << iz, 0, -xc.x() * iz * iz, 0, iz, -xc.y() * iz * iz;
    d_xc *= cam.focal_px;
    const Eigen::Vector2d r = cam.focal_px * xc.head<2>() * iz + cam.principal_point - o.x;
    const double w = Huber(r.squaredNorm(), delta).weight;
    // Camera-side Jacobian: 6 pose entries (when free) and the focal length (when refined).
    Eigen::Matrix<double, 2, 7> jc = Eigen::Matrix<double, 2, 7>::Zero();
    int idx[7];
    int m = 0;
    const int pose = layout.pose[size_t(o.camera)];
    if (pose >= 0) {
      jc.block<2, 3>(0, 0) = -d_xc * Cross(RX);
      jc.block<2, 3>(0, 3) = d_xc;
      for (int q = 0; q < 6; ++q)
        idx[m++] = pose + q;
    }
    const int focal = layout.focal[size_t(o.camera)];
    if (focal >= 0) {
      jc.col(m) = xc.head<2>() * iz;
      idx[m++] = focal;
    }
    const Eigen::Matrix<double, 2, 3> jp = d_xc * cam.R;
    const size_t k = size_t(o.point);
    ne.V[k] += w * jp.transpose() * jp;
    ne.gp[k] += w * jp.transpose() * r;
    for (int a = 0; a < m; ++a) {
      ne.gc(idx[a]) += w * jc.col(a).dot(r);
      ne.W[k].row(idx[a]) += w * jc.col(a).transpose() * jp;
      for (int b = 0; b < m; ++b)
        ne.U(idx[a], idx[b]) += w * jc.col(a).dot(jc.col(b));
    }
  }
  return ne;
}

std::vector<char> UsedPoints(const MetricBundleProblem& problem) {
  std::vector<int> seen(problem.points.size(), 0);
  for (const MetricObservation& o : problem.observations)
    ++seen[size_t(o.point)];
  std::vector<char> used(problem.points.size());
  for (size_t k = 0; k < used.size(); ++k)
    used[k] = seen[k] >= 2;
  return used;
}

}  // namespace

std::vector<double> FocalStandardDeviations(const MetricBundleProblem& problem, double sigma_px) {
  const Layout layout = MakeLayout(problem);
  const std::vector<char> used = UsedPoints(problem);
  const NormalEquations ne = BuildNormalEquations(problem, layout, used, 0.0);
  Eigen::MatrixXd S = ne.U;
  for (size_t k = 0; k < problem.points.size(); ++k) {
    if (!used[k]) continue;
    const Eigen::Matrix3d Vi = ne.V[k].inverse();
    if (!Vi.allFinite()) continue;
    S.noalias() -= ne.W[k] * Vi * ne.W[k].transpose();
  }
  // The scale gauge (every camera translation and point scaled about camera 0, which is held
  // fixed) leaves S singular along n = (0, t_c) per camera. Fixing it with a penalty along n keeps
  // every other flat direction - a true degeneracy of the data - singular, so it shows as an
  // infinite or huge variance instead of being projected away as a pseudo-inverse would.
  Eigen::VectorXd n = Eigen::VectorXd::Zero(layout.size);
  for (size_t c = 0; c < problem.cameras.size(); ++c)
    if (const int pose = layout.pose[c]; pose >= 0) n.segment<3>(pose + 3) = problem.cameras[c].t;
  if (n.norm() > 0)
    S += (S.trace() / double(std::max(1, layout.size))) * n * n.transpose() / n.squaredNorm();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(S);
  const Eigen::MatrixXd cov = lu.isInvertible()
                                  ? Eigen::MatrixXd(lu.inverse())
                                  : Eigen::MatrixXd::Constant(layout.size, layout.size, INFINITY);
  std::vector<double> out(problem.cameras.size(), INFINITY);
  for (size_t c = 0; c < problem.cameras.size(); ++c)
    if (const int f = layout.focal[c]; f >= 0 && cov(f, f) >= 0 && std::isfinite(cov(f, f)))
      out[c] = sigma_px * std::sqrt(cov(f, f));
  return out;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Cross(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector2d MetricResidual(const MetricBundleProblem& problem, const MetricObservation& o) {
  return problem.cameras[size_t(o.camera)].Project(problem.points[size_t(o.point)]) - o.x;
}

MetricBundleResult SolveMetricBundle(MetricBundleProblem& problem,
                                     const MetricBundleOptions& options) {
  MetricBundleResult result;
  const Layout layout = MakeLayout(problem);
  const size_t np = problem.points.size();
  const std::vector<char> used = UsedPoints(problem);
  const double delta = options.huber_px;
  double cost = TotalCost(problem, used, delta);
  result.initial_cost = cost;
  double lambda = 1e-4;
  const int nc = layout.size;

  for (int iter = 0; iter < options.max_iterations; ++iter) {
    const NormalEquations ne = BuildNormalEquations(problem, layout, used, delta);
    const Eigen::MatrixXd& U = ne.U;
    const Eigen::VectorXd& gc = ne.gc;
    const std::vector<Eigen::Matrix3d>& V = ne.V;
    const std::vector<Eigen::Vector3d>& gp = ne.gp;
    const std::vector<Eigen::MatrixXd>& W = ne.W;
    // Damped steps until one lowers the cost.
    bool accepted = false;
    for (int attempt = 0; attempt < 12 && !accepted; ++attempt) {
      Eigen::MatrixXd S = U;
      Eigen::VectorXd b = gc;
      for (int a = 0; a < nc; ++a)
        S(a, a) += lambda * std::max(U(a, a), 1e-9);
      std::vector<Eigen::Matrix3d> Vinv(np);
      for (size_t k = 0; k < np; ++k) {
        if (!used[k]) continue;
        Eigen::Matrix3d Vd = V[k];
        for (int a = 0; a < 3; ++a)
          Vd(a, a) += lambda * std::max(V[k](a, a), 1e-9);
        Vinv[k] = Vd.inverse();
        if (nc > 0) {
          const Eigen::MatrixXd WV = W[k] * Vinv[k];
          S.noalias() -= WV * W[k].transpose();
          b.noalias() -= WV * gp[k];
        }
      }
      Eigen::VectorXd dc = Eigen::VectorXd::Zero(nc);
      if (nc > 0) dc = S.ldlt().solve(-b);
      if (!dc.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      MetricBundleProblem trial = problem;
      for (size_t c = 0; c < trial.cameras.size(); ++c) {
        MetricCamera& cam = trial.cameras[c];
        if (const int pose = layout.pose[c]; pose >= 0) {
          cam.R = RotationFromVector(dc.segment<3>(pose)) * cam.R;
          cam.t += dc.segment<3>(pose + 3);
        }
      }
      // A shared focal length is one parameter: apply it once per group.
      std::vector<char> focal_done(size_t(nc), 0);
      std::vector<double> new_focal(size_t(nc), 0.0);
      for (size_t c = 0; c < trial.cameras.size(); ++c) {
        const int f = layout.focal[c];
        if (f < 0) continue;
        if (!focal_done[size_t(f)]) {
          new_focal[size_t(f)] = trial.cameras[c].focal_px + dc(f);
          focal_done[size_t(f)] = 1;
        }
        trial.cameras[c].focal_px = new_focal[size_t(f)];
      }
      bool focal_ok = true;
      for (const MetricCamera& cam : trial.cameras)
        focal_ok = focal_ok && cam.focal_px > 1e-3;
      for (size_t k = 0; k < np; ++k) {
        if (!used[k]) continue;
        Eigen::Vector3d rhs = -gp[k];
        if (nc > 0) rhs.noalias() -= W[k].transpose() * dc;
        trial.points[k] += Vinv[k] * rhs;
      }
      const double trial_cost = focal_ok ? TotalCost(trial, used, delta) : INFINITY;
      if (std::isfinite(trial_cost) && trial_cost < cost) {
        const double gain = (cost - trial_cost) / std::max(cost, 1e-300);
        problem = std::move(trial);
        cost = trial_cost;
        lambda = std::max(lambda * 0.3, 1e-12);
        accepted = true;
        if (gain < options.relative_cost_tolerance || cost < 1e-24) result.converged = true;
      } else {
        lambda *= 10.0;
      }
    }
    result.iterations = iter + 1;
    if (!accepted) {
      result.converged = true;  // No step lowers the cost: a minimum to the precision available.
      break;
    }
    if (result.converged) break;
  }
  if (options.normalize_scale && problem.cameras.size() >= 2) {
    const Eigen::Vector3d c0 = problem.cameras[0].Center();
    const double s = (problem.cameras[1].Center() - c0).norm();
    if (s > 1e-12) {
      for (MetricCamera& cam : problem.cameras) {
        const Eigen::Vector3d c = c0 + (cam.Center() - c0) / s;
        cam.t = -cam.R * c;
      }
      for (Eigen::Vector3d& X : problem.points)
        X = c0 + (X - c0) / s;
    }
  }
  result.final_cost = cost;
  double sq = 0.0;
  int n = 0;
  for (const MetricObservation& o : problem.observations)
    if (used[size_t(o.point)]) {
      sq += MetricResidual(problem, o).squaredNorm();
      ++n;
    }
  result.rms_px = n ? std::sqrt(sq / n) : 0.0;
  return result;
}

}  // namespace sv::views
