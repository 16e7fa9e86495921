#include "core/mesh/plan_builder.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "core/mesh/triangle_homography.h"

namespace sv::mesh {
namespace {

std::optional<Eigen::Vector2d> LineCrossing(const Eigen::Vector2d& a0, const Eigen::Vector2d& b0,
                                            const Eigen::Vector2d& a1, const Eigen::Vector2d& b1) {
  const Eigen::Vector3d p =
      a0.homogeneous().cross(b0.homogeneous()).cross(a1.homogeneous().cross(b1.homogeneous()));
  if (std::abs(p.z()) < 1e-12 * p.head<2>().norm() || !p.allFinite()) return std::nullopt;
  return p.hnormalized();
}

// From T towards `next` along the straight top line: the first vertex with a novel position
// (the top may pass several junctions before reaching a transferable point).
int WalkTop(const ViewTessellation& tess, const std::vector<NovelVertex>& novel, int from,
            int next) {
  for (int step = 0; step < 32 && next >= 0; ++step) {
    if (novel[next].valid) return next;
    const Eigen::Vector2d dir =
        (tess.vertices[next].x_in_src - tess.vertices[from].x_in_src).normalized();
    int best = -1;
    double best_cos = 1.0 - 1e-5;
    for (int j = tess.vertex_triangle_begin[next]; j < tess.vertex_triangle_begin[next + 1]; ++j) {
      const auto& tri = tess.triangles[tess.vertex_triangles[j]];
      for (int k = 0; k < 3; ++k) {
        if (!tri.constrained[k]) continue;
        const int a = tri.v[(k + 1) % 3], b = tri.v[(k + 2) % 3];
        const int other = a == next ? b : (b == next ? a : -1);
        if (other < 0 || other == from) continue;
        const double c =
            (tess.vertices[other].x_in_src - tess.vertices[next].x_in_src).normalized().dot(dir);
        if (c > best_cos) {
          best_cos = c;
          best = other;
        }
      }
    }
    from = next;
    next = best;
  }
  return -1;
}

// The fill of a group aligned on its pixels (group_alignment.h): virtual correspondences on its
// aligned plane (source pixel x, partner pixel H x) at its plane points (PlanarGroups), transferred
// to the novel view (request.group_plane); the homography through them is that plane's. A sanity
// check, not a fit: kept when it puts every vertex with a novel position (src[i] -> dst[i]) within
// max(3 px, 8 sigma) of that position (the vertices' own noise is the difference), else the
// corners' fit (on Merton College a 1.5 px / 4 sigma bound refused good planes: -0.04 dB).
std::optional<Eigen::Matrix3d> AlignedGroupSrcFromDst(const SourceRequest& request, size_t g,
                                                      const std::vector<Eigen::Vector2d>& src,
                                                      const std::vector<Eigen::Vector2d>& dst,
                                                      double sigma) {
  const PlanarGroups& groups = *request.groups;
  if (g >= request.group_plane.size() || g >= groups.plane_points.size()) return std::nullopt;
  const std::vector<Eigen::Vector2d>& x = groups.plane_points[g];
  const std::vector<std::optional<Eigen::Vector2d>>& n = request.group_plane[g];
  std::vector<Eigen::Vector2d> a, b;
  for (size_t i = 0; i < x.size() && i < n.size(); ++i)
    if (n[i]) {
      a.push_back(x[i]);
      b.push_back(*n[i]);
    }
  if (a.size() < 4) return std::nullopt;
  const auto fit = FitHomography(a, b);
  if (!fit) return std::nullopt;
  const double tol = std::max(3.0, 8.0 * sigma);
  double side = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d y = fit->dst_from_src * src[i].homogeneous();
    if (i == 0) side = y.z();
    if (!(y.z() * side > 0) || (y.hnormalized() - dst[i]).norm() > tol) return std::nullopt;
  }
  const Eigen::Matrix3d src_from_dst = fit->dst_from_src.inverse();
  if (!src_from_dst.allFinite()) return std::nullopt;
  return src_from_dst;
}

}  // namespace

