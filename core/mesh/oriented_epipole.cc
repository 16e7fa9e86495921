#include "core/mesh/oriented_epipole.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>

namespace sv::mesh {
namespace {

Eigen::Matrix3d GuessK(const Eigen::Vector2i& size, double focal) {
  const double f = focal > 0 ? focal : double(std::max(size.x(), size.y()));
  Eigen::Matrix3d K;
  K << f, 0, (size.x() - 1) / 2.0, 0, f, (size.y() - 1) / 2.0, 0, 0, 1;
  return K;
}

}  // namespace

Eigen::Vector3d NovelCentreInSrc(const Eigen::Matrix3d& F_novel_from_src) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(F_novel_from_src, Eigen::ComputeFullV);
  return svd.matrixV().col(2);
}

Eigen::Vector3d SrcCentreInNovel(const Eigen::Matrix3d& F_novel_from_src) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(F_novel_from_src, Eigen::ComputeFullU);
  return svd.matrixU().col(2);
}

std::optional<OrientedEpipoles> OrientEpipoles(const Eigen::Matrix3d& F_novel_from_src,
                                               const std::vector<Eigen::Vector2d>& x_in_src,
                                               const std::vector<Eigen::Vector2d>& x_in_novel,
                                               const Eigen::Vector2i& src_size,
                                               const Eigen::Vector2i& novel_size,
                                               const OrientationPrior& prior) {
  const size_t n = std::min(x_in_src.size(), x_in_novel.size());
  if (n == 0 || !F_novel_from_src.allFinite() || F_novel_from_src.norm() == 0) return std::nullopt;
  const Eigen::Matrix3d Ks = GuessK(src_size, prior.focal_src_px);
  const Eigen::Matrix3d Kn = GuessK(novel_size, prior.focal_novel_px);
  const Eigen::Matrix3d E = Kn.transpose() * F_novel_from_src * Ks;

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  Eigen::Matrix3d V = svd.matrixV();
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const std::array<Eigen::Matrix3d, 2> Rs = {U * W * V.transpose(),
                                             U * W.transpose() * V.transpose()};
  const Eigen::Vector3d u3 = U.col(2);

  // Normalized rays.
  std::vector<Eigen::Vector3d> a(n), b(n);
  const Eigen::Matrix3d Ks_inv = Ks.inverse(), Kn_inv = Kn.inverse();
  for (size_t i = 0; i < n; ++i) {
    a[i] = Ks_inv * x_in_src[i].homogeneous();
    b[i] = Kn_inv * x_in_novel[i].homogeneous();
  }

  struct Hypothesis {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    int in_front = 0;
  };
  std::vector<Hypothesis> hyps;
  for (const auto& R : Rs) {
    for (double s : {1.0, -1.0}) {
      Hypothesis h{R, s * u3, 0};
      // x_novel ~ R X + t with X = lambda a_i in the source camera frame: the depths (lambda in
      // the source, mu in the novel view) that best join the two rays, lambda R a + t ~ mu b (a
      // 2x2 least-squares solve per seed, where a 4x4 DLT per seed and hypothesis was a sixth of
      // a request's plan); in front of both cameras when both are positive.
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d ra = h.R * a[i];
        const Eigen::Vector3d& q = b[i];
        const double A = ra.dot(ra), B = ra.dot(q), C = q.dot(q);
        const double at = ra.dot(h.t), qt = q.dot(h.t);
        const double det = A * C - B * B;
        if (!(det > 1e-12 * A * C)) continue;  // Parallel rays: no depth.
        const double lambda = (B * qt - at * C) / det;
        const double mu = (A * qt - B * at) / det;
        if (lambda > 0 && mu > 0) ++h.in_front;
      }
      hyps.push_back(h);
    }
  }
  std::sort(hyps.begin(), hyps.end(),
            [](const Hypothesis& x, const Hypothesis& y) { return x.in_front > y.in_front; });
  const Hypothesis& best = hyps[0];
  if (best.in_front == 0) return std::nullopt;

  OrientedEpipoles out;
  // Novel centre in the source frame: C = -R^T t; its image K_s C orients the measured epipole.
  const Eigen::Vector3d C_novel = -best.R.transpose() * best.t;
  Eigen::Vector3d e_src = NovelCentreInSrc(F_novel_from_src);
  if (e_src.dot(Ks * C_novel) < 0) e_src = -e_src;
  // Source centre (origin) in the novel frame is t; its image is K_n t.
  Eigen::Vector3d e_novel = SrcCentreInNovel(F_novel_from_src);
  if (e_novel.dot(Kn * best.t) < 0) e_novel = -e_novel;
  out.novel_centre_in_src = e_src.normalized();
  out.src_centre_in_novel = e_novel.normalized();
  out.novel_in_front_of_src = out.novel_centre_in_src.z() > 0;
  out.src_in_front_of_novel = out.src_centre_in_novel.z() > 0;
  out.support = double(best.in_front) / double(n);
  // The runner-up with a different centre orientation (same R, -t is the chirality twin).
  out.runner_up_support = double(hyps[1].in_front) / double(n);
  return out;
}

}  // namespace sv::mesh
