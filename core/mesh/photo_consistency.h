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
//
// Plane selection: a triangle spanning a discontinuity shows, for most of its pixels, one of the
// surfaces its corners lie on (the ground, between a ground corner and a roof corner), and that
// surface is the plane of a neighbouring triangle. So a triangle whose own plane is clearly
// inconsistent (below `replan_below`) is scored again under the plane of every triangle that
// shares a corner with it, and takes the best one when that is clearly consistent (at least
// `replan_min`): the plan then draws it with that plane (TriangleConsistency::plane), its pixels
// land where that surface puts them (its corners on that plane stay where they are, the others
// move to where the plane's homography takes them), and it is not culled for the turn of a virtual
// plane. Both bounds are strict on purpose: with 0.5 px corner noise a planar triangle's own score
// drops and a wrong neighbour plane can score 0.8 on weak texture (measured: looser bounds, 0.5 /
// 0.8, cost the 0.5 px synthetic render 7 dB); on Merton no triangle meets them (real images rarely
// reach 0.95), so it renders as before.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/mesh/tessellation.h"

namespace sv::mesh {

struct ConsistencyPartner {
  int view = -1;  // The partner view w (scene index).
  cv::Mat grey;   // CV_8U image of the partner view w.
  // x_w ~ ... : F_w_from_v (x_w^T F x_v = 0), and each tessellation vertex's position in w
  // where it is the image of the same scene point (nullopt where w does not see it, where the
  // pair geometry calls the correspondence an outlier - a T-junction's peer is not the same point -
  // and for crossing vertices). A vertex with a position in some partner is "placeable": the
  // transfer can put it in the novel view.
  Eigen::Matrix3d F_w_from_v = Eigen::Matrix3d::Zero();
  std::vector<std::optional<Eigen::Vector2d>> x_in_w;
  double sigma_px = 1.0;  // Corner noise of the pair (its residual sigma).
};

struct ConsistencyOptions {
  double tau_grey = 10.0;      // Grey levels: d = tau gives weight exp(-1).
  int max_samples = 256;       // Per triangle (a barycentric grid).
  int min_samples = 12;        // Fewer inside both images: the triangle is not scored.
  double floor_weight = 0.05;  // Weight of a fully inconsistent triangle (still fills gaps).
  bool select_planes = true;
  double replan_below = 0.3;  // Own consistency below which neighbours' planes are tried ...
  double replan_min = 0.95;   // ... and the best one is taken when it reaches this.
  // A triangle with a corner the transfer cannot place takes the best plane through placeable
  // vertices around it that reaches this (else it stays undrawable).
  double place_min = 0.5;
  // Grey-level standard deviation (over the triangle's samples) below which a triangle is flat
  // (sky, a blank wall): a comparison says nothing about its plane (any plane matches a flat
  // patch where the partner is flat too, and where the partner shows texture the patch is
  // occluded there, not wrong), so it is not scored (weight 1) and plane selection leaves it
  // alone. Measured on synthetic scenes not used for the reported figures (house, 5 views, 1 px
  // noise; house-occluded, 4 views, 0.25 px): +0.3 and +0.5 dB.
  double min_texture_grey = 2.0;
  // A corner of a replanned triangle lies on the chosen plane when that plane's homography takes
  // it to its match in the partner within max(on_plane_min_px, on_plane_sigmas * sigma_px).
  double on_plane_sigmas = 4.0;
  double on_plane_min_px = 1.5;
};

struct TriangleConsistency {
  std::vector<float> weight;  // Per triangle, in [floor_weight, 1]; 1 when not scored.
  // Per triangle: the three placeable tessellation vertices whose plane (with the epipoles) it
  // is drawn with; its own corners unless plane selection chose another plane: a neighbour
  // triangle's, or - for a triangle with a corner the transfer cannot place (a T-junction, a point
  // only this view shows) - the plane through its placeable corners and a placeable neighbour of
  // the others. Empty = every triangle its own.
  std::vector<std::array<int, 3>> plane;
  // Per triangle, bit k: corner k is off that plane (or not placeable) and is placed by its
  // homography; the other corners keep their own novel positions (shared with the neighbours: no
  // cracks). 0 for a triangle drawn with its own plane.
  std::vector<std::uint8_t> moved_corners;
  int scored = 0;        // Triangles compared in at least one partner view.
  int inconsistent = 0;  // Scored triangles with weight below 0.5 (after plane selection).
  int replanned = 0;     // Triangles drawn with another plane than their own corners'.
  int placed = 0;        // ... of which had a corner the transfer cannot place.
  int flat = 0;          // Not scored (ConsistencyOptions::min_texture_grey).
};

// `grey_v`: the source view's image (CV_8U).
TriangleConsistency ScoreTriangleConsistency(const ViewTessellation& tess, const cv::Mat& grey_v,
                                             const std::vector<ConsistencyPartner>& partners,
                                             const ConsistencyOptions& options = {});

}  // namespace sv::mesh
