// Test support for the mesh module: synthetic scenes (core/synth) turned into per-view inputs of
// the plan builder with ground truth, T-junctions added the way the paper's operator marks them,
// and the per-pixel visibility check of the render plan against the true facet-id buffer.
#pragma once

#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh/plan_builder.h"
#include "core/mesh/tjunction.h"
#include "core/synth/cameras.h"
#include "core/synth/synth.h"
#include "core/synth/tjunctions.h"

namespace sv::mesh::testing {

using synth::kTJunctionIdBase;

// Adds, to every source view of `synth`, a point where each partially hidden world edge
// disappears behind an occluding edge (the T-junction), the visible part of the edge as an edge
// to it, and splits the occluding (top) edge there. The peer junctions of two views share an id
// (the paper matches them like corners). Returns the number of junctions added per view.
std::vector<int> AddTJunctions(synth::SynthScene* synth, Scene* scene);

// Facet (world facet index, -1 = background) that covers most of each triangle in the source
// view (rasterized into the source's true facet-id buffer), and the triangle at each source pixel
// (-1 outside the tessellated domain).
struct SourceTruth {
  std::vector<int> triangle_facet;
  cv::Mat triangle_id;  // CV_32S, source size.
  // Whether each triangle is the image of a planar piece of its facet: every corner that is a
  // world point lies on the facet's plane. A triangle spanning a depth discontinuity (a ground
  // triangle with a roof corner, because the scene's points do not bound the ground there)
  // cannot be warped right by any order; filled by MarkPlanarTriangles (all true before).
  std::vector<char> triangle_planar;
  // Triangles the plan could not place (a corner the transfer does not reach, e.g. a point only
  // this source sees): their pixels are left to other sources and not scored.
  std::vector<char> triangle_unplaced;
};
// `unrecovered`: junctions whose support-side corner could only be put on the top edge; the
// triangles on their support side are not planar pieces as placed. `plane` (optional,
// TriangleConsistency::plane): the three vertices whose plane each one is drawn with; a triangle
// is then planar when that plane is its facet's.
void MarkPlanarTriangles(const ViewTessellation& tess, const synth::World& world,
                         const std::vector<TJunction>& unrecovered, SourceTruth* truth,
                         const std::vector<std::array<int, 3>>* plane = nullptr);
SourceTruth TriangleFacets(const ViewTessellation& tess, const cv::Mat& facet_id);

struct VisibilityScore {
  long covered = 0;  // Object pixels, away from facet borders, seen by the source.
  long correct = 0;  // ... whose last painted triangle is of the truly visible facet.
  long wrong = 0;
  // Stricter, per pixel: the source texel the last triangle's homography fetches lies on the
  // truly visible facet (1 px tolerance at source facet borders).
  long texel_correct = 0;
  long holes = 0;        // ... painted by no triangle.
  long disoccluded = 0;  // Object pixels whose surface the source does not see (excluded).
  long outside = 0;      // ... seen by the source outside its tessellated domain (excluded).
  // Covered pixels whose surface lies, in the source, in a non-planar triangle, and how many of
  // them are nevertheless correct: PlanarFraction() leaves them out.
  long nonplanar = 0;
  long nonplanar_correct = 0;
  long unplaced = 0;  // Excluded: the surface lies in a triangle the plan could not place.
  double Fraction() const { return covered ? double(correct) / double(covered) : 0.0; }
  double PlanarFraction() const {
    return covered > nonplanar ? double(correct - nonplanar_correct) / double(covered - nonplanar)
                               : 0.0;
  }
  double TexelFraction() const { return covered ? double(texel_correct) / double(covered) : 0.0; }
};

// Paints `plan` (one source) in order on the CPU and scores it against the true novel facet-id
// buffer. `src_render` / `novel_render`: true renders; `triangle_facet`: TriangleFacets(...).
VisibilityScore ScoreVisibility(const SourcePlan& plan, const SourceTruth& truth,
                                const synth::PinholeCamera& src,
                                const synth::RenderResult& src_render,
                                const synth::PinholeCamera& novel,
                                const synth::RenderResult& novel_render,
                                cv::Mat* last_painted = nullptr);

// Background triangles of a first tessellation (majority facet -1, e.g. sky between roofs in the
// convex hull) as `excluded_regions` of the view: what an operator declares for such a scene.
// Returns how many were declared.
int ExcludeBackground(const ViewTessellation& tess, const SourceTruth& truth, SceneView* view);

// Ground-truth per-vertex novel positions (project the true 3-D point; T-junctions and other
// non-world points are left invalid).
std::vector<NovelVertex> TrueNovelVertices(const ViewTessellation& tess, const synth::World& world,
                                           const synth::PinholeCamera& novel);

// The true F_b_from_a of two cameras.
Eigen::Matrix3d TrueFundamental(const synth::PinholeCamera& a, const synth::PinholeCamera& b);

// Oracle transfer: triangulate (x_a, x_b) with the true cameras, project into `novel`.
std::optional<NovelVertex> OracleTransfer(const synth::PinholeCamera& a, const Eigen::Vector2d& x_a,
                                          const synth::PinholeCamera& b, const Eigen::Vector2d& x_b,
                                          const synth::PinholeCamera& novel);

// Novel cameras of the occlusion scenes, from the three arc source cameras `v`.
synth::PinholeCamera BetweenCamera(const std::vector<synth::PinholeCamera>& v);  // Halfway 1-2.
synth::PinholeCamera BehindCamera(const std::vector<synth::PinholeCamera>& v);   // Behind view 1.
// From view 0 (on the left) most of the way to view 1 (in front): the left walls that view 0
// sees turn away.
synth::PinholeCamera TurnAwayCamera(const std::vector<synth::PinholeCamera>& v);
// Strong parallax between the box and the house: the box slides over the wall behind it.
synth::PinholeCamera WideCamera(const std::vector<synth::PinholeCamera>& v);
synth::PinholeCamera BehindAsideCamera(const std::vector<synth::PinholeCamera>& v);
synth::PinholeCamera NearCamera(const std::vector<synth::PinholeCamera>& v);  // Beside view 1.

// The occlusion scenes: `preset` seen by the default arc of source cameras, one novel camera
// made from them (one of the functions above), this noise on every exported point, no
// supersampling (facet-id and depth buffers are exact per pixel).
using NovelCameraFn = std::function<synth::PinholeCamera(const std::vector<synth::PinholeCamera>&)>;
synth::SynthOptions OcclusionSceneOptions(synth::Preset preset, const NovelCameraFn& novel,
                                          double noise_px);

// Whether pixel (x, y) (not on the image border) touches another facet in its 3x3 neighbourhood.
bool AtFacetBorder(const cv::Mat& facet_id, int x, int y);

}  // namespace sv::mesh::testing
