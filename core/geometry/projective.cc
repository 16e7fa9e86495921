#include "core/geometry/projective.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "core/geometry/fundamental.h"

namespace sv {

void CanonicalCameras(const Eigen::Matrix3d& F, Matrix34d* P_a, Matrix34d* P_b) {
  const Epipoles e = FundamentalEpipoles(F);
  P_a->setZero();
  P_a->leftCols<3>().setIdentity();
  P_b->leftCols<3>() = CrossMatrix(e.in_b) * F;
  P_b->col(3) = e.in_b;
}

Eigen::Vector4d CameraCentre(const Matrix34d& P) {
  Eigen::Vector4d C;
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d m;
    int col = 0;
    for (int j = 0; j < 4; ++j)
      if (j != i) m.col(col++) = P.col(j);
    C(i) = ((i % 2) ? -1.0 : 1.0) * m.determinant();
  }
  return C;
}

Eigen::Matrix3d FundamentalFromCameras(const Matrix34d& P_a, const Matrix34d& P_b) {
  const Eigen::Vector4d C_a = CameraCentre(P_a);
  const Eigen::Vector3d e_b = P_b * C_a;
  // P_a^+ = P_a^T (P_a P_a^T)^-1.
  const Eigen::Matrix<double, 4, 3> Pa_pinv = P_a.transpose() * (P_a * P_a.transpose()).inverse();
  Eigen::Matrix3d F = CrossMatrix(e_b) * P_b * Pa_pinv;
  return F / F.norm();
}

Eigen::Vector4d TriangulateLinear(std::span<const Matrix34d> cameras,
                                  std::span<const Eigen::Vector2d> x) {
  const size_t n = cameras.size();
  Eigen::MatrixXd A(2 * n, 4);
  for (size_t i = 0; i < n; ++i) {
    const Matrix34d& P = cameras[i];
    A.row(2 * i) = x[i].x() * P.row(2) - P.row(0);
    A.row(2 * i + 1) = x[i].y() * P.row(2) - P.row(1);
  }
  // The least singular vector of A is the eigenvector of A^T A with the least eigenvalue: a
  // symmetric 4x4 eigensolver, several times faster than the SVD of the same matrix (per point of
  // every request's transfer and plan).
  const Eigen::Matrix4d M = A.transpose() * A;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
  return es.eigenvectors().col(0);
}

std::optional<Matrix34d> ResectDlt(std::span<const Eigen::Vector4d> X,
                                   std::span<const Eigen::Vector2d> x,
                                   std::span<const double> weights) {
  const size_t n = X.size();
  if (n < 6 || x.size() != n) return std::nullopt;
  Eigen::MatrixXd A(2 * n, 12);
  for (size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Eigen::RowVector4d Xt = X[i].transpose() / X[i].norm();
    A.row(2 * i) << w * Xt, Eigen::RowVector4d::Zero(), -w * x[i].x() * Xt;
    A.row(2 * i + 1) << Eigen::RowVector4d::Zero(), w * Xt, -w * x[i].y() * Xt;
  }
  Eigen::Matrix<double, 12, 12> R = Eigen::Matrix<double, 12, 12>::Zero();
  if (2 * n >= 12) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    R = qr.matrixQR().topRows<12>().triangularView<Eigen::Upper>();
  } else {
    R.topRows(2 * n) = A;
  }
  Eigen::JacobiSVD<Eigen::Matrix<double, 12, 12>> svd(R, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  if (!(s(0) > 0.0) || s(10) <= 1e-12 * s(0)) return std::nullopt;
  const Eigen::Matrix<double, 12, 1> p = svd.matrixV().col(11);
  Matrix34d P;
  P << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  return P;
}

std::optional<TwoViewFit> FitTwoView(std::span<const Eigen::Vector2d> x_in_a,
                                     std::span<const Eigen::Vector2d> x_in_b,
                                     const Eigen::Matrix3d& F_init, bool compute_covariance,
                                     int max_iterations) {
  const size_t n = x_in_a.size();
  if (n < 8 || x_in_b.size() != n) return std::nullopt;
  const Eigen::Matrix3d Ta = NormalizingTransform(x_in_a);
  const Eigen::Matrix3d Tb = NormalizingTransform(x_in_b);
  const Eigen::Matrix3d Ta_inv = Ta.inverse(), Tb_inv = Tb.inverse();
  const Eigen::Matrix3d Fn = Tb_inv.transpose() * F_init * Ta_inv;
  BundleProblem prob;
  prob.cameras.resize(2);
  CanonicalCameras(Fn / Fn.norm(), &prob.cameras[0], &prob.cameras[1]);
  prob.camera_fixed = {1, 0};
  prob.camera_weight = {1.0 / Ta(0, 0), 1.0 / Tb(0, 0)};
  prob.points.resize(n);
  prob.observations.reserve(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = (Ta * Homogeneous(x_in_a[i])).head<2>();
    const Eigen::Vector2d b = (Tb * Homogeneous(x_in_b[i])).head<2>();
    const Eigen::Vector2d xs[2] = {a, b};
    prob.points[i] = TriangulateLinear(prob.cameras, xs);
    prob.observations.push_back({0, static_cast<int>(i), a});
    prob.observations.push_back({1, static_cast<int>(i), b});
  }
  // Points that triangulate onto a principal plane (an exact epipole) cannot be projected; nudge
  // them off it so the solver can start (they are reported with a large covariance).
  for (auto& X : prob.points) {
    for (int c = 0; c < 2; ++c)
      if (std::abs((prob.cameras[c] * X).z()) < 1e-14) X += 1e-9 * Eigen::Vector4d(0, 0, 1, 1);
  }
  BundleOptions opt;
  opt.compute_covariance = compute_covariance;
  opt.max_iterations = max_iterations;
  const BundleResult r = SolveBundle(prob, opt);
  if (!std::isfinite(r.final_cost)) return std::nullopt;
  TwoViewFit fit;
  fit.iterations = r.iterations;
  fit.P_a = Ta_inv * prob.cameras[0];
  fit.P_b = Tb_inv * prob.cameras[1];
  // Orient: points in front of camera a, then camera b's sign by majority.
  int positive_b = 0;
  for (auto& X : prob.points) {
    if ((fit.P_a * X).z() < 0.0) X = -X;
    if ((fit.P_b * X).z() > 0.0) ++positive_b;
  }
  if (2 * positive_b < static_cast<int>(n)) fit.P_b = -fit.P_b;
  fit.X = std::move(prob.points);
  fit.F_b_from_a = FundamentalFromCameras(fit.P_a, fit.P_b);
  fit.reprojection_px2.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d ya = fit.P_a * fit.X[i], yb = fit.P_b * fit.X[i];
    fit.reprojection_px2[i] = (ya.head<2>() / ya.z() - x_in_a[i]).squaredNorm() +
                              (yb.head<2>() / yb.z() - x_in_b[i]).squaredNorm();
  }
  fit.sigma_px = n > 8 ? std::sqrt(r.final_cost / static_cast<double>(n - 7)) : 0.0;
  if (compute_covariance) fit.X_covariance = std::move(r.point_covariance);
  return fit;
}

}  // namespace sv
