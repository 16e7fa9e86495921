#include "core/mesh/photo_consistency.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>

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
  const size_t num_tri = tess.triangles.size();
  out.weight.assign(num_tri, 1.0f);
  out.plane.resize(num_tri);
  std::iota(out.plane.begin(), out.plane.end(), 0);
  out.moved_corners.assign(num_tri, 0);
  if (grey_v.empty() || grey_v.type() != CV_8U) return out;
  // Per partner and triangle: the homography of the triangle's plane from this view into the
  // partner (nullopt where the partner does not see its three corners, or degenerate).
  std::vector<std::vector<std::optional<Eigen::Matrix3d>>> w_from_v(partners.size());
  for (size_t p = 0; p < partners.size(); ++p) {
    const auto& part = partners[p];
    w_from_v[p].resize(num_tri);
    if (part.grey.empty()) continue;
    const Eigen::Vector3d e_in_v = NovelCentreInSrc(part.F_w_from_v);
    const Eigen::Vector3d e_in_w = SrcCentreInNovel(part.F_w_from_v);
    const Eigen::Matrix3d F_v_from_w = part.F_w_from_v.transpose();
    for (size_t t = 0; t < num_tri; ++t) {
      const auto& tri = tess.triangles[t];
      std::array<Eigen::Vector2d, 3> xv, xw;
      bool all = true;
      for (int k = 0; k < 3 && all; ++k) {
        const auto& x = part.x_in_w[size_t(tri.v[k])];
        all = x.has_value();
        if (all) xw[k] = *x, xv[k] = tess.vertices[size_t(tri.v[k])].x_in_src;
      }
      if (!all) continue;
      // w_from_v: "dst" = this view, "src" = the partner (triangle_homography.h).
      if (const auto H = TriangleSrcFromDst(xv, xw, e_in_v, e_in_w, &F_v_from_w))
        w_from_v[p][t] = H->src_from_dst;
    }
  }
  std::vector<Eigen::Vector2d> xs;
  std::vector<double> gv, a, b;
  // Consistency of triangle t's samples under plane c's homographies, best over the partners;
  // -1 when no partner compares enough samples. `which`: the best partner. `stride` > 1 scores
  // every stride-th sample only (a quick first look).
  const auto score = [&](int c, size_t* which = nullptr, size_t stride = 1) {
    double best = -1.0;
    for (size_t p = 0; p < partners.size(); ++p) {
      if (!w_from_v[p][size_t(c)]) continue;
      const Eigen::Matrix3d& H = *w_from_v[p][size_t(c)];
      a.clear();
      b.clear();
      for (size_t i = 0; i < xs.size(); i += stride) {
        const Eigen::Vector3d y = H * xs[i].homogeneous();
        if (!(y.z() > 0)) continue;
        const auto gw = Sample(partners[p].grey, y.x() / y.z(), y.y() / y.z());
        if (!gw) continue;
        a.push_back(gv[i]);
        b.push_back(*gw);
      }
      // The quick look needs its share of the minimum.
      if (int(a.size()) < std::max(1, options.min_samples / int(stride))) continue;
      double ma = 0, mb = 0;
      for (size_t i = 0; i < a.size(); ++i)
        ma += a[i], mb += b[i];
      ma /= double(a.size());
      mb /= double(b.size());
      double d = 0;
      for (size_t i = 0; i < a.size(); ++i)
        d += std::abs((a[i] - ma) - (b[i] - mb));
      d /= double(a.size());
      const double consistency = std::exp(-(d / options.tau_grey) * (d / options.tau_grey));
      if (consistency > best) {
        best = consistency;
        if (which) *which = p;
      }
    }
    return best;
  };
  std::vector<int> candidates;
  for (size_t t = 0; t < num_tri; ++t) {
    const auto& tri = tess.triangles[t];
    std::array<Eigen::Vector2d, 3> xv;
    for (int k = 0; k < 3; ++k)
      xv[k] = tess.vertices[size_t(tri.v[k])].x_in_src;
    const double area = 0.5 * std::abs(Orient2d(xv[0], xv[1], xv[2]));
    // Barycentric grid with about max_samples points strictly inside (0.5 px step at least).
    const int n =
        std::clamp(int(std::sqrt(2.0 * std::min<double>(options.max_samples, area))), 2, 64);
    xs.clear();
    gv.clear();
    for (int i = 1; i < n; ++i)
      for (int j = 1; i + j < n; ++j) {
        const double u = double(i) / n, w = double(j) / n;
        const Eigen::Vector2d x = xv[0] + u * (xv[1] - xv[0]) + w * (xv[2] - xv[0]);
        if (const auto g = Sample(grey_v, x.x(), x.y())) {
          xs.push_back(x);
          gv.push_back(*g);
        }
      }
    double best = score(int(t));
    // Only a triangle compared somewhere can be found inconsistent (one no partner sees all of
    // keeps its plane: nothing says it is wrong).
    if (options.select_planes && best >= 0 && best < options.replan_below) {
      // Every triangle sharing a corner with t (its edge neighbours among them).
      candidates.clear();
      for (int k = 0; k < 3; ++k)
        for (int j = tess.vertex_triangle_begin[size_t(tri.v[k])];
             j < tess.vertex_triangle_begin[size_t(tri.v[k]) + 1]; ++j)
          if (const int c = tess.vertex_triangles[size_t(j)]; c != int(t)) candidates.push_back(c);
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      double best_other = -1.0;
      int best_c = -1;
      size_t best_p = 0;
      // A first look at every 8th sample rejects most candidates (on real images nearly all)
      // at an eighth of the cost.
      const size_t stride = xs.size() >= 64 ? 8 : 1;
      for (const int c : candidates) {
        if (stride > 1 && score(c, nullptr, stride) < options.replan_min - 0.2) continue;
        size_t p = 0;
        const double s = score(c, &p);
        if (s < options.replan_min) continue;
        if (s > best_other) best_other = s, best_c = c, best_p = p;
      }
      if (best_c >= 0) {
        out.plane[t] = best_c;
        const auto& ct = tess.triangles[size_t(best_c)];
        const ConsistencyPartner& part = partners[best_p];
        const Eigen::Matrix3d& H = *w_from_v[best_p][size_t(best_c)];
        const double tol =
            std::max(options.on_plane_min_px, options.on_plane_sigmas * part.sigma_px);
        for (int k = 0; k < 3; ++k) {
          const int v = tri.v[k];
          if (v == ct.v[0] || v == ct.v[1] || v == ct.v[2]) continue;
          const auto& x_w = part.x_in_w[size_t(v)];
          const Eigen::Vector3d y = H * tess.vertices[size_t(v)].x_in_src.homogeneous();
          if (!x_w || !(y.z() > 0) || (y.hnormalized() - *x_w).norm() > tol)
            out.moved_corners[t] |= std::uint8_t(1u << k);
        }
        best = best_other;
        ++out.replanned;
      }
    }
    if (best < 0) continue;
    ++out.scored;
    if (best < 0.5) ++out.inconsistent;
    out.weight[t] = float(options.floor_weight + (1.0 - options.floor_weight) * best);
  }
  return out;
}

}  // namespace sv::mesh
