// Render plan builder (paper section 5.5, steps 2-6): for each used source view, the triangles of
// its tessellation in visibility-compatible order (visibility_order.h), minus the back-facing
// ones (section 5.4: a triangle whose corner order is reversed in the novel view shows its back
// to the novel camera, since the source camera saw its front), each with its novel-view corners,
// its source corners, the eq. (2) homography src_from_dst (triangle_homography.h) and a quality
// for the renderer's choice between sources.
//
// Corner positions: per tessellation vertex (transferred scene points); crossing vertices are
// placed at the crossing of their two edges' novel images (exact for edges crossing on one
// plane, the apparent crossing otherwise); T-junctions override the corners of the triangles
// around them (tjunction.h). A triangle that photo-consistency gave a neighbour's plane has its
// corners off that plane placed by the plane's homography (the neighbour's three novel corners
// plus the epipoles); see photo_consistency.h.
//
// Quality (TriangleQuality) = (s2 / s1) * min(1, s2) / (1 + mean corner sigma in px), s1 >= s2
// the singular values of the warp's Jacobian d(src)/d(dst) at the triangle's centroid: 1 for a
// source that sees the triangle with the novel view's shape and at least its resolution; lower
// when the source sees it distorted (foreshortened differently: a farther viewpoint), magnified
// (less detail), or its corners are uncertain. (The plain area ratio tied every source that
// samples finely enough; on Merton, view 1 from views 0 and 2, it let the more distant view 2
// win half the triangles and cost 2 dB against view 0 alone.)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <vector>

#include "core/mesh/oriented_epipole.h"
#include "core/mesh/photo_consistency.h"
#include "core/mesh/planar_groups.h"
#include "core/mesh/tessellation.h"
#include "core/mesh/tjunction.h"
#include "core/mesh/visibility_order.h"
#include "core/plan/render_plan.h"