std::optional<PlaneDepth> PlaneDepthFromHomography(const Eigen::Matrix3d& src_from_dst,
                                                   const DepthCameras& d,
                                                   const Eigen::Vector2d& x_at) {
  // X(x) = P_novel^+ x + (a . x) C_novel is the plane's point seen at novel pixel x; its image in
  // the source is (A + e a^T) x with A = P_src P_novel^+, e = P_src C_novel. Fit H ~ alpha A +
  // e b^T (least squares; exact for a plane homography of these cameras), a = b / alpha.
  const Eigen::Matrix<double, 4, 3> pinv =
      d.P_novel.transpose() * (d.P_novel * d.P_novel.transpose()).inverse();
  const Eigen::Matrix3d A = d.P_src * pinv;
  const Eigen::Vector3d e = d.P_src * d.C_novel;
  const double ee = e.squaredNorm();
  if (!(ee > 0) || !pinv.allFinite()) return std::nullopt;
  const Eigen::Matrix3d H = src_from_dst / src_from_dst.norm();
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - e * e.transpose() / ee;
  const Eigen::Matrix3d QA = Q * A, QH = Q * H;
  const double aa = QA.squaredNorm();
  if (!(aa > 0)) return std::nullopt;
  const double alpha = (QH.array() * QA.array()).sum() / aa;
  if (!std::isfinite(alpha) || std::abs(alpha) * std::sqrt(aa) < 1e-9) return std::nullopt;
  const Eigen::RowVector3d a = (e.transpose() * (H - alpha * A)) / (ee * alpha);
  PlaneDepth out;
  const double cc = d.C_novel.squaredNorm();
  out.g = (d.C_novel.transpose() * pinv + cc * a).transpose();
  const Eigen::Vector3d x = x_at.homogeneous();
  const Eigen::Vector3d y = (A + e * a) * x;
  if (!(std::abs(y.z()) > 0)) return std::nullopt;
  const Eigen::Vector2d dx = (e.head<2>() * y.z() - y.head<2>() * e.z()) / (y.z() * y.z());
  out.parallax_px_per_q = dx.norm() / cc;
  if (!out.g.allFinite() || !std::isfinite(out.parallax_px_per_q)) return std::nullopt;
  return out;
}

