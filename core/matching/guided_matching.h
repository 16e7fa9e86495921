// Guided matching along epipolar lines: finds, at scene load, where a corner of one view lies in
// another view that has no match for it, so that the mesh of a source view can use more of its
// corners (paper section 4: only points seen in two source views can be transferred, and every
// triangle spanning two planes is drawn with the wrong homography).
//
// For a corner x_a of view a with no observation in view b (a scene point seen in other views, or
// a detected corner matched nowhere):
//  1. the Delaunay triangle of the points a and b share that contains x_a (or, just outside their
//     hull, the nearest one) gives, with the epipoles as fourth point, the plane homography
//     H_b_from_a of eq. (2): where x_a would be if it lay on that triangle's plane;
//  2. the correspondent must lie on the epipolar line F x_a, so candidates are sampled along it
//     (step 0.5 px, +-search_px around the foot of H x_a): the search is 1-D, the homography only
//     centres it and shapes the window;
//  3. each candidate is scored by the normalized cross-correlation of a (2r+1)^2 window of view a
//     with view b sampled through H moved to that candidate (so foreshortening between views does
//     not decorrelate the windows); the best score is refined by a parabola;
//  4. it is accepted when the score is >= min_ncc, the same search from the match back into view a
//     returns to x_a (within max_back_px; an occluded corner whose line crosses some other texture
//     fails this), no other peak on either line comes within min_margin of the best (repeated
//     patterns), and no existing point of b lies within min_separation_px of it (that corner is
//     already another scene point).
// Known limit: a silhouette corner hidden in b by its own object (the back corner of a roof) can
// match a visible silhouette corner further along its line that looks the same through a local
// window, in both directions; the synthetic test counts such matches.
// Matches are exactly on the epipolar line of the pair's F, so they never look like T-junctions
// (core/mesh/tjunction.h) and they do not change F when the geometry is refitted with them.
//
// Densifying is an explicit step (`sparseview import vgg --densify`): the scene then stores the
// matches as ordinary observations and records what was added under "densified".
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "core/scene/scene.h"
#include "core/transfer/scene_geometry.h"

namespace sv::matching {

struct GuidedMatchingOptions {
  int patch_radius = 7;  // Window (2r+1)^2 in the view the corner comes from.
  // Along the epipolar line, each side of the plane prediction: the parallax of a corner against
  // the plane of the shared points around it (Merton College: up to ~30 px at a recessed window
  // or a roof edge).
  double search_px = 40.0;
  double step_px = 0.5;  // Sampling of the line (the peak is refined by a parabola).
  // Score to accept, in both directions. The return check is what rejects wrong peaks: on Merton
  // College (views 0 and 2) matches accepted at 0.5 are as accurate against the ground truth as
  // those at 0.8 (median 0.52 px, p90 1.5 px), and 25% more of them are found.
  double min_ncc = 0.5;
  double max_back_px = 1.0;  // The match matched back lands this close to the corner.
  // The best score exceeds every other peak of its line (1.5 px or more away) by this much, in
  // both directions: a repeated pattern along the line (window bars, roof tiles) is refused.
  double min_margin = 0.02;
  double min_separation_px = 2.0;  // From existing points of the target view, and between matches.
  // Corners outside the hull of the shared points, up to this far from one of them, take the
  // plane of that point's nearest triangle (0: hull only). The hull's border is where the mesh
  // has its longest, least planar triangles, so corners there help most (Merton College, view 1
  // from 0 and 2: +0.15 dB in the render).
  double max_outside_px = 100.0;
  double min_contrast = 3.0;  // Grey-level standard deviation of the window (flat: skipped).
  // A tracked point seen by a third taking-part view must be matched within this (or 4 sigma of
  // the pair) of where the two epipolar lines meet (else it is hidden there: refused).
  double third_view_px = 2.0;
  // Only these views take part (empty: all). Evaluations keep a held-out view out, so that
  // nothing about it (its corners, its image) reaches the source views' matches.
  std::vector<int> views;
};

// Counts for one direction from -> to.
struct DirectionStats {
  int from = -1;
  int to = -1;
  int candidates = 0;   // Corners of `from` without an observation in `to`.
  int outside = 0;      // Outside the shared points' hull, or the window leaves an image.
  int flat = 0;         // Window contrast below min_contrast.
  int low_score = 0;    // Best score below min_ncc.
  int failed_back = 0;  // Matching back did not return to the corner.
  int ambiguous = 0;    // Another peak on the line scores within min_margin.
  int conflicts = 0;    // Too close to an existing point, or to a better match.
  int occluded = 0;     // A tracked point whose third view puts it elsewhere on the line.
  int matched = 0;      // Observations added in `to`.
  int new_points = 0;   // Of those, corners that were matched nowhere before.
};

struct DensifyReport {
  std::vector<DirectionStats> directions;
  int observations_added = 0;
  int points_added = 0;
  double ms = 0.0;
  nlohmann::json ToJson() const;
};

// Adds the matches to `scene` (observations of existing ids; corners of `unmatched[v]` that find a
// match become new points with ids above every existing one, observed in their own view and the
// matched one). `unmatched` is indexed by view (may be empty or shorter: no extra corners);
// their ids are ignored. Estimates the pair geometry itself (ComputeSceneGeometry: detected
// points only). Needs decoded images (scene->views[v].pixels); views without them, and pairs
// without a non-degenerate fundamental matrix, are skipped. Records the report under
// scene->extra["densified"].
DensifyReport DensifyScene(Scene* scene, const std::vector<std::vector<ViewPoint>>& unmatched,
                           const GuidedMatchingOptions& options = {});

}  // namespace sv::matching
