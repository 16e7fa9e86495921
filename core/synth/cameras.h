// Camera paths and novel-camera helpers for synthetic scenes: an arc of source cameras around the
// world, and the typical novel viewpoints the paper's transfer must handle (interpolated between
// two views, extrapolated, behind a source, sideways with the epipole at infinity, forward with the
// epipole at the principal point; sections 4 and 6).
#pragma once

#include <string>
#include <vector>

#include "core/synth/camera.h"
#include "core/synth/world.h"

namespace sv::synth {

inline constexpr int kDefaultWidth = 768;
inline constexpr int kDefaultHeight = 576;
inline constexpr double kDefaultFocalPx = 700.0;

// Cameras on a horizontal circle around `look_at` (the world's look_at when unset), at a fixed
// height, all looking at it. Azimuth 0 is straight in front (towards -y of the target); positive
// azimuth moves the camera towards +x. Views are spread evenly over `span_deg` centred on
// `centre_azimuth_deg` (one view: at the centre).
struct ArcPath {
  double radius_m = 22.0;  // Horizontal distance from the target.
  double height_m = 7.5;   // Camera height above the ground (world z).
  double centre_azimuth_deg = 0.0;
  double span_deg = 50.0;
  int num_views = 3;
  int width = kDefaultWidth;
  int height = kDefaultHeight;
  double focal_px = kDefaultFocalPx;
};

// The camera of `path` at `azimuth_deg`, aimed at `target`.
PinholeCamera ArcCamera(const ArcPath& path, const Eigen::Vector3d& target, double azimuth_deg);
// The `path.num_views` cameras of the arc, in azimuth order.
std::vector<PinholeCamera> ArcCameras(const ArcPath& path, const Eigen::Vector3d& target);
// The `path.num_views` cameras of a pan: all at the centre of the arc's middle camera, aimed at
// `target` turned about the vertical through the eye by (t - 0.5) * pan_deg, t = 0..1 (pure
// rotation: no parallax between any two views).
std::vector<PinholeCamera> PanCameras(const ArcPath& path, const Eigen::Vector3d& target,
                                      double pan_deg);
// Cameras at `eyes` all looking at `target` (an arbitrary path).
std::vector<PinholeCamera> LookAtCameras(const std::vector<Eigen::Vector3d>& eyes,
                                         const Eigen::Vector3d& target, double focal_px, int width,
                                         int height);

// Interpolates the centre linearly and the rotation by slerp (and K linearly); alpha = 0 gives
// `a`, 1 gives `b`, outside [0, 1] extrapolates along the same line. Size from `a`.
PinholeCamera InterpolateCameras(const PinholeCamera& a, const PinholeCamera& b, double alpha);
// The same camera moved by `delta_in_camera` (x right, y down, z forward, metres), same rotation:
// (d, 0, 0) is a sideways move (epipole at infinity in both images), (0, 0, d) forward and
// (0, 0, -d) backward (epipole at the principal point).
PinholeCamera MoveCamera(const PinholeCamera& camera, const Eigen::Vector3d& delta_in_camera);

struct NamedCamera {
  std::string name;
  PinholeCamera camera;
};

// The standard novel viewpoints for source cameras `views` (at least two): "between_0_1"
// (halfway between views 0 and 1), "extrapolated" (half a view spacing beyond the last view),
// "behind_0" (6 m back from view 0), "sideways_M" (3 m to the right of the middle view M) and
// "forward_M" (5 m towards the scene from the middle view).
std::vector<NamedCamera> DefaultNovelCameras(const std::vector<PinholeCamera>& views);

// Epipole of camera `other`'s centre in `camera`'s image (homogeneous; last coordinate 0 when it
// is at infinity).
Eigen::Vector3d Epipole(const PinholeCamera& camera, const PinholeCamera& other);

}  // namespace sv::synth
