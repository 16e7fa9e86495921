// Edges of a photos-only scene (the image edges the paper's operator draws, section 4, which the
// Constrained Delaunay triangulation keeps as constraints): line segments (corners.h, LSD) snapped
// to tracked corners at both ends, or passing through two or more of them in a row (the chain of a
// facet border through its corners, core/vgg's rules), and kept only where the same pair of scene
// points is joined in two or more views, which a segment of texture or a chance alignment rarely
// is. In each view, of two kept edges that cross (a CDT constraint may not cross another without a
// vertex there) the one with less support is dropped: fewer views, then the longer.
// T-junction candidates (paper section 5.3): where a segment ends on the interior of another
// segment, away from any corner, an edge likely disappears behind an occluding one.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/photos/corners.h"
#include "core/scene/scene.h"

namespace sv::photos {

struct EdgeOptions {
  double snap_px = 3.0;  // Segment end to tracked corner (core/vgg's default).
  int min_views = 2;     // Views that must join the same two scene points.
  // Line chains: corners within this many sigma of the measured corner-to-line noise (at least
  // chain_min_px, at most snap_px) lie on a segment.
  double chain_sigmas = 3.0;
  double chain_min_px = 1.0;
  // T-junction: an end within tjunction_px of another segment's line, at least tjunction_inside_px
  // inside its ends, at >= 20 degrees, and no corner within snap_px.
  double tjunction_px = 2.0;
  double tjunction_inside_px = 4.0;
};

struct EdgeStats {
  int segments = 0;
  int candidate_edges = 0;   // Distinct (view, point pair) from snapping and chains.
  int single_view = 0;       // Of those, dropped: joined in fewer than min_views views.
  int crossing_dropped = 0;  // Dropped in a view because a better edge crosses it.
  int edges = 0;             // Kept, all views.
  int tjunction_candidates = 0;
};

struct EdgeResult {
  std::vector<std::vector<ViewEdge>> edges;              // Per view, a < b, sorted.
  std::vector<std::vector<Eigen::Vector2d>> tjunctions;  // Per view: candidate positions.
  EdgeStats stats;
};

// `segments[v]` and `points[v]` (the tracked corners of view v, scene ids) per view.
EdgeResult BuildEdges(const std::vector<std::vector<Segment>>& segments,
                      const std::vector<std::vector<ViewPoint>>& points,
                      const EdgeOptions& options = {});

}  // namespace sv::photos
