// Photometric alignment of planar groups (goes beyond the paper): the homography that maps a
// facet from a source view into its partner view, fitted to the facet's PIXELS instead of to its
// corners alone. A planar group's homography between two views (planar_groups.h) is a
// least-squares fit to its corners, so the corners' noise (0.5 px on the synthetic scenes, about
// as much on hand-clicked photographs) stays in it: the two sources of a request then put the
// same brick a pixel apart in the novel view and the blend doubles every edge of the texture.
// The pixels of a textured facet pin its homography down far better (measured on the 5-view
// house with 0.5 px corner noise, against the true planes: a roof 0.54 -> 0.02 px, a garage front
// 0.62 -> 0.07 px at the median pixel).
//
// Method: Gauss-Newton on the eight parameters of H (forward additive, coordinates of the facet
// normalized), both images smoothed by a Gaussian (the basin of convergence is a few pixels, the
// corners' fit starts well inside it); per iteration the photometric gain and offset between the
// views (exposure) are refitted, and a Tukey weight on each pixel's residual (scale from the
// median absolute residual) drops pixels that the partner does not show on this plane (another
// surface in front of it there). The corners' positions stay in the cost as a prior (weight 1 /
// sigma^2 of the pair's noise), so a direction the texture does not constrain - the
// horizontal shift of horizontal stripes, anything on a blank wall - keeps the corners' fit.
// The pixels used are those of the group's triangles at least `inset_px` inside its outline (the
// outline itself is where another surface begins).
//
// The result is kept only when it is consistent with the corners - their RMS distance to where the
// partner sees them within max(min_px, sigmas x sigma), none beyond twice that - and at least
// `min_inliers` of the pixels are within the robust bound. Otherwise the group keeps its corners'
// fit.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/mesh/photo_consistency.h"
#include "core/mesh/planar_groups.h"
#include "core/mesh/tessellation.h"

namespace sv::mesh {

struct GroupAlignmentOptions {
  double blur_sigma_px = 1.0;  // Gaussian smoothing of both images.
  double inset_px = 3.0;       // Pixels this close to the group's outline are not used.
  int max_samples = 500;       // Per group (a regular subsampling of its pixels).
  int min_samples = 200;       // Fewer: the group keeps its corners' fit.
  int max_iterations = 10;
  double converged_px = 0.01;  // Stop when no corner moves by more than this in an iteration.
  double min_inliers = 0.5;    // Share of the pixels within the Tukey bound at the end.
  // Acceptance: the corners' RMS distance to their matches in the partner within
  // max(min_px, sigmas * sigma), none beyond twice that.
  double sigmas = 4.0;
  double min_px = 1.5;
};

// Smoothed images for the alignment (CV_32F), computed once per view.
struct AlignmentImage {
  cv::Mat grey;    // Smoothed grey levels.
  cv::Mat dx, dy;  // Their central differences.
};
AlignmentImage MakeAlignmentImage(const cv::Mat& grey_u8, double blur_sigma_px);

struct AlignmentResult {
  Eigen::Matrix3d w_from_v = Eigen::Matrix3d::Identity();
  int samples = 0;
  int iterations = 0;
  double inlier_fraction = 0.0;
  double residual_grey = 0.0;  // Robust scale of the final residuals.
  double corner_rms_px = 0.0;  // Of the corners against their matches in w.
};

// Aligns the pixels `samples_v` (integer pixel positions of view v) of one plane from v into w,
// starting at w_from_v_start; `corners_v`/`corners_w` are the prior (matched corners, noise
// `corner_sigma_px`). nullopt when it does not converge to a consistent answer (see above).
std::optional<AlignmentResult> AlignPlaneHomography(
    const AlignmentImage& v, const AlignmentImage& w, const std::vector<Eigen::Vector2i>& samples_v,
    const Eigen::Matrix3d& w_from_v_start, const std::vector<Eigen::Vector2d>& corners_v,
    const std::vector<Eigen::Vector2d>& corners_w, double corner_sigma_px,
    const GroupAlignmentOptions& options = {});

// Aligns every group of `groups` into its partner (groups->partner, an index into `partners`)
// and stores the accepted homographies in groups->w_from_v. Returns how many were accepted.
int AlignPlanarGroups(const ViewTessellation& tess, const AlignmentImage& v,
                      const std::vector<ConsistencyPartner>& partners,
                      const std::vector<AlignmentImage>& partner_images, PlanarGroups* groups,
                      const GroupAlignmentOptions& options = {});

}  // namespace sv::mesh
