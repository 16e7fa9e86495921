// The per-request chain of sparseview, from a seeds document to a render plan (paper section 4,
// stages 4-5, and 5.5): transfer every scene point into the novel view (core/transfer), orient the
// epipoles (core/mesh/oriented_epipole.h), place the tessellation's vertices, recover T-junctions,
// order and cull the triangles of every used source view and hand the RenderPlan to the renderer.
// Everything that does not depend on the request (pair geometry; tessellations, order graphs and
// T-junction candidates per source view and set of used views) is computed once and reused.
//
// Used by `sparseview render` and the HTTP service alike, so both produce the same pixels and the
// same report for the same request.
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/matching/guided_matching.h"
#include "core/mesh/decal_points.h"
#include "core/mesh/group_alignment.h"
#include "core/mesh/photo_consistency.h"
#include "core/mesh/plan_builder.h"
#include "core/mesh/planar_groups.h"
#include "core/mesh/tessellation.h"
#include "core/mesh/tjunction.h"
#include "core/mesh/visibility_order.h"
#include "core/plan/render_plan.h"
#include "core/scene/scene.h"
#include "core/transfer/scene_geometry.h"
#include "core/transfer/seeds.h"
#include "core/transfer/transfer.h"

namespace sv {

using TimingList = std::vector<std::pair<std::string, double>>;

struct PrecomputeOptions {
  SceneGeometryOptions geometry;
  // Densify among the views a request uses (SceneSubsetCache), when the scene's images are
  // decoded: more corners for the meshes, nothing from a view outside the set.
  bool densify = true;
  matching::GuidedMatchingOptions matching;
  size_t max_subsets = 8;  // Densified subsets kept (least recently used dropped).
  mesh::TessellationOptions tessellation;
  mesh::TJunctionOptions tjunction;
  mesh::ConsistencyOptions consistency;
  bool photo_consistency = true;  // Off: every triangle weighs 1 (comparisons).
  bool planar_groups = true;      // Off: every triangle filled by its own eq. (2) map.
  mesh::PlanarGroupOptions groups;
  // Refine each planar group's homography into its partner view on the group's pixels
  // (mesh/group_alignment.h). Off: the corners' fit (comparisons).
  bool align_groups = true;
  mesh::GroupAlignmentOptions alignment;
  // Points only one source shows that lie on one of its planar groups (a window corner on a wall
  // behind an occluder) join its mesh with a virtual correspondence (mesh/decal_points.h).
  bool decal_points = true;
  // Points no other used view shows but another view of the scene does (one neither used nor
  // withheld: a helper) join the mesh, placed by the reconstruction with the helpers resected into
  // it (novel_view.cc, HelperPoints). Off: decals only (comparisons).
  bool helper_views = true;
  // Triangulate every point of a view, not only those another used view shares (the others are
  // placed by a neighbouring plane; photo_consistency.h). Off: measured worse (more holes and
  // points placed on wrong planes) on the synthetic occlusion scenes.
  bool keep_all_points = false;
  // Build every view's mesh with all views as sources at load. Off: only the meshes of the sets
  // of source views that requests use, on first use (a large scene's requests use 2-3 views; at 50
  // views the all-view meshes were 2.5 s of a 21 s load).
  bool all_view_meshes = true;

