// Points on a known plane that only one source view shows (goes beyond the paper): a corner of a
// window or a door painted on a wall, hidden in the other source by something in front of the
// wall. The transfer needs two sources, so such a corner is left out of the mesh and the window is
// drawn as a wedge from the corners that remain (the 5-view house: the door and the left window
// behind the box). Yet its plane is known: it lies inside the wall's planar group and its scene
// edges lead to the wall's corners. So it gets a virtual correspondence in the partner view, where
// the wall's homography puts it, and is transferred like any other correspondence.
//
// Rule, per point p that this view shows and no other used view does: p takes the plane of the
// planar group G that holds the most of its transferable scene-edge neighbours, two at least. Two
// edges of a polygon that end on one plane's corners put the polygon's corner on that plane (a
// door's hidden bottom corner, joined to its other bottom corner and to its top corner; a box's
// hidden back corner, joined to two corners of the box's top). Edges to other one-view points do
// not count. Measured and not taken: "p inside a triangle of G" (the door corner's triangle
// spans the box and the ground, not the wall), votes shared along edges between one-view points
// (see the .cc). A corner with a single edge to G (the window's hidden lower corner, whose
// neighbour along the bottom is hidden too) stays out.
// The virtual position is G's homography (aligned on its pixels where group_alignment.h accepted
// it, else its corners' fit) applied to p.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/mesh/photo_consistency.h"
#include "core/mesh/planar_groups.h"
#include "core/mesh/tessellation.h"
#include "core/scene/scene.h"

namespace sv::mesh {

struct DecalPoint {
  PointId id = -1;
  int group = -1;                                          // In the mesh without it.
  Eigen::Vector2d x_in_partner = Eigen::Vector2d::Zero();  // Virtual, in groups.partner_view.
};

// `view`: the source view (all its points and edges); `tess`/`groups`: its mesh without the
// one-view points, with `partner` the groups' partner (its x_in_w index-aligned with tess).
// `one_view`: the ids of the view's points that no other used view shows.
std::vector<DecalPoint> FindDecalPoints(const SceneView& view, const ViewTessellation& tess,
                                        const PlanarGroups& groups,
                                        const ConsistencyPartner& partner,
                                        const std::vector<PointId>& one_view);

}  // namespace sv::mesh
