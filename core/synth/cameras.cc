#include "core/synth/cameras.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sv::synth {

using Eigen::Vector3d;

PinholeCamera ArcCamera(const ArcPath& path, const Vector3d& target, double azimuth_deg) {
  const double a = azimuth_deg * std::numbers::pi / 180.0;
  const Vector3d eye(target.x() + path.radius_m * std::sin(a),
                     target.y() - path.radius_m * std::cos(a), path.height_m);
  return LookAt(eye, target, Vector3d::UnitZ(), path.focal_px, path.width, path.height);
}

std::vector<PinholeCamera> ArcCameras(const ArcPath& path, const Vector3d& target) {
  std::vector<PinholeCamera> cams;
  for (int i = 0; i < path.num_views; ++i) {
    const double t = path.num_views == 1 ? 0.5 : static_cast<double>(i) / (path.num_views - 1);
    cams.push_back(ArcCamera(path, target, path.centre_azimuth_deg + (t - 0.5) * path.span_deg));
  }
  return cams;
}

std::vector<PinholeCamera> PanCameras(const ArcPath& path, const Vector3d& target, double pan_deg) {
  const PinholeCamera middle = ArcCamera(path, target, path.centre_azimuth_deg);
  const Vector3d eye = middle.Center();
  std::vector<PinholeCamera> cams;
  for (int i = 0; i < path.num_views; ++i) {
    const double t = path.num_views == 1 ? 0.5 : static_cast<double>(i) / (path.num_views - 1);
    const double a = (t - 0.5) * pan_deg * M_PI / 180.0;
    const Vector3d d = target - eye;
    const Vector3d turned(std::cos(a) * d.x() - std::sin(a) * d.y(),
                          std::sin(a) * d.x() + std::cos(a) * d.y(), d.z());
    cams.push_back(
        LookAt(eye, eye + turned, Vector3d::UnitZ(), path.focal_px, path.width, path.height));
  }
  return cams;
}

std::vector<PinholeCamera> LookAtCameras(const std::vector<Vector3d>& eyes, const Vector3d& target,
                                         double focal_px, int width, int height) {
  std::vector<PinholeCamera> cams;
  for (const Vector3d& eye : eyes)
    cams.push_back(LookAt(eye, target, Vector3d::UnitZ(), focal_px, width, height));
  return cams;
}

PinholeCamera InterpolateCameras(const PinholeCamera& a, const PinholeCamera& b, double alpha) {
  PinholeCamera c = a;
  const Eigen::Quaterniond qa(a.R), qb(b.R);
  // Slerp only interpolates; for extrapolation apply the relative rotation's angle scaled.
  const Eigen::AngleAxisd rel(qb * qa.inverse());
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(alpha * rel.angle(), rel.axis()).toRotationMatrix() * a.R;
  const Vector3d centre = (1.0 - alpha) * a.Center() + alpha * b.Center();
  c.K = (1.0 - alpha) * a.K + alpha * b.K;
  c.R = R;
  c.t = -R * centre;
  return c;
}

PinholeCamera MoveCamera(const PinholeCamera& camera, const Vector3d& delta_in_camera) {
  PinholeCamera c = camera;
  const Vector3d centre = camera.Center() + camera.R.transpose() * delta_in_camera;
  c.t = -c.R * centre;
  return c;
}

std::vector<NamedCamera> DefaultNovelCameras(const std::vector<PinholeCamera>& views) {
  if (views.size() < 2)
    throw std::invalid_argument("DefaultNovelCameras: needs at least two source views");
  const size_t n = views.size(), mid = n / 2;
  std::vector<NamedCamera> out;
  out.push_back({"between_0_1", InterpolateCameras(views[0], views[1], 0.5)});
  out.push_back({"extrapolated", InterpolateCameras(views[n - 2], views[n - 1], 1.5)});
  out.push_back({"behind_0", MoveCamera(views[0], Vector3d(0, 0, -6.0))});
  out.push_back({"sideways_" + std::to_string(mid), MoveCamera(views[mid], Vector3d(3.0, 0, 0))});
  out.push_back({"forward_" + std::to_string(mid), MoveCamera(views[mid], Vector3d(0, 0, 5.0))});
  return out;
}

Vector3d Epipole(const PinholeCamera& camera, const PinholeCamera& other) {
  return camera.P() * other.Center().homogeneous();
}

}  // namespace sv::synth
