// Seed geometry of a pair of photographs (issue 15; paper section 4, stage 1, done without the
// operator): SIFT keypoints (Lowe 2004, OpenCV's main module since 4.4) with RootSIFT descriptors
// (Arandjelovic and Zisserman 2012), matched by the ratio test in both directions and kept when
// mutual (COLMAP's cross check), and a fundamental matrix per pair by MAGSAC++ (OpenCV USAC). A
// pair whose F inliers one homography also explains is labelled planar: a plane or a pure rotation
// leaves F undetermined, so such a pair does not guide corner matching. "Explains" is stricter
// than COLMAP's 80% (max_H_inlier_ratio): on a synthetic house seen 25 degrees apart the ground
// alone holds 82% of the matches, and the other 18% (29 points on the buildings) fix F well; so a
// pair is planar when >= 90% of the inliers lie on one homography or fewer than 15 lie off it.
//
// SIFT keypoints are not where scene vertices go: OpenCV 4.6 shifts them by about 0.25 px
// (first-octave upsampling, opencv#23123); they only give F and the local planes that centre the
// corner search (corner_matching.h). Everything is deterministic: keypoints are put in a total
// order before the strongest are kept, the matcher is brute force, and MAGSAC++ and RANSAC run with
// fixed seeds.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace sv::photos {

struct FeatureOptions {
  int max_features = 4096;  // Strongest keypoints kept per photo.
  // Photos are reduced to this longest side for SIFT (more would cost time, not accuracy of F).
  int max_side = 1600;
  double ratio = 0.8;  // Lowe's ratio test, both directions (COLMAP's default).
  // SIFT's contrast threshold (OpenCV's default 0.04): half of it also finds the keypoints of
  // soft, low-contrast texture (plaster, painted boards) that the default leaves out.
  double contrast_threshold = 0.02;
};

struct ViewFeatures {
  std::vector<Eigen::Vector2d> x;  // Keypoint positions, full-resolution pixels (scene.h).
  cv::Mat descriptors;             // One RootSIFT row (CV_32F, unit L2 norm) per keypoint.
};

// `grey`: CV_8U.
ViewFeatures ExtractFeatures(const cv::Mat& grey, const FeatureOptions& options = {});

// Mutual ratio-test matches (index in a, index in b), ascending index in a.
std::vector<std::pair<int, int>> MatchFeatures(const ViewFeatures& a, const ViewFeatures& b,
                                               double ratio);

struct PairGeometryOptions {
  double f_threshold_px = 2.0;  // MAGSAC++ noise bound (COLMAP verifies at 4 px).
  int min_inliers = 15;         // COLMAP's min_num_inliers.
  double planar_ratio = 0.9;    // H inliers / F inliers at or above which the pair is planar ...
  int min_off_plane = 15;       // ... or with fewer F inliers than this off the homography.
  double h_threshold_px = 2.0;
};

struct SeedPairGeometry {
  int matches = 0;                                       // Mutual ratio-test matches.
  int inliers = 0;                                       // Of those, consistent with F.
  bool has_fundamental = false;                          // >= min_inliers inliers.
  Eigen::Matrix3d F_b_from_a = Eigen::Matrix3d::Zero();  // x_b^T F x_a = 0, unit norm.
  double rms_px = 0.0;         // RMS of both epipolar distances over the inliers.
  int homography_inliers = 0;  // F inliers within h_threshold_px of one homography.
  bool planar = false;
  Eigen::Matrix3d H_b_from_a = Eigen::Matrix3d::Identity();
  // The F inliers (positions in a and in b), for the local planes of guided matching.
  std::vector<Eigen::Vector2d> inliers_a, inliers_b;
  bool usable() const { return has_fundamental && !planar; }
};

SeedPairGeometry EstimateSeedGeometry(const ViewFeatures& a, const ViewFeatures& b,
                                      const std::vector<std::pair<int, int>>& matches,
                                      const PairGeometryOptions& options = {});

// Is the pair (x_in_a, x_in_b) explained by one homography for at least `ratio` of it? Fills H
// and the count. Used for the seed matches and again for the corner matches.
bool ExplainedByHomography(const std::vector<Eigen::Vector2d>& x_in_a,
                           const std::vector<Eigen::Vector2d>& x_in_b, double threshold_px,
                           double ratio, Eigen::Matrix3d* H_b_from_a, int* inliers);

}  // namespace sv::photos
