// Self-calibration of a scene's uncalibrated views: a focal length per view and a metric
// (Euclidean up to scale) reconstruction of the cameras and points, assuming the principal point
// at the image centre, square pixels and no skew. It is what the paper's section 7 names as the
// missing piece for "a view at a specific location and viewing direction": "Minimally, the
// camera's projection center and focus length should be recovered ... without pre-calibrating
// the camera" (its ref. [8]).
//
// Method (no single closed form is trusted: Bougnoux's is degenerate when the optical axes meet,
// which photographs taken around a building nearly do): for each focal length of a search (a log
// grid of 0.5 - 3 x the image's larger side, COLMAP's default prior 1.2 x, and Bougnoux's two-view
// values of the seed pair, Bougnoux 1998), the essential matrix of the seed pair (the pair with
// the most inliers), its pose with the cheirality test, triangulation, every other view added by
// PnP, and a short metric bundle adjustment that refines the focal lengths too (metric_bundle.h).
// The candidate with the lowest truncated reprojection cost wins and is refined fully (Huber loss,
// then outliers dropped and a plain least-squares pass). One focal length per camera model is
// fitted first (views of the same image size share it); with three or more views, one per view is
// kept when it lowers the cost by more than its extra parameters explain (BIC).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/scene/scene.h"
#include "core/transfer/scene_geometry.h"
#include "core/views/metric_bundle.h"

namespace sv::views {

enum class FocalModel { kAuto, kShared, kPerView };
const char* FocalModelName(FocalModel m);

struct SelfCalibrationOptions {
  std::vector<int> views;  // The views to calibrate (at least 2); empty: every view.
  FocalModel focal = FocalModel::kAuto;
  double min_focal_factor = 0.5;  // Search range, in units of the image's larger side.
  double max_focal_factor = 3.0;
  int grid = 12;                // Log-spaced focal lengths in the range (plus 1.2 and Bougnoux's).
  double huber_px = 2.0;        // Robust loss of the bundle adjustment.
  double min_outlier_px = 3.0;  // Observations beyond max(this, 5 robust sigma) are dropped.
  double truncation_px = 10.0;  // Residual cap of the candidates' comparison.
  // A scene with more observations than this calibrates on a subset of its tracks: for every
  // view its min_tracks_per_view longest tracks, then the longest others up to the budget. The
  // focal search and the bundle adjustments cost in proportion to the observations (about 1 ms
  // each: a 50-view scene of 10,000 points took 6 minutes), and a few hundred points per view
  // determine the cameras as well as all of them. -1: no limit.
  int max_observations = 12000;
  int min_tracks_per_view = 60;
};

struct CalibratedView {
  int view = -1;
  MetricCamera camera;  // Pixels of the view's own image (camera_from_world of the scene frame).
  double rms_px = 0.0;  // Reprojection RMS of its inlier observations.
  int observations = 0;
  // Standard deviation of the focal length (px) for the observed noise (at least 0.5 px).
  double focal_sigma_px = 0.0;
};

struct SelfCalibration {
  bool ok = false;
  std::string reason;  // Why not ok.
  std::vector<int> views;
  std::vector<CalibratedView> cameras;        // One per entry of `views`, same order.
  std::map<PointId, Eigen::Vector3d> points;  // Inlier points seen in >= 2 calibrated views.
  double rms_px = 0.0;                        // Over every inlier observation.
  int observations = 0;
  int outliers = 0;                              // Observations dropped.
  FocalModel focal_model = FocalModel::kShared;  // What was kept (shared or per-view).
  double start_focal_factor = 0.0;               // The winning candidate of the search.
  std::vector<std::string> warnings;
  double compute_ms = 0.0;
  // The scene frame for placing cameras: target = per-coordinate median of the points, up =
  // mean of the cameras' up (-y) axes, unit = median camera-to-target distance.
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double unit = 1.0;

  const CalibratedView* Find(int view) const;
};

// Never throws for degenerate input: ok == false with the reason (fewer than two views with a
// non-degenerate fundamental matrix, no pose passing the cheirality test, ...). InputError for
// views that are not views of the scene.
SelfCalibration SelfCalibrate(const Scene& scene, const SceneGeometry& geometry,
                              const SelfCalibrationOptions& options = {});

// {"ok", "reason"?, "views": [{"view", "focal_px", "rms_px", "observations", "center"}],
//  "rms_px", "observations", "outliers", "points", "focal_model", "warnings", "compute_ms"}.
nlohmann::json SelfCalibrationToJson(const SelfCalibration& calibration);

// Bougnoux's closed form (Bougnoux 1998; x_b^T F x_a = 0, principal points p_a, p_b in pixels):
// the two focal lengths, or nullopt for either whose square comes out non-positive.
struct BougnouxFocals {
  std::optional<double> a;
  std::optional<double> b;
};
BougnouxFocals BougnouxFocalLengths(const Eigen::Matrix3d& F_b_from_a,
                                    const Eigen::Vector2d& principal_a,
                                    const Eigen::Vector2d& principal_b);

// Self-calibrations by set of views, computed once each (the first caller computes, the others
// wait) and kept for the scene's lifetime: requests that name their sources calibrate among those
// only ("model only what the view needs").
class CalibrationCache {
 public:
  explicit CalibrationCache(SelfCalibrationOptions options = {}) : options_(std::move(options)) {}
  // `views` empty: every view. `scene` and `geometry` must be the same on every call.
  std::shared_ptr<const SelfCalibration> Get(const Scene& scene, const SceneGeometry& geometry,
                                             std::vector<int> views) const;

 private:
  SelfCalibrationOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<std::vector<int>, std::shared_ptr<const SelfCalibration>> cache_;
};

}  // namespace sv::views
