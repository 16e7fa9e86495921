#include "core/mesh/planar_groups.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <numeric>
#include <optional>

#include "core/mesh/oriented_epipole.h"
#include "core/mesh/triangle_homography.h"

namespace sv::mesh {
namespace {

Eigen::Matrix3d Normalizing(const std::vector<Eigen::Vector2d>& x) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : x)
    c += p;
  c /= double(x.size());
  double d = 0;
  for (const auto& p : x)
    d += (p - c).norm();
  d /= double(x.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

}  // namespace

std::optional<FittedHomography> FitHomography(const std::vector<Eigen::Vector2d>& src,
                                              const std::vector<Eigen::Vector2d>& dst) {
  const size_t n = src.size();
  if (n < 4 || dst.size() != n) return std::nullopt;
  const Eigen::Matrix3d Ts = Normalizing(src), Td = Normalizing(dst);
  Eigen::MatrixXd A(2 * n, 9);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = Ts * src[i].homogeneous();
    const Eigen::Vector3d b = Td * dst[i].homogeneous();
    A.row(2 * i) << 0, 0, 0, -b.z() * a.transpose(), b.y() * a.transpose();
    A.row(2 * i + 1) << b.z() * a.transpose(), 0, 0, 0, -b.x() * a.transpose();
  }
  // A's singular values and right vectors through its 9x9 triangular factor R (the same ones):
  // fixed-size work instead of work on a 2n x 9 matrix.
  Eigen::Matrix<double, 9, 9> R = Eigen::Matrix<double, 9, 9>::Zero();
  if (A.rows() >= 9) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    R = qr.matrixQR().topRows<9>().triangularView<Eigen::Upper>();
  } else {
    R.topRows(A.rows()) = A;
  }
  // Its right singular vectors are the eigenvectors of R^T R (= A^T A): a symmetric eigensolver,
  // a fraction of the 9x9 SVD's time (this runs per planar group of every request). The squared
  // matrix loses the small end of the spectrum to rounding, so (1) the singular values that the
  // degeneracy test compares are taken as |R v|, accurate for any unit v, and (2) the null vector
  // is refined on R itself: with its largest component k fixed to 1, the least-squares solution
  // of R h = 0 over the other eight (exact for exact points, like the SVD's).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(R.transpose() * R);
  if (es.info() != Eigen::Success) return std::nullopt;
  // Degenerate (collinear points): a second null direction.
  const double s1 = (R * es.eigenvectors().col(8)).norm();
  const double s8 = (R * es.eigenvectors().col(1)).norm();
  if (!(s8 >= 1e-9 * s1)) return std::nullopt;
  Eigen::Matrix<double, 9, 1> h = es.eigenvectors().col(0);
  int k = 0;
  h.cwiseAbs().maxCoeff(&k);
  Eigen::Matrix<double, 9, 8> Rk;
  for (int c = 0, j = 0; c < 9; ++c)
    if (c != k) Rk.col(j++) = R.col(c);
  const Eigen::Matrix<double, 8, 1> rest = Rk.householderQr().solve(-R.col(k));
  if (rest.allFinite()) {
    for (int c = 0, j = 0; c < 9; ++c)
      h(c) = c == k ? 1.0 : rest(j++);
  }
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  FittedHomography out;
  out.dst_from_src = Td.inverse() * Hn * Ts;
  if (!out.dst_from_src.allFinite()) return std::nullopt;
  // Signed so that the points map with a positive third coordinate (the null vector's sign is
  // the solver's choice; callers test w > 0 for a point in front).
  int positive = 0;
  for (size_t i = 0; i < n; ++i)
    positive += (out.dst_from_src * src[i].homogeneous()).z() > 0;
  if (2 * positive < int(n)) out.dst_from_src = -out.dst_from_src;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d y = out.dst_from_src * src[i].homogeneous();
    if (!(std::abs(y.z()) > 0)) return std::nullopt;
    out.max_residual_px = std::max(out.max_residual_px, (y.hnormalized() - dst[i]).norm());
  }
  return out;
}

void GroupCorners(const ViewTessellation& tess, const std::vector<int>& vertices,
                  const ConsistencyPartner& partner, std::vector<Eigen::Vector2d>* xv,
                  std::vector<Eigen::Vector2d>* xw) {
  xv->clear();
  xw->clear();
  for (int v : vertices)
    if (const auto& x = partner.x_in_w[size_t(v)]) {
      xv->push_back(tess.vertices[size_t(v)].x_in_src);
      xw->push_back(*x);
    }
}