  // Nothing ahead of the requests: each pair fitted, each mesh built when a request first uses it
  // (a command that renders one view, or a scene of many views; the same pixels as eager).
  static PrecomputeOptions OnDemand() {
    PrecomputeOptions o;
    o.geometry.eager = false;
    o.all_view_meshes = false;
    return o;
  }
};

// Scenes of up to kWholeSceneViews views and kWholeSceneObservations point observations are worth
// precomputing whole at load (every pair's geometry, the meshes of every pair and of all views,
// the textures and the self-calibration), so that no two-view request waits; larger ones compute
// each part on first use (a request pays for the pairs, meshes and textures of the views it uses,
// once). The demo (3 views, 160 observations), the 5-view house (300) and Merton (3 views, about
// 1,700) are whole; 6 views of 5,000 points each spent minutes at load in 57 subsets' meshes.
inline constexpr int kWholeSceneViews = 6;
inline constexpr std::size_t kWholeSceneObservations = 5000;
inline bool PrecomputeWhole(const Scene& scene) {
  return int(scene.views.size()) <= kWholeSceneViews &&
         scene.NumObservations() <= kWholeSceneObservations;
}

// One source view's mesh for one set of used source views: what is triangulated is the view's
// points that are seen in at least one OTHER used view (only those can be transferred; a triangle
// with a corner the transfer cannot place would leave a hole), its edges between them as
// constraints, and the points of its excluded regions; plus the points only it shows that helper
// views or its planar groups place (virtual_matches). Built once per (view, set, helpers) and
// cached.
struct SourceMesh {
  int view = -1;
  std::vector<int> views;    // The used source views it was built for (ascending, view included).
  std::vector<int> helpers;  // Views that placed points only `view` shows (HelperPoints).
  mesh::ViewTessellation tess;
  mesh::OrderGraph graph;
  // T-junctions of `view` against each other used view w with a fundamental matrix, by w.
  std::map<int, std::vector<mesh::TJunction>> tjunctions;
  // Photo-consistency of each triangle with the other used views (mesh/photo_consistency.h);
  // all 1 when the scene's images are not decoded.
  mesh::TriangleConsistency consistency;
  mesh::PlanarGroups groups;  // Triangles of one plane (mesh/planar_groups.h).
  // Per aligned group, its plane points (groups.plane_points) in the projective reconstruction of
  // (view, groups.partner_view) (TriangulateOnPlane): a request only projects them.
  std::vector<std::vector<Eigen::Vector4d>> group_plane_X;
  // Points no other used view shows, placed by helper views (HelperPoints) or on one of its planar
  // groups (mesh/decal_points.h): their virtual position in the partner, transferred with the
  // point at request time.
  struct VirtualMatch {
    int vertex = -1;
    int other_view = -1;
    Eigen::Vector2d x_in_other = Eigen::Vector2d::Zero();
  };
  std::vector<VirtualMatch> virtual_matches;
  double build_ms = 0.0;
  std::size_t Bytes() const;
};

// Thread-safe cache of SourceMesh by (view, used views). Several render workers may ask for the
// same entry at once: one builds it, the others wait for it.
class SourceMeshCache {
 public:
  SourceMeshCache(const PrecomputeOptions& options) : options_(options) {}
  // The mesh of `view` for the used source views `views` (must contain view). Throws InputError
  // for a scene whose edges or excluded regions the tessellation refuses.
  // `withheld`: views that must take no part (the view a leave-one-out render is compared with);
  // every other view of the scene may place the points only `view` shows (PrecomputeOptions::
  // helper_views).
  std::shared_ptr<const SourceMesh> Get(const Scene& scene, const SceneGeometry& geometry, int view,
                                        std::vector<int> views,
                                        const std::vector<int>& withheld = {}) const;
  std::size_t size() const;
  std::size_t Bytes() const;

 private:
  PrecomputeOptions options_;
  mutable std::mutex mutex_;
  // (view, used views, helper views).
  using Key = std::tuple<int, std::vector<int>, std::vector<int>>;
  mutable std::map<Key, std::shared_ptr<const SourceMesh>> cache_;
  mutable std::vector<cv::Mat> grey_;  // The views' grey images (photo-consistency), lazily.
  // Points view a shows that view b shows too, at [a * views + b] (-1: not counted yet).
  mutable std::vector<int> shared_;
  // Smoothed images and gradients of the views that group alignment used last, at most
  // kAlignmentImageViews (three float images per view: 5 MB at 768x576), most recent last. Made
  // anew for each mesh they took most of a 6-view scene's load (57 sets of views, 186 meshes).
  mutable std::vector<std::pair<int, std::shared_ptr<const mesh::AlignmentImage>>> align_;
};

// The scene densified among one set of used views (core/matching: corners of those views, tracked
// points and the unmatched corners a scene keeps under "unmatched_corners", matched into each
// other along epipolar lines), with its pair geometry and meshes. Built the first time a request
// uses that set of views (the densification's cost is the first request's; the report says it),
// so a view outside the set - one rendered to be compared with its own photograph - takes no part
// in it: "model only what the request needs".
struct SceneSubset {
  std::vector<int> views;
  Scene scene;  // All views (indices kept), those of `views` densified; images shared.
  SceneGeometry geometry;
  std::shared_ptr<SourceMeshCache> meshes;
  int observations_added = 0;
  int points_added = 0;
  double build_ms = 0.0;
};

// Thread-safe, bounded cache of SceneSubset by set of views (one builds, the others wait).
class SceneSubsetCache {
 public:
  explicit SceneSubsetCache(const PrecomputeOptions& options) : options_(options) {}
  // nullptr when fewer than two of `views` have decoded images (nothing to match).
  std::shared_ptr<const SceneSubset> Get(const Scene& scene, std::vector<int> views) const;
  std::size_t size() const;
  // What the subsets hold beyond the scene they share images with (points, pair geometry,
  // meshes): the server counts it against its memory budget.
  std::size_t Bytes() const;

