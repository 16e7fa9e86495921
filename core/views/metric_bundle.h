// Metric bundle adjustment of pinhole cameras with unknown focal lengths (principal point fixed at
// the image centre, square pixels, no skew: the self-calibration model of the paper's section 7,
// "minimally, the camera's projection center and focus length should be recovered";
// Hartley-Zisserman 18.1, 19.3): Levenberg-Marquardt over every camera's pose and focal length
// and every Euclidean point, points eliminated by the Schur complement, a Huber loss against the
// outliers of real correspondences. Camera 0's pose is held fixed; the remaining similarity gauge
// (the scale) is left to the damping and removed afterwards (distance of camera 1 from camera 0
// set to 1).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace sv::views {

// x_in_image = f (R X + t).xy / (R X + t).z + (cx, cy): R camera_from_world.
struct MetricCamera {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double focal_px = 1.0;
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  int width = 0;
  int height = 0;

  Eigen::Vector3d Center() const { return -R.transpose() * t; }
  Eigen::Vector3d InCamera(const Eigen::Vector3d& X_in_world) const { return R * X_in_world + t; }
  Eigen::Vector2d Project(const Eigen::Vector3d& X_in_world) const {
    const Eigen::Vector3d x = InCamera(X_in_world);
    return focal_px * x.head<2>() / x.z() + principal_point;
  }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << focal_px, 0, principal_point.x(), 0, focal_px, principal_point.y(), 0, 0, 1;
    return k;
  }
  Eigen::Matrix<double, 3, 4> P() const {
    Eigen::Matrix<double, 3, 4> Rt;
    Rt << R, t;
    return K() * Rt;
  }
};

struct MetricObservation {
  int camera = 0;
  int point = 0;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  // pixels
};

struct MetricBundleProblem {
  std::vector<MetricCamera> cameras;
  // Focal-length parameter of each camera: cameras with the same group share one focal length
  // (one camera model). Empty: one group per camera.
  std::vector<int> focal_group;
  bool refine_focal = true;
  std::vector<Eigen::Vector3d> points;
  std::vector<MetricObservation> observations;
};

struct MetricBundleOptions {
  int max_iterations = 100;
  double relative_cost_tolerance = 1e-14;  // stop when an accepted step gains less than this
  double huber_px = 0.0;        // Huber threshold on the residual norm (px); 0: plain least squares
  bool normalize_scale = true;  // |C_1 - C_0| = 1 afterwards (when there are two cameras)
};

struct MetricBundleResult {
  int iterations = 0;
  double initial_cost = 0.0;  // sum of rho(|r|^2) (px^2; squared norm without Huber)
  double final_cost = 0.0;
  bool converged = false;
  double rms_px = 0.0;  // over every observation, plain (not robust)
};

// Refines `problem` in place. Observations whose point is behind the camera contribute as they
// are (the caller removes them); points seen fewer than twice are not moved.
MetricBundleResult SolveMetricBundle(MetricBundleProblem& problem,
                                     const MetricBundleOptions& options = {});

// Standard deviation of each camera's focal length for residuals of `sigma_px` per axis, from the
// normal equations at the solution (points marginalized; infinite for a focal length held fixed or
// one the data do not determine).
std::vector<double> FocalStandardDeviations(const MetricBundleProblem& problem, double sigma_px);

// Residual (px) of one observation.
Eigen::Vector2d MetricResidual(const MetricBundleProblem& problem, const MetricObservation& o);

// Rotation matrix of the rotation vector w (Rodrigues).
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& w);

}  // namespace sv::views