PlanarGroups FindPlanarGroups(const ViewTessellation& tess,
                              const std::vector<ConsistencyPartner>& partners,
                              const TriangleConsistency& consistency,
                              const PlanarGroupOptions& options) {
  const size_t num_tri = tess.triangles.size();
  PlanarGroups out;
  out.group_of_triangle.assign(num_tri, -1);
  if (partners.empty()) return out;
  // The partner that sees most vertices decides (one view's geometry for the whole group).
  size_t best_p = 0, best_seen = 0;
  for (size_t p = 0; p < partners.size(); ++p) {
    size_t seen = 0;
    for (const auto& x : partners[p].x_in_w)
      seen += x.has_value();
    if (seen > best_seen) best_seen = seen, best_p = p;
  }
  const ConsistencyPartner& part = partners[best_p];
  out.partner = int(best_p);
  out.partner_view = part.view;
  const double tol = std::max(options.min_px, options.sigmas * part.sigma_px);
  const Eigen::Vector3d e_in_v = NovelCentreInSrc(part.F_w_from_v);
  const Eigen::Vector3d e_in_w = SrcCentreInNovel(part.F_w_from_v);
  const Eigen::Matrix3d F_v_from_w = part.F_w_from_v.transpose();
  const auto seen = [&](int v) { return part.x_in_w[size_t(v)].has_value(); };
  std::vector<char> candidate(num_tri, 0);
  for (size_t t = 0; t < num_tri; ++t) {
    const auto& v = tess.triangles[t].v;
    const bool own = consistency.plane.size() != num_tri || consistency.plane[t] == v;
    candidate[t] = own && seen(v[0]) && seen(v[1]) && seen(v[2]);
  }
  std::vector<int> order(num_tri);
  std::iota(order.begin(), order.end(), 0);
  const auto area = [&](int t) {
    const auto& v = tess.triangles[size_t(t)].v;
    return std::abs(Orient2d(tess.vertices[size_t(v[0])].x_in_src,
                             tess.vertices[size_t(v[1])].x_in_src,
                             tess.vertices[size_t(v[2])].x_in_src));
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area(a) > area(b); });
  std::vector<int> group_of(num_tri, -1);
  for (const int seed : order) {
    if (!candidate[size_t(seed)] || group_of[size_t(seed)] >= 0) continue;
    // The seed's own plane: eq. (2) into the partner.
    std::array<Eigen::Vector2d, 3> xv, xw;
    for (int k = 0; k < 3; ++k) {
      const int v = tess.triangles[size_t(seed)].v[k];
      xv[k] = tess.vertices[size_t(v)].x_in_src;
      xw[k] = *part.x_in_w[size_t(v)];
    }
    const auto H0 = TriangleSrcFromDst(xv, xw, e_in_v, e_in_w, &F_v_from_w);
    if (!H0) continue;
    Eigen::Matrix3d w_from_v = H0->src_from_dst;
    std::vector<int> members = {seed}, verts(tess.triangles[size_t(seed)].v.begin(),
                                             tess.triangles[size_t(seed)].v.end());
    std::sort(verts.begin(), verts.end());
    const int id = int(out.vertices.size());
    group_of[size_t(seed)] = id;
    const auto on_plane = [&](int v) {
      const Eigen::Vector3d y = w_from_v * tess.vertices[size_t(v)].x_in_src.homogeneous();
      return y.z() != 0 && (y.hnormalized() - *part.x_in_w[size_t(v)]).norm() <= tol;
    };
    // Refit on every added vertex while the group is small; past kRefitEvery vertices only when
    // it has grown by 1/kRefitEvery since the last fit (a large facet's plane hardly moves with one
    // more vertex, and refitting at every vertex made a ground of 2,000 points cost seconds).
    constexpr size_t kRefitEvery = 32;
    size_t fitted_size = 0;
    for (size_t i = 0; i < members.size(); ++i) {
      for (const int u : tess.triangles[size_t(members[i])].neighbour) {
        if (u < 0 || !candidate[size_t(u)] || group_of[size_t(u)] >= 0) continue;
        bool fits = true;
        std::vector<int> added;
        for (const int v : tess.triangles[size_t(u)].v)
          if (!std::binary_search(verts.begin(), verts.end(), v)) {
            fits = fits && on_plane(v);
            added.push_back(v);
          }
        if (!fits) continue;
        group_of[size_t(u)] = id;
        members.push_back(u);
        if (!added.empty()) {
          verts.insert(verts.end(), added.begin(), added.end());
          std::sort(verts.begin(), verts.end());
          if (verts.size() > kRefitEvery && verts.size() < fitted_size + fitted_size / kRefitEvery)
            continue;
          fitted_size = verts.size();
          // Refit on every vertex: the plane of the whole group, not of the seed alone.
          std::vector<Eigen::Vector2d> a, b;
          GroupCorners(tess, verts, part, &a, &b);
          if (const auto fit = FitHomography(a, b); fit && fit->max_residual_px <= tol)
            w_from_v = fit->dst_from_src;
        }
      }
    }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    if (int(verts.size()) < options.min_vertices) {
      for (int t : members)
        group_of[size_t(t)] = -2;  // Tried: stays alone.
      continue;
    }
    out.vertices.push_back(verts);
    out.grouped_triangles += int(members.size());
  }
  for (size_t t = 0; t < num_tri; ++t)
    out.group_of_triangle[t] = group_of[t] >= 0 ? group_of[t] : -1;
  return out;
}

}  // namespace sv::mesh
