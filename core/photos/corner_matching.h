// Corners of one photo matched to corners of another along epipolar lines (the guided matching
// of section 4's correspondence stage, done without the operator): for a corner x_a, only detected
// corners of b within `band_px` of its epipolar line F x_a and within `search_px` along it of the
// plane prediction are candidates; the prediction is eq. (2)'s homography of the local plane (the
// Delaunay triangle of the support correspondences around x_a, with the epipoles as fourth point),
// which also warps the correlation window so that foreshortening between the views does not
// decorrelate it (as core/matching does for its 1-D search). A match is the candidate with the
// best normalized cross-correlation, accepted when it is mutual (x_a is also the best corner for
// it), scores >= min_ncc and beats the runner-up on both sides by min_margin (repeated texture
// along the line is refused rather than guessed).
//
// Unlike core/matching (which finds a correlation peak for a corner that has no detected
// counterpart), both ends here are detected corners, refined independently, so a track's
// observations are all corner-detector positions; the unmatched corners stay candidates for the
// pipeline's guided matching (scene.json "unmatched_corners").
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/photos/features.h"

namespace sv::photos {

struct CornerMatchOptions {
  double band_px = 3.0;     // Distance of a candidate from the epipolar line.
  double search_px = 40.0;  // Along the line, each side of the plane prediction (parallax).
  int patch_radius = 6;     // Window (2r+1)^2.
  double min_ncc = 0.75;
  double min_margin = 0.05;
  double min_contrast = 3.0;  // Grey-level standard deviation of the window (flat: skipped).
  // Corners outside the support's hull take the nearest triangle's plane up to this far.
  double max_outside_px = 150.0;
};

struct CornerMatch {
  int a = -1;  // Index into corners_a ...
  int b = -1;  // ... and corners_b.
  double score = 0.0;
};

struct CornerMatchStats {
  int corners = 0;   // Corners of a tried.
  int no_plane = 0;  // No support triangle near them (or a degenerate plane).
  int flat = 0;
  int no_candidate = 0;  // No corner of b in the band.
  int low_score = 0;
  int ambiguous = 0;  // Runner-up within the margin, or not mutual.
  int matched = 0;
};

// `grey_a`, `grey_b`: CV_32F. `support_a[i]` <-> `support_b[i]`: correspondences of the pair (at
// least 3 not collinear), e.g. the seed geometry's F inliers. Matches are ascending in `a`.
std::vector<CornerMatch> MatchCorners(
    const cv::Mat& grey_a, const cv::Mat& grey_b, const std::vector<Eigen::Vector2d>& corners_a,
    const std::vector<Eigen::Vector2d>& corners_b, const Eigen::Matrix3d& F_b_from_a,
    const std::vector<Eigen::Vector2d>& support_a, const std::vector<Eigen::Vector2d>& support_b,
    const CornerMatchOptions& options = {}, CornerMatchStats* stats = nullptr);

// The whole guided matching of a pair from its seed geometry: corners matched in the seed F's
// band (at least options.band_px, else track_sigmas x the seed RMS), F refitted to those matches
// by MAGSAC++ (corners are sub-pixel where SIFT keypoints are biased), and the corners matched
// again in the band the refitted F allows (track_sigmas x the matches' robust noise, at least
// min_threshold_px), with the first pass's matches added to the support of the local planes; F is
// refitted once more to the final matches, and matches farther from it than the bound dropped.
struct GuidedPairMatching {
  bool ok = false;
  Eigen::Matrix3d F_b_from_a = Eigen::Matrix3d::Zero();
  double sigma_px = 0.0;      // Robust noise of the matches about F (1.4826 x median Sampson).
  double threshold_px = 0.0;  // Bound of the track checks: track_sigmas x sigma, at least the min.
  double rms_px = 0.0;        // RMS epipolar distance of the kept matches.
  std::vector<CornerMatch> matches;
  int first_pass = 0;      // Matches of the first pass, for the report.
  CornerMatchStats stats;  // Of the second pass.
  std::string note;        // Why it failed.
};
GuidedPairMatching MatchPairCorners(const cv::Mat& grey_a, const cv::Mat& grey_b,
                                    const std::vector<Eigen::Vector2d>& corners_a,
                                    const std::vector<Eigen::Vector2d>& corners_b,
                                    const SeedPairGeometry& seed, const CornerMatchOptions& options,
                                    double track_sigmas, double min_threshold_px, int min_inliers);

}  // namespace sv::photos
