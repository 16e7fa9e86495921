// Photo-consistency of a source view's triangles with the other source views (goes beyond the
// paper, section 4 stage 3 "only the object is polygonizable"): a triangle of the tessellation is
// rendered right only when it is the image of a planar piece of the scene. A triangle whose
// corners lie on two surfaces (a roof corner and a ground point, a box corner and the wall behind
// it) spans a depth discontinuity, and its eq. (2) homography warps its interior wrongly into
// every other view. So each triangle is warped, with the homography of its own plane (three
// corners plus the epipole pair), into every other source view that sees its three corners, and
// its grey levels are compared there: consistency = exp(-(d / tau)^2) with d the mean absolute
// difference after removing each side's mean (exposure offsets between photographs), best over
// the partner views. The renderer's source choice multiplies its quality by this weight, so
// where another source has a consistent triangle it wins; an inconsistent one still fills pixels
// nothing else covers. Computed once per mesh (scene load), about a microsecond per sample.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/mesh/tessellation.h"

namespace sv::mesh {

struct ConsistencyPartner {
  cv::Mat grey;  // CV_8U image of the partner view w.
  // x_w ~ ... : F_w_from_v (x_w^T F x_v = 0), and each tessellation vertex's position in w
  // (nullopt where w does not see the point, or for crossing vertices).
  Eigen::Matrix3d F_w_from_v = Eigen::Matrix3d::Zero();
  std::vector<std::optional<Eigen::Vector2d>> x_in_w;
};

struct ConsistencyOptions {
  double tau_grey = 10.0;      // Grey levels: d = tau gives weight exp(-1).
  int max_samples = 256;       // Per triangle (a barycentric grid).
  int min_samples = 12;        // Fewer inside both images: the triangle is not scored.
  double floor_weight = 0.05;  // Weight of a fully inconsistent triangle (still fills gaps).
};

struct TriangleConsistency {
  std::vector<float> weight;  // Per triangle, in [floor_weight, 1]; 1 when not scored.
  int scored = 0;             // Triangles compared in at least one partner view.
  int inconsistent = 0;       // Scored triangles with weight below 0.5.
};

// `grey_v`: the source view's image (CV_8U).
TriangleConsistency ScoreTriangleConsistency(const ViewTessellation& tess, const cv::Mat& grey_v,
                                             const std::vector<ConsistencyPartner>& partners,
                                             const ConsistencyOptions& options = {});

}  // namespace sv::mesh
