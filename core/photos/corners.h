// Scene corners of one photograph (the vertices of its mesh; paper section 4: "corners are
// detected ... to sub-pixel accuracy"): Harris corners (cv::goodFeaturesToTrack) and the
// junctions of line segments (cv::LineSegmentDetector, von Gioi et al. 2012: two segments whose
// ends meet near their lines' intersection, an L-junction, put a corner there even where the
// Harris response is weak, as at a facet corner of low contrast), all refined by cv::cornerSubPix
// (Forstner's gradient-orthogonality estimator). The segments are kept: they become the edges
// (edges.h).
//
// Pixel convention of scene.h (centre of the top-left pixel at (0, 0)), which is OpenCV's for
// corners and LSD's at scale 1; at LSD's default scale 0.8 its coordinates come out 0.125 px
// short (it divides by the scale without the half-pixel shift), corrected here.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace sv::photos {

struct Segment {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  double length() const { return (b - a).norm(); }
};

struct CornerOptions {
  int max_corners = 4000;
  double quality = 0.001;  // goodFeaturesToTrack's qualityLevel (of the strongest response).
  double min_distance_px = 3.0;
  int block_size = 3;
  double harris_k = 0.04;
  double min_segment_px = 8.0;  // Shorter LSD segments are dropped (texture, noise).
  // An L-junction: the two lines cross within this of an end of each segment, at >= 20 degrees.
  double junction_px = 4.0;
  double junction_min_deg = 20.0;
  int subpix_half_window = 5;        // cornerSubPix window (2 x 5 + 1)^2.
  double max_subpix_shift_px = 2.0;  // A refinement moving farther found no corner there.
  double min_separation_px = 2.0;    // Closer corners are one (the stronger is kept).
};

struct ViewCorners {
  std::vector<Eigen::Vector2d> corners;  // Junctions first, then Harris (strongest first).
  std::vector<Segment> segments;
  int harris = 0;     // Corners from goodFeaturesToTrack ...
  int junctions = 0;  // ... and from segment junctions, after refinement and de-duplication.
};

// LSD segments of `grey` (CV_8U) at least `min_length_px` long, in scene.h pixels.
std::vector<Segment> DetectSegments(const cv::Mat& grey, double min_length_px);

ViewCorners DetectCorners(const cv::Mat& grey, const CornerOptions& options = {});

// Sub-pixel refinement of `points` in place (cornerSubPix); points that move farther than
// `max_shift_px` are set to NaN.
void RefineCorners(const cv::Mat& grey, std::vector<Eigen::Vector2d>* points, int half_window,
                   double max_shift_px);

}  // namespace sv::photos
