// Planar groups: the triangles of a source view's tessellation that lie on one plane, found at
// scene load, so that each facet is texture-mapped by ONE homography fitted to all of its
// vertices (goes beyond the paper, which fills each triangle by its own eq. (2) map). Eq. (2) from
// three corners and the epipoles passes through the corners exactly, so the noise of those three
// corners is the whole error of the map, amplified where a side points at the epipole; a
// least-squares homography over the n vertices of a facet averages that noise (about 1 / sqrt(n)
// of it at the centre of the facet). "Model only what the scene needs": a wall of twenty points
// is one plane, not thirty independent ones.
//
// Grouping (per source view and set of used views): triangles drawn with their own plane whose
// corners a partner view sees are grown from the largest one across shared edges; a neighbour
// joins when its new corner, mapped into the partner by the group's homography (eq. (2) while the
// group has three vertices, then the least-squares fit of all of them), lands within
// max(min_px, sigmas x the pair's noise) of where the partner sees it. The constrained edges of
// the tessellation do not stop the growth: a window painted on a wall is the wall's plane.
//
// Per request (plan_builder.h) the group's homography from the source into the novel view is
// fitted to its vertices' novel positions and fills every triangle of the group; the triangles'
// corners stay where the transfer puts them (shared with the neighbours: no cracks). A group
// whose fit leaves a vertex off by more than the tolerance is not used (each triangle keeps its
// own map).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/mesh/photo_consistency.h"
#include "core/mesh/tessellation.h"

namespace sv::mesh {

struct PlanarGroupOptions {
  double min_px = 1.0;
  double sigmas = 3.0;
  int min_vertices = 4;  // Smaller groups are not kept (a triangle is its own plane).
};

struct PlanarGroups {
  std::vector<int> group_of_triangle;      // -1: in no group.
  std::vector<std::vector<int>> vertices;  // Per group, its tessellation vertices (sorted).
  int grouped_triangles = 0;
  // The partner view whose correspondences grew the groups (an index into the partners given to
  // FindPlanarGroups; -1: none), and per group its homography into that partner refined on the
  // group's pixels (group_alignment.h; nullopt: not aligned, the corners' fit stands).
  int partner = -1;
  int partner_view = -1;  // Its scene index (ConsistencyPartner::view).
  std::vector<std::optional<Eigen::Matrix3d>> w_from_v;
  // Per aligned group, where the plan transfers its plane (plan_builder.h, group_plane): its
  // vertices' source positions, all of them up to eight, else the extremes along four directions.
  std::vector<std::vector<Eigen::Vector2d>> plane_points;
  int aligned = 0;  // Groups with an accepted alignment.
};

// `consistency`: the triangles' planes (only triangles drawn with their own plane are grouped).
PlanarGroups FindPlanarGroups(const ViewTessellation& tess,
                              const std::vector<ConsistencyPartner>& partners,
                              const TriangleConsistency& consistency,
                              const PlanarGroupOptions& options = {});

// Least-squares homography dst ~ H src (normalized DLT), signed so that most of `src` map with a
// positive third coordinate (callers test w > 0 for "in front"), and the largest residual
// |H src - dst| (px); nullopt for fewer than four points or a degenerate set.
struct FittedHomography {
  Eigen::Matrix3d dst_from_src = Eigen::Matrix3d::Identity();
  double max_residual_px = 0.0;
};
std::optional<FittedHomography> FitHomography(const std::vector<Eigen::Vector2d>& src,
                                              const std::vector<Eigen::Vector2d>& dst);

// The corners of a group (`vertices`, tessellation indices) that `partner` sees: their positions
// in the source view (xv) and in the partner (xw), index-aligned.
void GroupCorners(const ViewTessellation& tess, const std::vector<int>& vertices,
                  const ConsistencyPartner& partner, std::vector<Eigen::Vector2d>* xv,
                  std::vector<Eigen::Vector2d>* xw);

}  // namespace sv::mesh