CornerDepth DepthOfCorrespondence(const DepthCameras& d, const Eigen::Vector2d& x_src,
                                  const Eigen::Vector2d& x_novel) {
  // Linear triangulation (HZ 12.2) in coordinates scaled to about unit size.
  const double s_src = 1.0 / std::max(1.0, x_src.cwiseAbs().maxCoeff());
  const double s_nov = 1.0 / std::max(1.0, x_novel.cwiseAbs().maxCoeff());
  Eigen::Matrix4d A;
  A.row(0) = s_src * x_src.x() * d.P_src.row(2) - s_src * d.P_src.row(0);
  A.row(1) = s_src * x_src.y() * d.P_src.row(2) - s_src * d.P_src.row(1);
  A.row(2) = s_nov * x_novel.x() * d.P_novel.row(2) - s_nov * d.P_novel.row(0);
  A.row(3) = s_nov * x_novel.y() * d.P_novel.row(2) - s_nov * d.P_novel.row(1);
  for (int r = 0; r < 4; ++r) {
    const double n = A.row(r).norm();
    if (n > 0) A.row(r) /= n;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(A.transpose() * A);
  Eigen::Vector4d X = es.eigenvectors().col(0);
  CornerDepth out;
  const double w = (d.P_novel * X).z();
  if (!(std::abs(w) > 1e-300) || !X.allFinite()) return out;
  X /= w;  // (P_novel X)_3 = 1.
  const double cc = d.C_novel.squaredNorm();
  out.q = d.C_novel.dot(X);
  const Eigen::Vector3d y = d.P_src * X, e = d.P_src * d.C_novel;
  if (!(std::abs(y.z()) > 0) || !(cc > 0)) return out;
  out.parallax_px_per_q =
      ((e.head<2>() * y.z() - y.head<2>() * e.z()) / (y.z() * y.z())).norm() / cc;
  // In front of the novel camera: (P_novel X)_3 and the source's depth sign agree with the
  // oriented frame (X was scaled to w = 1, so the source's w must be positive too).
  out.valid = std::isfinite(out.q) && std::isfinite(out.parallax_px_per_q) && y.z() > 0;
  return out;
}

std::vector<NovelVertex> NovelVerticesById(const ViewTessellation& tess,
                                           const std::unordered_map<PointId, NovelVertex>& by_id) {
  std::vector<NovelVertex> out(tess.vertices.size());
  for (size_t v = 0; v < tess.vertices.size(); ++v) {
    if (!tess.vertices[v].is_scene_point) continue;
    auto it = by_id.find(tess.vertices[v].id);
    if (it != by_id.end()) out[v] = it->second;
  }
  return out;
}

std::vector<CornerOverride> TJunctionOverrides(const ViewTessellation& tess,
                                               const std::vector<TJunction>& junctions,
                                               const std::vector<NovelVertex>& novel,
                                               const Eigen::Matrix3d& F_novel_from_src,
                                               const TransferFn& transfer) {
  std::vector<CornerOverride> out;
  for (const auto& tj : junctions) {
    const Eigen::Vector2d& t = tess.vertices[tj.vertex].x_in_src;
    const std::optional<NovelVertex> support =
        tj.recovered ? transfer(t, tj.x_in_other) : std::nullopt;
    // Top side: the novel top line meets T's novel epipolar line.
    std::optional<NovelVertex> top;
    const int ia = WalkTop(tess, novel, tj.vertex, tj.top[0]);
    const int ib = WalkTop(tess, novel, tj.vertex, tj.top[1]);
    if (ia >= 0 && ib >= 0) {
      const NovelVertex& a = novel[ia];
      const NovelVertex& b = novel[ib];
      const Eigen::Vector3d top_line = a.x.homogeneous().cross(b.x.homogeneous());
      const Eigen::Vector3d epi = F_novel_from_src * t.homogeneous();
      const Eigen::Vector3d p = top_line.cross(epi);
      if (std::abs(p.z()) > 1e-12 * p.head<2>().norm()) {
        top = NovelVertex{p.hnormalized(), true, std::max(a.sigma, b.sigma)};
      }
    }
    // Which triangles are on the support side: the side of the top line where S lies.
    const Eigen::Vector2d& ta = tess.vertices[tj.top[0]].x_in_src;
    const Eigen::Vector2d& tb = tess.vertices[tj.top[1]].x_in_src;
    const double s_side = Orient2d(ta, tb, tess.vertices[tj.support].x_in_src);
    for (int j = tess.vertex_triangle_begin[tj.vertex];
         j < tess.vertex_triangle_begin[tj.vertex + 1]; ++j) {
      const int tri = tess.vertex_triangles[j];
      const auto& T = tess.triangles[tri];
      int corner = 0;
      while (T.v[corner] != tj.vertex)
        ++corner;
      const Eigen::Vector2d c = (tess.vertices[T.v[0]].x_in_src + tess.vertices[T.v[1]].x_in_src +
                                 tess.vertices[T.v[2]].x_in_src) /
                                3.0;
      const bool support_side = Orient2d(ta, tb, c) * s_side > 0;
      // Unrecovered support side: on the top edge as well (the support is then drawn at the
      // top's depth near T, the paper's behaviour without T-junction handling).
      const std::optional<NovelVertex>& x = support_side && support ? support : top;
      if (x) out.push_back({tri, corner, *x});
    }
  }
  return out;
}

Eigen::Matrix3d AffineSrcFromDst(const PlanTriangle& t) {
  Eigen::Matrix3d D, S;
  for (int k = 0; k < 3; ++k) {
    D.col(k) = t.dst[k].homogeneous();
    S.col(k) = t.src[k].homogeneous();
  }
  return S * D.inverse();
}

bool AffineSuffices(const PlanTriangle& t, const Eigen::Vector3d& e_in_dst, double sigma_px) {
  const Eigen::Matrix3d A = AffineSrcFromDst(t);
  double depart = 0.0;
  for (const auto& [u, v] : {std::pair{1.0 / 3, 1.0 / 3}, std::pair{0.5, 0.0}, std::pair{0.0, 0.5},
                             std::pair{0.5, 0.5}}) {
    const Eigen::Vector2d x = t.dst[0] + u * (t.dst[1] - t.dst[0]) + v * (t.dst[2] - t.dst[0]);
    const Eigen::Vector2d h = (t.src_from_dst * x.homogeneous()).hnormalized();
    const Eigen::Vector2d a = (A * x.homogeneous()).hnormalized();
    depart = std::max(depart, (h - a).norm());
  }
  double sin_min = 1.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d a = t.dst[k], b = t.dst[(k + 1) % 3];
    const Eigen::Vector2d towards = e_in_dst.head<2>() - e_in_dst.z() * (0.5 * (a + b));
    const Eigen::Vector2d side = b - a;
    if (towards.norm() < 1e-12 || side.norm() < 1e-12) continue;
    const Eigen::Vector2d p = towards.normalized(), q = side.normalized();
    sin_min = std::min(sin_min, std::abs(p.x() * q.y() - p.y() * q.x()));
  }
  const double scale = std::sqrt(std::abs(A.topLeftCorner<2, 2>().determinant()));
  return depart < 3.0 * sigma_px * scale / std::max(sin_min, 1e-6);
}

