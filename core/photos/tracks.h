// Tracks (scene points) from pairwise corner matches: union-find over (view, corner) nodes, where
// a link that would put two corners of one view into one track is refused (the track would be two
// scene points, OpenMVG and COLMAP drop or split such tracks; refusing the weaker link keeps the
// rest), links taken strongest first so that the refused one is the doubtful one. Every pair of
// observations of a track, also pairs linked only through a third view, is then checked against
// that pair's epipolar geometry (Sampson distance; a planar pair's homography): the observation
// with the most violations is dropped until the track agrees with itself.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/photos/corner_matching.h"

namespace sv::photos {

struct Observation {
  int view = -1;
  int corner = -1;  // Index into that view's corners.
};

struct PairMatches {
  int view_a = -1;  // view_a < view_b
  int view_b = -1;
  std::vector<CornerMatch> matches;  // a in view_a, b in view_b
};

// The geometry a track's pair of observations is checked against.
struct PairModel {
  int view_a = -1;  // view_a < view_b
  int view_b = -1;
  bool has_fundamental = false;
  Eigen::Matrix3d F_b_from_a = Eigen::Matrix3d::Zero();
  bool planar = false;  // Checked against H instead.
  Eigen::Matrix3d H_b_from_a = Eigen::Matrix3d::Identity();
  double threshold_px = 2.0;
};

struct Track {
  std::vector<Observation> observations;  // Ascending view, one per view.
};

struct TrackStats {
  int links = 0;                    // Matches offered.
  int links_refused_same_view = 0;  // Would have put two corners of one view in a track.
  int observations_dropped = 0;     // Inconsistent with some pair of the track.
  int tracks_dropped = 0;           // Left with fewer than two observations.
  int tracks = 0;
  std::vector<int> by_views;  // [n]: tracks seen in n views.
};

// `num_corners[v]`: corners of view v. `models`: any order, missing pairs are not checked.
// Tracks come in a deterministic order: by their first observation (view, corner).
std::vector<Track> BuildTracks(const std::vector<int>& num_corners,
                               const std::vector<PairMatches>& matches,
                               const std::vector<std::vector<Eigen::Vector2d>>& corners,
                               const std::vector<PairModel>& models, TrackStats* stats = nullptr);

}  // namespace sv::photos