namespace sv::mesh {

struct NovelVertex {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  // Novel-view pixels.
  bool valid = false;
  double sigma = 0.0;  // Uncertainty (px), 0 when unknown.
};

struct CornerOverride {
  int triangle = -1;
  int corner = -1;  // 0..2, index into TessTriangle::v.
  NovelVertex x;
};

// The request's projective frame, for depth between sources (goes beyond the paper, whose order
// is per source view): the source's and the novel view's cameras in one projective reconstruction
// (pixels of each view; x ~ P X). Depth is projective depth along the novel camera's rays,
// q(X) = (C . X) / (P_novel X)_3: along every ray it changes monotonically with the distance to
// the camera (a Moebius function of the ray parameter whose pole is the camera centre), and with
// C oriented as below it INCREASES towards the camera, in any projective frame. Over the plane of
// a triangle q is affine in novel-view pixels, so GL's screen-space interpolation of a per-vertex
// key is exact.
struct DepthCameras {
  Eigen::Matrix<double, 3, 4> P_src = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Matrix<double, 3, 4> P_novel = Eigen::Matrix<double, 3, 4>::Zero();
  // P_novel C = 0, signed so that X + mu C (mu > 0) moves a visible point X (oriented: positive
  // (P X)_3 in the cameras that see it, P_novel signed the same way) towards the novel camera.
  Eigen::Vector4d C_novel = Eigen::Vector4d::Zero();
};

// Projective depth of the plane whose homography is `src_from_dst` (x_src ~ H x_novel):
// q(x) = g . (x, 1), and the parallax it shows in the source, |d x_src / d q| (px per unit q) at
// novel pixel x_at. nullopt when H is not a plane homography of these cameras (numerically).
struct PlaneDepth {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  double parallax_px_per_q = 0.0;
};
std::optional<PlaneDepth> PlaneDepthFromHomography(const Eigen::Matrix3d& src_from_dst,
                                                   const DepthCameras& cameras,
                                                   const Eigen::Vector2d& x_at);

// Projective depth q of the point seen at x_src in the source and x_novel in the novel view
// (linear triangulation in the frame), and its parallax in the source per unit q. Not valid for
// a point behind either camera or a degenerate pair of rays.
struct CornerDepth {
  double q = 0.0;
  double parallax_px_per_q = 0.0;
  bool valid = false;
};
CornerDepth DepthOfCorrespondence(const DepthCameras& cameras, const Eigen::Vector2d& x_src,
                                  const Eigen::Vector2d& x_novel);

// Transfers a correspondence (source pixel, other source pixel) to the novel view.
using TransferFn = std::function<std::optional<NovelVertex>(const Eigen::Vector2d& x_in_src,
                                                            const Eigen::Vector2d& x_in_other)>;

struct SourceRequest {
  int view = -1;
  const ViewTessellation* tess = nullptr;
  const OrderGraph* graph = nullptr;  // BuildOrderGraph(*tess), cached with the tessellation.
  OrientedEpipoles epipoles;
  std::optional<Eigen::Matrix3d> F_novel_from_src;  // Optional: degenerate-homography fallback.
  std::vector<NovelVertex> novel;                   // Index-aligned with tess->vertices.
  std::vector<CornerOverride> overrides;
  int tjunctions = 0;  // Reported in the counts.
  // Optional, index-aligned with tess->triangles (photo_consistency.h): each triangle's weight
  // multiplies its quality, and a triangle that plane selection gave a neighbour's plane has its
  // corners off that plane placed by that plane's homography (unless a T-junction overrides a
  // corner of it).
  const TriangleConsistency* consistency = nullptr;
  float source_weight = 1.0f;  // Factor of every triangle's quality (the pipeline's source prior).
  // The request's projective frame (all sources of one plan share it); without it the source's
  // triangles have no depth (PlanTriangle::has_depth).
  std::optional<DepthCameras> depth;
  // Planar groups of the tessellation (planar_groups.h): each usable group's triangles are filled
  // by one homography fitted to all its vertices. Null: every triangle its own map.
  const PlanarGroups* groups = nullptr;
  // Per planar group, the novel positions of its plane points when it is aligned
  // (groups->plane_points[g]: virtual correspondences at its vertices on the plane aligned into
  // the groups' partner view, group_alignment.h; nullopt where one does not transfer): such a
  // group is filled by its aligned plane, not by the fit to its corners' novel positions. Empty
  // (or empty for a group): the corners' fit.
  std::vector<std::vector<std::optional<Eigen::Vector2d>>> group_plane;
  // Homography mode (a planar scene, a pure rotation: "model only what the scene needs"): one
  // homography maps the whole source view, so every vertex goes where it puts it and every
  // triangle is filled by its inverse, exactly; no epipoles, order, culling or T-junctions.
  std::optional<Eigen::Matrix3d> H_novel_from_src;
};

// Novel positions per tessellation vertex from positions by id (missing ids stay invalid).
std::vector<NovelVertex> NovelVerticesById(const ViewTessellation& tess,
                                           const std::unordered_map<PointId, NovelVertex>& by_id);

// Corner overrides for the T-junctions of one source view: the support side gets
// transfer(T, recovered correspondent) (the top edge's point when not recovered), the top side the
// top edge's point at T. `novel` are the
// per-vertex novel positions (for the top line's ends). Junctions that cannot be placed are
// left alone.
std::vector<CornerOverride> TJunctionOverrides(const ViewTessellation& tess,
                                               const std::vector<TJunction>& junctions,
                                               const std::vector<NovelVertex>& novel,
                                               const Eigen::Matrix3d& F_novel_from_src,
                                               const TransferFn& transfer);

// Which triangles were left out and why (for tests and debug overlays).
struct PlanDiagnostics {
  std::vector<int> culled;   // Back-facing.
  std::vector<int> invalid;  // A corner without a novel position, or a degenerate homography.
};

double TriangleQuality(const PlanTriangle& triangle, double sigma_px);

// The affine map of the triangle's three corners (dst -> src), and whether it fills the triangle
// as well as its eq. (2) homography given corner noise sigma_px (novel px) and the epipole
// e_in_dst: see BuildSourcePlan.
Eigen::Matrix3d AffineSrcFromDst(const PlanTriangle& triangle);
bool AffineSuffices(const PlanTriangle& triangle, const Eigen::Vector3d& e_in_dst, double sigma_px);

// One source view's part of the plan; adds to `counts`. With request.depth, each triangle's
// depth_px holds its RAW projective depth q at the vertices (larger = nearer) and
// `parallax_px_per_q` (when given) gets, per emitted triangle, the parallax per unit q at its
// centroid; BuildRenderPlan turns them into depth keys.
SourcePlan BuildSourcePlan(const SourceRequest& request, TriangleCounts* counts,
                           PlanDiagnostics* diagnostics = nullptr,
                           std::vector<float>* parallax_px_per_q = nullptr);

struct PlanOptions {
  // Depth keys within this many pixels of parallax are one surface (RenderPlan).
  double depth_tolerance_px = 2.0;
  // A triangle that photo-consistency distrusts (weight w < 1) is put behind by
  // distrust_px * (1 - w) / (1 - floor), so that a triangle joining two surfaces (whose plane is
  // virtual, between them) does not hide a consistent surface of another source behind it.
  double distrust_px = 0.0;
  float consistency_floor = 0.05f;
  // Triangles that photo-consistency weighs below this are left out (their pixels become holes
  // that the disocclusion fill or another source covers); 0 keeps every triangle.
  float min_weight = 0.0f;
};

// Depth keys: q scaled by the median parallax per unit q over the plan (so that the key is in
// pixels of parallax), negated (smaller = nearer), plus the distrust offset.
RenderPlan BuildRenderPlan(int width, int height, const std::vector<SourceRequest>& sources,
                           const PlanOptions& options = {});

}  // namespace sv::mesh