double TriangleQuality(const PlanTriangle& t, double sigma_px) {
  // Jacobian of x_src = H(x_dst) at the centroid: J = (A p_z - p_xy h^T) / p_z^2 with
  // H = [A b; h^T c] and p = H (x, 1).
  const Eigen::Vector2d c = (t.dst[0] + t.dst[1] + t.dst[2]) / 3.0;
  const Eigen::Vector3d p = t.src_from_dst * c.homogeneous();
  if (!(std::abs(p.z()) > 0)) return 0.0;
  const Eigen::Matrix2d J = (t.src_from_dst.topLeftCorner<2, 2>() * p.z() -
                             p.head<2>() * t.src_from_dst.block<1, 2>(2, 0)) /
                            (p.z() * p.z());
  const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues();
  if (!(sv(0) > 0) || !std::isfinite(sv(0))) return 0.0;
  const double anisotropy = sv(1) / sv(0);         // 1: the source sees the shape undistorted
  const double resolution = std::min(1.0, sv(1));  // < 1: the source magnifies (less detail)
  return anisotropy * resolution / (1.0 + sigma_px);
}

SourcePlan BuildSourcePlan(const SourceRequest& request, TriangleCounts* counts,
                           PlanDiagnostics* diagnostics, std::vector<float>* parallax_px_per_q) {
  const ViewTessellation& tess = *request.tess;
  SourcePlan plan;
  plan.view = request.view;
  const size_t num_tri = tess.triangles.size();
  counts->total += int(num_tri);
  counts->degenerate_dropped += tess.counts.degenerate_dropped;
  counts->tjunctions += request.tjunctions;

  if (request.H_novel_from_src) {
    // Homography mode: the whole view is one plane (or at infinity, for a pure rotation).
    Eigen::Matrix3d H = *request.H_novel_from_src;
    int positive = 0;
    for (const auto& v : tess.vertices)
      positive += (H * v.x_in_src.homogeneous()).z() > 0;
    if (2 * positive < int(tess.vertices.size())) H = -H;
    const Eigen::Matrix3d src_from_dst = H.inverse();
    for (size_t t = 0; t < num_tri; ++t) {
      PlanTriangle pt;
      bool ok = src_from_dst.allFinite();
      for (int k = 0; k < 3 && ok; ++k) {
        pt.src[k] = tess.vertices[tess.triangles[t].v[k]].x_in_src;
        const Eigen::Vector3d y = H * pt.src[k].homogeneous();
        ok = y.z() > 0 && y.allFinite();
        if (ok) pt.dst[k] = y.hnormalized();
      }
      if (!ok) {
        ++counts->invalid;
        if (diagnostics) diagnostics->invalid.push_back(int(t));
        continue;
      }
      if (!(Orient2d(pt.dst[0], pt.dst[1], pt.dst[2]) > 0)) {  // A mirroring homography.
        std::swap(pt.dst[1], pt.dst[2]);
        std::swap(pt.src[1], pt.src[2]);
      }
      pt.src_from_dst = src_from_dst;
      pt.source_triangle = int(t);
      pt.quality = float(TriangleQuality(pt, 0.0)) * request.source_weight;
      plan.triangles.push_back(pt);
      if (parallax_px_per_q) parallax_px_per_q->push_back(-1.0f);
      ++counts->drawn;
    }
    return plan;
  }
  // Per-vertex novel positions, crossings placed from their edges.
  std::vector<NovelVertex> novel = request.novel;
  novel.resize(tess.vertices.size());
  for (size_t v = 0; v < tess.vertices.size(); ++v) {
    const auto& tv = tess.vertices[v];
    if (tv.is_scene_point || novel[v].valid) continue;
    const auto& e = tv.crossing_ends;
    if (e[0][0] < 0 || e[1][0] < 0) continue;
    const NovelVertex* n[4] = {&novel[e[0][0]], &novel[e[0][1]], &novel[e[1][0]], &novel[e[1][1]]};
    if (!(n[0]->valid && n[1]->valid && n[2]->valid && n[3]->valid)) continue;
    if (auto p = LineCrossing(n[0]->x, n[1]->x, n[2]->x, n[3]->x)) {
      novel[v] = {*p, true, std::max({n[0]->sigma, n[1]->sigma, n[2]->sigma, n[3]->sigma})};
    }
  }
  // Corners per triangle, with overrides.
  std::vector<std::array<NovelVertex, 3>> corners(num_tri);
  std::vector<char> replanned(num_tri, 0);
  for (size_t t = 0; t < num_tri; ++t)
    for (int k = 0; k < 3; ++k)
      corners[t][k] = novel[tess.triangles[t].v[k]];
  std::vector<char> overridden(num_tri, 0);
  for (const auto& o : request.overrides) {
    corners[o.triangle][o.corner] = o.x;
    overridden[o.triangle] = 1;
  }
  // Triangles drawn with another plane (photo_consistency.h: a neighbour's, or one through
  // placeable vertices around a corner the transfer cannot place): their corners off it go where
  // that plane's homography takes their source positions (w > 0: on the same side of infinity as
  // the plane's own vertices); corners on it keep their positions. The plane is that of its three
  // vertices' own novel positions (not of any triangle's overrides or re-placed corners), so the
  // result does not depend on the order of the pass.
  const Eigen::Matrix3d* F = request.F_novel_from_src ? &*request.F_novel_from_src : nullptr;
  const TriangleConsistency* tc = request.consistency;
  if (tc != nullptr && tc->plane.size() == num_tri && tc->moved_corners.size() == num_tri) {
    for (size_t t = 0; t < num_tri; ++t) {
      const std::array<int, 3>& plane = tc->plane[t];
      if (plane == tess.triangles[t].v || overridden[t]) continue;
      std::array<Eigen::Vector2d, 3> dst, src;
      bool ok = true;
      double sigma = 0.0;
      for (int k = 0; k < 3 && ok; ++k) {
        const NovelVertex& nv = novel[size_t(plane[k])];
        ok = nv.valid;
        dst[k] = nv.x;
        src[k] = tess.vertices[size_t(plane[k])].x_in_src;
        sigma = std::max(sigma, nv.sigma);
      }
      if (!ok) continue;
      const auto H = TriangleSrcFromDst(dst, src, request.epipoles.src_centre_in_novel,
                                        request.epipoles.novel_centre_in_src, F);
      if (!H) continue;
      const Eigen::Matrix3d dst_from_src = H->src_from_dst.inverse();
      std::array<NovelVertex, 3> placed = corners[t];
      for (int k = 0; k < 3 && ok; ++k) {
        if (!(tc->moved_corners[t] >> k & 1u) && placed[k].valid) continue;
        const Eigen::Vector3d x =
            dst_from_src * tess.vertices[tess.triangles[t].v[k]].x_in_src.homogeneous();
        ok = x.z() > 0 && x.allFinite();
        if (ok) placed[k] = {x.hnormalized(), true, sigma};
      }
      if (!ok) continue;
      corners[t] = placed;
      replanned[t] = 1;
    }
  }

  // Order all triangles (culled ones keep their place in the graph, so that order still flows
  // through them), then emit the drawable ones.
  OrderGraph local_graph;
  const OrderGraph* graph = request.graph;
  if (graph == nullptr) {
    local_graph = BuildOrderGraph(tess);
    graph = &local_graph;
  }
  const PaintersOrder order =
      VisibilityCompatibleOrder(*graph, request.epipoles.novel_centre_in_src);
  counts->order_cycles_broken += order.cycles_broken;

  // One homography per usable planar group, fitted to its vertices' novel positions (not to any
  // triangle's overrides); a group that the fit does not explain within its noise is not used.
  std::vector<std::optional<Eigen::Matrix3d>> group_src_from_dst;
  if (request.groups != nullptr && request.groups->group_of_triangle.size() == num_tri) {
    group_src_from_dst.resize(request.groups->vertices.size());
    std::vector<Eigen::Vector2d> a, b;
    for (size_t g = 0; g < request.groups->vertices.size(); ++g) {
      a.clear();
      b.clear();
      double sigma = 0.0;
      for (int v : request.groups->vertices[g])
        if (novel[size_t(v)].valid) {
          a.push_back(tess.vertices[size_t(v)].x_in_src);
          b.push_back(novel[size_t(v)].x);
          sigma = std::max(sigma, novel[size_t(v)].sigma);
        }
      if (a.size() < 4) continue;
      if (const auto aligned = AlignedGroupSrcFromDst(request, g, a, b, sigma)) {
        group_src_from_dst[g] = *aligned;
        continue;
      }
      const auto fit = FitHomography(a, b);
      if (!fit || fit->max_residual_px > std::max(1.0, 3.0 * sigma)) continue;
      group_src_from_dst[g] = fit->dst_from_src.inverse();
    }
  }
  std::vector<std::optional<CornerDepth>> corner_depth(tess.vertices.size());
  for (int t : order.order) {
    const auto& c = corners[t];
    if (!(c[0].valid && c[1].valid && c[2].valid)) {
      ++counts->invalid;
      if (diagnostics) diagnostics->invalid.push_back(t);
      continue;
    }
    PlanTriangle pt;
    for (int k = 0; k < 3; ++k) {
      pt.dst[k] = c[k].x;
      pt.src[k] = tess.vertices[tess.triangles[t].v[k]].x_in_src;
    }
    // Source corners are stored with Orient2d > 0: reversed in the novel view = back-facing.
    const double dst_orient = Orient2d(pt.dst[0], pt.dst[1], pt.dst[2]);
    if (!(dst_orient > 0)) {
      ++counts->culled_backfacing;
      if (diagnostics) diagnostics->culled.push_back(t);
      continue;
    }
    const auto H = TriangleSrcFromDst(pt.dst, pt.src, request.epipoles.src_centre_in_novel,
                                      request.epipoles.novel_centre_in_src, F);
    if (!H) {
      ++counts->invalid;
      if (diagnostics) diagnostics->invalid.push_back(t);
      continue;
    }
    pt.src_from_dst = H->src_from_dst;
    // Depth at the corners: each corner's source and novel positions triangulated in the
    // request's frame (the plane through the three is the triangle's, and q is affine over it).
    float parallax = 0.0f;
    if (request.depth) {
      bool ok = true;
      double jsum = 0.0;
      for (int k = 0; k < 3 && ok; ++k) {
        const bool shared = !overridden[t] && !replanned[t];
        const int v = tess.triangles[t].v[k];
        const CornerDepth d = shared && corner_depth[size_t(v)].has_value()
                                  ? *corner_depth[size_t(v)]
                                  : DepthOfCorrespondence(*request.depth, pt.src[k], pt.dst[k]);
        if (shared) corner_depth[size_t(v)] = d;
        ok = d.valid;
        pt.depth_px[k] = float(d.q);
        jsum += d.parallax_px_per_q;
      }
      pt.has_depth = ok;
      parallax = float(jsum / 3.0);
    }
    // Projective or affine (goes beyond the paper): eq. (2) is exact for a planar piece with exact
    // corners, but corner noise enters its perspective part amplified by about 1 / sin of the
    // smallest angle between a side and the epipolar line through it (the four points are
    // degenerate when a side lies on an epipolar line). When the projective map departs from the
    // affine map of the same corners by less than 3 sigma of that amplified noise (in source
    // pixels), the data cannot tell them apart and the affine map, with far less variance, fills
    // the triangle. Noise-free corners keep the exact projective map. Measured (tests/pipeline):
    // 0.5 px noise 25.2 -> 28.1 dB, Merton 21.2 -> 21.6 dB, noise-free unchanged.
    const int group = group_src_from_dst.empty() || overridden[t] || replanned[t]
                          ? -1
                          : request.groups->group_of_triangle[size_t(t)];
    if (group >= 0 && group_src_from_dst[size_t(group)]) {
      pt.src_from_dst = *group_src_from_dst[size_t(group)];
    } else if (AffineSuffices(pt, request.epipoles.src_centre_in_novel,
                              (c[0].sigma + c[1].sigma + c[2].sigma) / 3.0)) {
      pt.src_from_dst = AffineSrcFromDst(pt);
    }
    pt.source_triangle = t;
    pt.quality = float(TriangleQuality(pt, (c[0].sigma + c[1].sigma + c[2].sigma) / 3.0));
    if (tc != nullptr && tc->weight.size() == num_tri) pt.quality *= tc->weight[size_t(t)];
    pt.quality *= request.source_weight;
    plan.triangles.push_back(pt);
    if (parallax_px_per_q) parallax_px_per_q->push_back(pt.has_depth ? parallax : -1.0f);
    ++counts->drawn;
    counts->replanned += replanned[size_t(t)];
  }
  return plan;
}

