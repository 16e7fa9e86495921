// Image-quality measures of a rendered novel view against the real image of that view, as
// `sparseview eval` reports them (and the README's quality figures come from): over the region
// the view should cover (the convex hull of the points it shares with the sources), nothing
// masked at facet or occlusion borders, because that is where renders go wrong.
//
//  * coverage: hull pixels the render covers (alpha > 0) / hull pixels;
//  * PSNR: grey-level PSNR over the covered hull pixels (grey = OpenCV's BGR -> grey weights);
//  * SSIM: mean structural similarity (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5,
//    K1 = 0.01, K2 = 0.03) over the covered hull pixels;
//  * gross share: hull pixels that are uncovered or off by more than `gross_grey` grey levels,
//    over hull pixels (a hole and a wrong surface count the same: both are what a user sees).
//
// The hull is rasterized the way the leave-one-out script of the project's checks does it
// (vertices truncated to integer pixels, cv::fillConvexPoly), so both report the same pixels.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace sv::eval {

inline constexpr int kDefaultGrossGrey = 48;

// CV_8U mask (1 inside) of the convex hull of `points` (pixels) in a width x height image.
cv::Mat HullMask(const std::vector<Eigen::Vector2d>& points, int width, int height);

// Grey CV_8U image of a 1-, 3- (BGR) or 4-channel (BGRA) 8-bit image.
cv::Mat ToGrey(const cv::Mat& image);

struct ImageScore {
  long hull_px = 0;
  long covered_px = 0;
  double coverage = 0.0;  // covered / hull
  double psnr_db = 0.0;   // over covered hull pixels (0 when none)
  double ssim = 0.0;      // over covered hull pixels (0 when none)
  double gross = 0.0;     // (uncovered + |error| > gross_grey) / hull
  long gross_px = 0;      // ... its numerator
  double mean_abs_grey = 0.0;
  double sse = 0.0;  // Sum of squared grey errors over covered hull pixels (PSNR's numerator).
};

// `render_bgra`: CV_8UC4 (straight alpha, 0 = uncovered); `truth`: the real image (any of the
// ToGrey formats), same size; `hull`: CV_8U mask. Throws std::invalid_argument on size or type
// mismatches.
ImageScore ScoreImage(const cv::Mat& render_bgra, const cv::Mat& truth, const cv::Mat& hull,
                      int gross_grey = kDefaultGrossGrey);

// Per-pixel SSIM map of two grey images (CV_32F).
cv::Mat SsimMap(const cv::Mat& grey_a, const cv::Mat& grey_b);

// Heat map of |render - truth| (grey levels, x3 gain, JET colours), white where uncovered, the
// hull outline in black; BGR.
cv::Mat ErrorImage(const cv::Mat& render_bgra, const cv::Mat& truth, const cv::Mat& hull);

// The render flattened for display: uncovered pixels checkered grey (so holes show as holes);
// BGR.
cv::Mat DisplayRender(const cv::Mat& render_bgra);

}  // namespace sv::eval