 private:
  PrecomputeOptions options_;
  mutable std::mutex mutex_;
  mutable std::vector<std::shared_ptr<const SceneSubset>> cache_;  // Most recently used last.
};

// Computed once per scene (scene load), read-only afterwards apart from the mesh cache's own
// locking: safe to share between threads.
struct ScenePrecomputation {
  SceneGeometry geometry;  // F, epipoles, residuals per pair.
  // Meshes per (view, used views); at load, every view's mesh for the set of all views.
  std::shared_ptr<SourceMeshCache> meshes;
  // Densified subsets by used views (PrecomputeOptions::densify); null when off.
  std::shared_ptr<SceneSubsetCache> subsets;
  double geometry_ms = 0.0;
  double mesh_ms = 0.0;  // The meshes built at load.
};

// Throws InputError for a scene whose edges or excluded regions the tessellation refuses.
ScenePrecomputation PrecomputeScene(const Scene& scene, const PrecomputeOptions& options = {});

// Every view's mesh for every pair of views (the all-view meshes are PrecomputeScene's): what the
// server builds at load for a scene PrecomputeWhole accepts, so that a request from two views (a
// view between two photos, the viewer's default) pays no tessellation. A request from three or
// more views (but not all) builds their meshes on first use, cached: at 6 views those are 57 sets
// and 186 meshes, 1.5 s at load once planar groups were aligned on their pixels. bench/load_bench
// times both.
void PrecomputePairMeshes(const Scene& scene, const ScenePrecomputation& pre);

struct NovelViewOptions {
  TransferOptions transfer;  // Method and sources; the document's own fields win (as in transfer).
  // Output size; 0 = the seeds document's width and height. The novel view is scaled, not cropped:
  // seeds stay in the document's pixel frame.
  int width = 0;
  int height = 0;
  bool tjunctions = true;  // Recover T-junctions (section 5.3); off for comparisons.
  // Fuse each seed's given position with the transfer's estimate of it (inverse variance).
  bool fuse_seeds = true;
  // Fill aligned planar groups by their aligned planes (PrecomputeOptions::align_groups builds
  // them). Off: the corners' fit (comparisons).
  bool align_groups = true;
  // Scale each source's triangle qualities by its parallax against the novel view (nearest 1).
  bool source_prior = true;
  // Plan on the scene densified among the used views (ScenePrecomputation::subsets), when the
  // precomputation has them.
  bool densify = true;
  // Depth between sources (plan_builder.h DepthCameras): the request's projective frame gives every
  // triangle a depth key, so the renderer can resolve occlusion between sources.
  bool depth = false;
  mesh::PlanOptions plan;
  // Source views whose triangles are drawn; empty = every view the transfer used. A subset keeps
  // the transfer's geometry (all views) and changes only the texture sources (comparisons).
  std::vector<int> draw_sources;
};

struct NovelViewPlan {
  TransferResult transfer;
  RenderPlan plan;
  // Per used source view (plan.sources order): orientation of the epipoles from the data.
  std::vector<mesh::OrientedEpipoles> epipoles;
  std::vector<float> source_weight;   // The source prior per plan source (1 without it).
  std::vector<double> parallax_px;    // Homography residual of its seeds (-1: unknown).
  std::vector<std::string> warnings;  // Transfer warnings plus the plan's.
  TimingList timing_ms;               // "transfer", "plan" (and "densify" when it ran).
  // The densified subset the request was planned on (null: the scene as loaded).
  std::shared_ptr<const SceneSubset> subset;
};

// Parses the document (InputError), transfers (GeometryError refusals as in Transfer), builds the
// plan. `source` names the document in messages.
NovelViewPlan PlanNovelView(const Scene& scene, const ScenePrecomputation& pre,
                            const nlohmann::json& seeds_document, NovelViewOptions options = {},
                            const std::string& source = "request body");

// Homogeneous pixels of a width x height image -> the same image scaled to new_width x
// new_height (pixel convention of core/scene/scene.h: x' = (x + 0.5) * s - 0.5). Lines map by its
// inverse transpose.
Eigen::Matrix3d ScaledFromOriginal(int width, int height, int new_width, int new_height);

// Scales a plan made for a width x height novel view to new_width x new_height.
void ScalePlan(RenderPlan* plan, int new_width, int new_height);

// {"total", "drawn", "culled_backfacing", "tjunctions", "order_cycles_broken",
//  "degenerate_dropped", "invalid"}
nlohmann::json TriangleCountsToJson(const TriangleCounts& counts);

// The render report: the transfer report's fields (core/transfer/report.h) plus "triangles" (the
// plan's counts, and per source view), "sources_plan" and "timing_ms" = `timing` in order with
// "total" last (given or summed).
nlohmann::json NovelViewReport(const NovelViewPlan& plan, const TimingList& timing);

}  // namespace sv