RenderPlan BuildRenderPlan(int width, int height, const std::vector<SourceRequest>& sources,
                           const PlanOptions& options) {
  RenderPlan plan;
  plan.width = width;
  plan.height = height;
  plan.depth_tolerance_px = float(options.depth_tolerance_px);
  std::vector<std::vector<float>> parallax(sources.size());
  for (size_t s = 0; s < sources.size(); ++s) {
    plan.sources.push_back(BuildSourcePlan(sources[s], &plan.counts, nullptr, &parallax[s]));
    const TriangleConsistency* tc = sources[s].consistency;
    if (tc == nullptr || options.min_weight <= 0) continue;
    SourcePlan& sp = plan.sources.back();
    size_t kept = 0;
    for (size_t i = 0; i < sp.triangles.size(); ++i) {
      const int t = sp.triangles[i].source_triangle;
      if (size_t(t) < tc->weight.size() && tc->weight[size_t(t)] < options.min_weight) {
        ++plan.counts.distrusted;
        --plan.counts.drawn;
        continue;
      }
      sp.triangles[kept] = sp.triangles[i];
      parallax[s][kept] = parallax[s][i];
      ++kept;
    }
    sp.triangles.resize(kept);
    parallax[s].resize(kept);
  }
  // One scale for the whole plan: the median parallax per unit q (keys stay affine per triangle).
  std::vector<float> all;
  for (const auto& p : parallax)
    for (float v : p)
      if (v > 0) all.push_back(v);
  if (all.empty()) {
    for (SourcePlan& sp : plan.sources)
      for (PlanTriangle& t : sp.triangles)
        t.has_depth = false;
    return plan;
  }
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  const double scale = all[all.size() / 2];
  for (size_t s = 0; s < sources.size(); ++s) {
    const TriangleConsistency* tc = sources[s].consistency;
    for (PlanTriangle& t : plan.sources[s].triangles) {
      if (!t.has_depth) continue;
      double offset = 0.0;
      if (tc != nullptr && options.distrust_px > 0 && size_t(t.source_triangle) < tc->weight.size())
        offset = options.distrust_px * (1.0 - tc->weight[size_t(t.source_triangle)]) /
                 std::max(1e-6, 1.0 - options.consistency_floor);
      for (float& d : t.depth_px)
        d = float(-scale * d + offset);
    }
  }
  return plan;
}

}  // namespace sv::mesh
