// A view specification (view_spec.h) turned into an ordinary seeds document (core/transfer/
// seeds.h), which the pipeline then renders unchanged, plus a validity report:
//
//  * between, direct: x = (1 - t) x_i + t x_j for the points both views see (inliers of the
//    pair); blend: x = sum_v w_v x_v for the points every weighted view sees. Exact for parallel
//    cameras only; otherwise shapes bend (the paper's fly-by, its Figs. 12-13).
//  * between, rectified (Seitz & Dyer 1996, "View morphing", the paper's ref. [14] and Fig. 11):
//    both views prewarped to parallel views (the rectifying rotations of the self-calibrated
//    cameras about their centres, one common intrinsic matrix: Fusiello & Irsara's
//    quasi-Euclidean rectification from F), the rectified positions interpolated, which is
//    exactly the image of a camera on the baseline at (1 - t) C_i + t C_j, and postwarped by the
//    rotation interpolated between the two views' (and their focal lengths). At t = 0 the postwarp
//    is view i's prewarp inverted, so the seeds are view i's points. Refused (GeometryError) where
//    the pair cannot be rectified: an epipole inside an image, a mirrored rectification, rows that
//    the self-calibration does not align.
//  * camera, orbit: a pinhole camera in the self-calibration's metric frame (self_calibration.h);
//    its projection of the reconstructed points in front of it and inside the frame plus a margin
//    (at least six, not coplanar) are the seeds.
//
// Sources: unless the request names them, the few views nearest the requested view that cover it:
// the pair itself (between), the weighted views by weight (blend), or the calibrated views
// nearest by centre distance and viewing direction, added until the points two of them see cover
// the view (camera, orbit). The report says which and why, and the residual of one projective
// camera fitted to the seeds (0 for a physically valid view, up to the data's noise).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "core/geometry/homogeneous.h"
#include "core/scene/scene.h"
#include "core/transfer/scene_geometry.h"
#include "core/views/self_calibration.h"
#include "core/views/view_spec.h"

namespace sv::views {

// Camera seeds: inside the frame plus this fraction of its size on each side.
inline constexpr double kCameraSeedMargin = 0.25;
// Interpolated seeds: a seeds document accepts points up to one image size outside
// (kSeedOutsideFactor); these stay within half of that.
inline constexpr double kInterpolatedSeedMargin = 0.5;
inline constexpr int kMaxAutoSources = 3;

struct ViewContext {
  const Scene& scene;
  const SceneGeometry& geometry;
  const CalibrationCache& calibrations;
};

// One projective camera fitted to 3-D points and their seed positions (DLT, then the geometric
// error minimized): how far the seeds are from being one camera's view.
struct OneCameraFit {
  bool ok = false;  // at least 6 points, not degenerate
  int points = 0;
  double rms_px = 0.0;
  double max_px = 0.0;
  Matrix34d P = Matrix34d::Zero();
};
OneCameraFit FitOneCamera(const std::vector<Eigen::Vector4d>& X,
                          const std::vector<Eigen::Vector2d>& x);

struct ViewSeeds {
  // {"width", "height", "seeds": [{"id", "x", "y"}], "sources"[, "method"]}
  nlohmann::json document;
  // {"form", "method"?, "seeds", "sources", "sources_reason", "one_camera": {"rms_px", "max_px",
  //  "points"}, "physically_valid", "warnings", "camera"?, "rectification"?, "calibration"?}
  nlohmann::json report;
  int width = 0;
  int height = 0;
  std::vector<int> sources;
  // The novel camera (camera and orbit forms, and rectified views: the virtual camera), in the
  // calibration's frame and pixels of the requested size.
  std::optional<MetricCamera> camera;
  std::shared_ptr<const SelfCalibration> calibration;
};

// Throws InputError / GeometryError (field "view..." or "sources") for what cannot be made: a
// calibration that failed, a pair that cannot be rectified, fewer than six seeds.
ViewSeeds SeedsForView(const ViewContext& context, const ViewRequest& request);

// The novel camera of a camera or orbit spec in `calibration`'s frame, for a width x height image.
MetricCamera NovelCamera(const Scene& scene, const SelfCalibration& calibration,
                         const ViewSpec& spec, int width, int height);

// Seeds from a camera of `calibration`'s frame (camera and orbit forms, and the poses a movie
// interpolates); `form` names the request's form in the report.
ViewSeeds SeedsFromCamera(const ViewContext& context,
                          std::shared_ptr<const SelfCalibration> calibration,
                          const MetricCamera& camera,
                          const std::optional<std::vector<int>>& sources,
                          const std::optional<std::string>& transfer_method,
                          const std::string& form);

// The calibration a request uses: among its sources when it names them, else every view.
// GeometryError (field "view") when it failed.
std::shared_ptr<const SelfCalibration> RequestCalibration(const ViewContext& context,
                                                          const ViewRequest& request);

}  // namespace sv::views
