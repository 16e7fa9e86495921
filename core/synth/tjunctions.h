// T-junction marks on a synthetic scene, as the paper's operator makes them (section 5.3, Fig. 7
// and 9): where a world edge disappears behind an occluding edge in a view, the point T where
// the edge's image meets the occluder's image is added to the view, the visible part of the edge
// becomes an edge to T and the occluding (top) edge is split at T. The junctions of one world edge
// get one id in every view that shows them (the paper matches them like corners), although they
// are not images of one 3-D point: the mesh module detects them by their epipolar residual and
// recovers their true correspondents (core/mesh/tjunction.h). Without marks, the Constrained
// Delaunay triangulation joins an occluder's corners to the surface behind it, and those
// triangles span a depth discontinuity.
#pragma once

#include <vector>

#include "core/scene/scene.h"
#include "core/synth/synth.h"

namespace sv::synth {

// First id of T-junction points: kTJunctionIdBase + 2 * world edge index + (hidden end is a).
inline constexpr PointId kTJunctionIdBase = 1'000'000;

// Adds the marks to `scene` (ToScene(synth) or a copy of it); returns how many per view.
std::vector<int> MarkTJunctions(const SynthScene& synth, Scene* scene);

}  // namespace sv::synth
