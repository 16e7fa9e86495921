// The render plan: what the GL renderer draws for one novel view. Produced by the mesh module
// (tessellation, visibility-compatible order, back-face culling, T-junctions; paper sections
// 4-5), consumed by the render module (projective texture mapping, section 5.1). Coordinates
// follow the pixel convention of core/scene/scene.h (centre of the top-left pixel is (0, 0)).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace sv {

struct PlanTriangle {
  std::array<Eigen::Vector2d, 3> dst;  // Vertices in novel-view pixels.
  std::array<Eigen::Vector2d, 3> src;  // The same vertices in source-view pixels.
  // Maps homogeneous novel-view pixels to homogeneous source-view pixels for every point of the
  // triangle's plane (eq. (2): three vertices plus the epipole as fourth point). The fill is
  // exact: x_in_src ~ src_from_dst * x_in_dst per fragment, not an affine approximation.
  Eigen::Matrix3d src_from_dst = Eigen::Matrix3d::Identity();
  std::int32_t source_triangle = -1;  // Index into the source view's tessellation.
  float quality = 1.0f;  // Higher is better; used to choose between sources (render module).
  // Nearness to the novel camera at the three vertices (has_depth): a depth key in pixels of
  // parallax, SMALLER = NEARER, comparable between all triangles of all sources of the plan,
  // affine in novel-view pixels over the triangle (projective depth of the triangle's plane, the
  // plan builder's DepthCameras), plus the triangle's distrust (photo-inconsistency) as a
  // constant offset. Without depth (a source with no camera in the request's projective frame:
  // homography-only scenes) the renderer ranks the triangle behind every triangle with depth.
  std::array<float, 3> depth_px = {0.0f, 0.0f, 0.0f};
  bool has_depth = false;
};

struct SourcePlan {
  int view = -1;  // Index of the source view in the scene.
  // Painter's order: triangles[0] is drawn first, the last one ends up on top.
  std::vector<PlanTriangle> triangles;
};

struct TriangleCounts {
  int total = 0;
  int drawn = 0;
  int culled_backfacing = 0;
  int tjunctions = 0;
  int order_cycles_broken = 0;
  int degenerate_dropped = 0;
  // Drawn with a neighbour's plane (photo-consistency's plane selection: a triangle spanning a
  // depth discontinuity drawn as the surface most of it shows).
  int replanned = 0;
  // Not drawable: a corner that could not be placed in the novel view, or a triangle whose
  // homography is degenerate or would send part of it through infinity.
  int invalid = 0;
  // Left out because photo-consistency distrusts them (PlanOptions::min_weight).
  int distrusted = 0;
};

struct RenderPlan {
  int width = 0;
  int height = 0;
  std::vector<SourcePlan> sources;
  TriangleCounts counts;
  // Two surfaces whose depth keys differ by less than this (px of parallax) are taken for the
  // same surface: the better-sampled source wins there, not the nearer one (render module).
  float depth_tolerance_px = 2.0f;
};

}  // namespace sv
