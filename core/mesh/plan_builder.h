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
};

// Novel positions per tessellation vertex from positions by id (missing ids stay invalid).
std::vector<NovelVertex> NovelVerticesById(const ViewTessellation& tess,
                                           const std::unordered_map<PointId, NovelVertex>& by_id);

// Transfers a correspondence (source pixel, other source pixel) to the novel view.
using TransferFn = std::function<std::optional<NovelVertex>(const Eigen::Vector2d& x_in_src,
                                                            const Eigen::Vector2d& x_in_other)>;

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

// One source view's part of the plan; adds to `counts`.
SourcePlan BuildSourcePlan(const SourceRequest& request, TriangleCounts* counts,
                           PlanDiagnostics* diagnostics = nullptr);

RenderPlan BuildRenderPlan(int width, int height, const std::vector<SourceRequest>& sources);

}  // namespace sv::mesh
