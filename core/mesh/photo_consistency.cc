#include "core/mesh/photo_consistency.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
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
  for (size_t t = 0; t < num_tri; ++t)
    out.plane[t] = tess.triangles[t].v;
  out.moved_corners.assign(num_tri, 0);
  if (grey_v.empty() || grey_v.type() != CV_8U) return out;
  std::vector<char> placeable(tess.vertices.size(), 0);
  for (const auto& part : partners)
    for (size_t v = 0; v < tess.vertices.size() && v < part.x_in_w.size(); ++v)
      placeable[v] = placeable[v] || part.x_in_w[v].has_value();
  // Per partner: epipoles and F from it, and the plane homographies (this view -> partner) of the
  // vertex triples asked for so far (nullopt where the partner does not see all three, or the
  // four points are degenerate).
  struct PartnerGeometry {
    Eigen::Vector3d e_in_v, e_in_w;
    Eigen::Matrix3d F_v_from_w;
    std::map<std::array<int, 3>, std::optional<Eigen::Matrix3d>> w_from_v;
  };
  std::vector<PartnerGeometry> geo(partners.size());
  for (size_t p = 0; p < partners.size(); ++p) {
    geo[p].e_in_v = NovelCentreInSrc(partners[p].F_w_from_v);
    geo[p].e_in_w = SrcCentreInNovel(partners[p].F_w_from_v);
    geo[p].F_v_from_w = partners[p].F_w_from_v.transpose();
  }
  const auto homography = [&](const std::array<int, 3>& plane,
                              size_t p) -> const std::optional<Eigen::Matrix3d>& {
    auto [it, inserted] = geo[p].w_from_v.try_emplace(plane);
    if (!inserted || partners[p].grey.empty()) return it->second;
    std::array<Eigen::Vector2d, 3> xv, xw;
    for (int k = 0; k < 3; ++k) {
      const auto& x = partners[p].x_in_w[size_t(plane[k])];
      if (!x) return it->second;
      xw[k] = *x;
      xv[k] = tess.vertices[size_t(plane[k])].x_in_src;
    }
    // w_from_v: "dst" = this view, "src" = the partner (triangle_homography.h).
    if (const auto H = TriangleSrcFromDst(xv, xw, geo[p].e_in_v, geo[p].e_in_w, &geo[p].F_v_from_w))
      it->second = H->src_from_dst;
    return it->second;
  };
  std::vector<Eigen::Vector2d> xs;
  std::vector<double> gv, a, b;
  // Consistency of the current triangle's samples under `plane`'s homographies, best over the
  // partners; -1 when no partner compares enough samples. `which`: the best partner. `stride` > 1
  // scores every stride-th sample only (a quick first look).
  const double tau = options.tau_grey;
  const auto score = [&](const std::array<int, 3>& plane, size_t* which = nullptr,
                         size_t stride = 1) {
    double best = -1.0;
    for (size_t p = 0; p < partners.size(); ++p) {
      const std::optional<Eigen::Matrix3d>& H = homography(plane, p);
      if (!H) continue;
      a.clear();
      b.clear();
      for (size_t i = 0; i < xs.size(); i += stride) {
        const Eigen::Vector3d y = *H * xs[i].homogeneous();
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
      const double consistency = std::exp(-(d / tau) * (d / tau));
      if (consistency > best) {
        best = consistency;
        if (which) *which = p;
      }
    }
    return best;
  };
  // The samples of triangle t: a barycentric grid with about max_samples points strictly inside
  // (0.5 px step at least).
  const auto sample = [&](size_t t) {
    const auto& tri = tess.triangles[t];
    std::array<Eigen::Vector2d, 3> xv;
    for (int k = 0; k < 3; ++k)
      xv[k] = tess.vertices[size_t(tri.v[k])].x_in_src;
    const double area = 0.5 * std::abs(Orient2d(xv[0], xv[1], xv[2]));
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
  };
  std::vector<std::array<int, 3>> candidates;
  for (size_t t = 0; t < num_tri; ++t) {
    const auto& tri = tess.triangles[t];
    sample(t);
    double mean = 0, var = 0;
    for (double g : gv)
      mean += g;
    mean /= double(std::max<size_t>(1, gv.size()));
    for (double g : gv)
      var += (g - mean) * (g - mean);
    const bool flat =
        gv.size() >= 3 && std::sqrt(var / double(gv.size())) < options.min_texture_grey;
    if (flat) {
      ++out.flat;
      continue;
    }
    int own_placed = 0;
    for (int k = 0; k < 3; ++k)
      own_placed += placeable[size_t(tri.v[k])];
    double best = own_placed == 3 ? score(tri.v) : -1.0;
    // Only a triangle compared somewhere can be found inconsistent (one no partner sees all of
    // keeps its plane: nothing says it is wrong); a triangle with a corner the transfer cannot
    // place needs a plane in any case.
    const bool misplaced = own_placed < 3 && own_placed > 0;
    if (options.select_planes && (misplaced || (best >= 0 && best < options.replan_below))) {
      // Every fully placeable triangle sharing a corner with t (its edge neighbours among them).
      candidates.clear();
      for (int k = 0; k < 3; ++k)
        for (int j = tess.vertex_triangle_begin[size_t(tri.v[k])];
             j < tess.vertex_triangle_begin[size_t(tri.v[k]) + 1]; ++j) {
          const int c = tess.vertex_triangles[size_t(j)];
          const auto& cv = tess.triangles[size_t(c)].v;
          if (c != int(t) && placeable[size_t(cv[0])] && placeable[size_t(cv[1])] &&
              placeable[size_t(cv[2])])
            candidates.push_back(cv);
        }
      if (misplaced) {
        // Planes through t's placeable corners and placeable neighbours of its other corners: a
        // face whose triangles all touch a T-junction has no triangle of its own placeable
        // corners, but its plane is still that of three of them. (Offered to triangles with a
        // placeable plane of their own too, such triples chose wrong planes on weak texture: the
        // plane-selection test's noise-free case.)
        std::vector<int> fixed, around;
        for (int k = 0; k < 3; ++k) {
          const int v = tri.v[k];
          if (placeable[size_t(v)]) {
            fixed.push_back(v);
            continue;
          }
          for (int j = tess.vertex_triangle_begin[size_t(v)];
               j < tess.vertex_triangle_begin[size_t(v) + 1]; ++j)
            for (int u : tess.triangles[size_t(tess.vertex_triangles[size_t(j)])].v)
              if (placeable[size_t(u)] && u != tri.v[0] && u != tri.v[1] && u != tri.v[2])
                around.push_back(u);
        }
        std::sort(around.begin(), around.end());
        around.erase(std::unique(around.begin(), around.end()), around.end());
        if (fixed.size() == 2) {
          for (int u : around)
            candidates.push_back({fixed[0], fixed[1], u});
        } else {
          for (size_t i = 0; i < around.size() && i < 12; ++i)
            for (size_t j = i + 1; j < around.size() && j < 12; ++j)
              candidates.push_back({fixed[0], around[i], around[j]});
        }
      }
      for (auto& c : candidates)
        std::sort(c.begin(), c.end());
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      double best_other = -1.0;
      std::optional<std::array<int, 3>> best_c;
      size_t best_p = 0;
      // A first look at every 8th sample rejects most candidates (on real images nearly all)
      // at an eighth of the cost; a misplaced triangle takes the best that is clearly consistent.
      const double accept = misplaced ? options.place_min : options.replan_min;
      const size_t stride = xs.size() >= 64 ? 8 : 1;
      // A misplaced triangle's candidates that match equally well are told apart by geometry:
      // the plane of a facet passes through more of the placeable vertices around the triangle
      // (its other corners, seen where the partner says) than a plane across two surfaces.
      std::vector<int> ring;
      if (misplaced) {
        for (int k = 0; k < 3; ++k)
          for (int j = tess.vertex_triangle_begin[size_t(tri.v[k])];
               j < tess.vertex_triangle_begin[size_t(tri.v[k]) + 1]; ++j)
            for (int u : tess.triangles[size_t(tess.vertex_triangles[size_t(j)])].v)
              if (placeable[size_t(u)]) ring.push_back(u);
        std::sort(ring.begin(), ring.end());
        ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      }
      const auto support = [&](const std::array<int, 3>& c, size_t p) {
        const std::optional<Eigen::Matrix3d>& H = homography(c, p);
        if (!H) return 0;
        const double tol =
            std::max(options.on_plane_min_px, options.on_plane_sigmas * partners[p].sigma_px);
        int n = 0;
        for (int u : ring) {
          const auto& x_w = partners[p].x_in_w[size_t(u)];
          if (!x_w) continue;
          const Eigen::Vector3d y = *H * tess.vertices[size_t(u)].x_in_src.homogeneous();
          n += y.z() > 0 && (y.hnormalized() - *x_w).norm() <= tol;
        }
        return n;
      };
      int best_support = -1;
      for (const auto& c : candidates) {
        if (stride > 1 && !misplaced && score(c, nullptr, stride) < accept - 0.2) continue;
        size_t p = 0;
        const double s = score(c, &p);
        if (s < accept) continue;
        const int n = misplaced ? support(c, p) : 0;
        if (n < best_support || (n == best_support && s <= best_other)) continue;
        best_other = s, best_c = c, best_p = p, best_support = n;
      }
      if (best_c) {
        out.plane[t] = *best_c;
        const ConsistencyPartner& part = partners[best_p];
        const Eigen::Matrix3d& H = *homography(*best_c, best_p);
        const double tol =
            std::max(options.on_plane_min_px, options.on_plane_sigmas * part.sigma_px);
        for (int k = 0; k < 3; ++k) {
          const int v = tri.v[k];
          if (v == (*best_c)[0] || v == (*best_c)[1] || v == (*best_c)[2]) continue;
          const auto& x_w = part.x_in_w[size_t(v)];
          const Eigen::Vector3d y = H * tess.vertices[size_t(v)].x_in_src.homogeneous();
          if (!placeable[size_t(v)] || !x_w || !(y.z() > 0) ||
              (y.hnormalized() - *x_w).norm() > tol)
            out.moved_corners[t] |= std::uint8_t(1u << k);
        }
        best = best_other;
        ++out.replanned;
        out.placed += misplaced;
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
