// Plane-guided correlation windows, shared by the matchers that look for a corner's correspondent
// along its epipolar line (core/matching guided matching at import, core/photos corner matching):
// the (2r+1)^2 window around a corner of view a, each sample's position carried into view b by the
// plane homography of the surface there (eq. (2)), so the window is compared with what that plane
// shows in b rather than with an axis-aligned square; and the normalized cross-correlation of such
// a window at a candidate position in b.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace sv::matching {

// Bilinear grey level of a CV_32F image at (x, y) (pixel centres at integers); false outside.
bool SampleBilinear(const cv::Mat& grey, double x, double y, double* out);

// Pixels -> coordinates centred on the image and scaled by its size (conditions eq. (2)).
Eigen::Matrix3d ImageNormalizer(const cv::Mat& grey);

struct WarpedWindow {
  std::vector<double> values;            // grey levels of a, mean removed (0 where outside a)
  std::vector<Eigen::Vector2d> offsets;  // where each sample lands in b, relative to `centre`
  Eigen::Vector2d centre;                // H x
  double sum_squares = 0.0;              // of `values`
  double Contrast() const { return std::sqrt(sum_squares / double(values.size())); }
};

// The window of radius r around x in `grey_a` and its image through `b_from_a`; nullopt where the
// homography sends x or a sample to infinity.
std::optional<WarpedWindow> MakeWarpedWindow(const cv::Mat& grey_a, const Eigen::Vector2d& x,
                                             const Eigen::Matrix3d& b_from_a, int r);

// The normalized cross-correlation of `w` with `grey_b` around position c (the window's offsets
// added to c): in [-1, 1], -1 for a flat patch of b; nullopt when a sample falls outside b.
// `scratch` holds b's samples (sized by the call).
std::optional<double> Correlate(const WarpedWindow& w, const cv::Mat& grey_b,
                                const Eigen::Vector2d& c, std::vector<double>* scratch);

}  // namespace sv::matching
