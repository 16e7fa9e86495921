#include "core/matching/warped_window.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace sv::matching {

bool SampleBilinear(const cv::Mat& g, double x, double y, double* out) {
  if (!(x >= 0.0 && y >= 0.0 && x <= g.cols - 1 && y <= g.rows - 1)) return false;
  const int x0 = std::min(int(x), g.cols - 2), y0 = std::min(int(y), g.rows - 2);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = g.ptr<float>(y0);
  const float* r1 = g.ptr<float>(y0 + 1);
  *out =
      (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  return true;
}

Eigen::Matrix3d ImageNormalizer(const cv::Mat& g) {
  const double s = 1.0 / std::max(g.cols, g.rows);
  Eigen::Matrix3d N;
  N << s, 0, -0.5 * g.cols * s, 0, s, -0.5 * g.rows * s, 0, 0, 1;
  return N;
}

std::optional<WarpedWindow> MakeWarpedWindow(const cv::Mat& grey_a, const Eigen::Vector2d& x,
                                             const Eigen::Matrix3d& H, int r) {
  const Eigen::Vector3d qh = H * x.homogeneous();
  if (std::abs(qh.z()) < 1e-12) return std::nullopt;
  WarpedWindow w;
  w.centre = qh.hnormalized();
  const int side = 2 * r + 1;
  w.values.assign(size_t(side * side), 0.0);
  w.offsets.resize(w.values.size());
  double mean = 0.0;
  for (int dy = -r, k = 0; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx, ++k) {
      const Eigen::Vector2d p = x + Eigen::Vector2d(dx, dy);
      SampleBilinear(grey_a, p.x(), p.y(), &w.values[size_t(k)]);
      const Eigen::Vector3d q = H * p.homogeneous();
      if (std::abs(q.z()) < 1e-12) return std::nullopt;
      w.offsets[size_t(k)] = q.hnormalized() - w.centre;
      mean += w.values[size_t(k)];
    }
  mean /= double(w.values.size());
  for (double& v : w.values) {
    v -= mean;
    w.sum_squares += v * v;
  }
  return w;
}

std::optional<double> Correlate(const WarpedWindow& w, const cv::Mat& grey_b,
                                const Eigen::Vector2d& c, std::vector<double>* b) {
  b->resize(w.values.size());
  double mean = 0.0;
  for (size_t k = 0; k < w.values.size(); ++k) {
    const Eigen::Vector2d p = c + w.offsets[k];
    if (!SampleBilinear(grey_b, p.x(), p.y(), &(*b)[k])) return std::nullopt;
    mean += (*b)[k];
  }
  mean /= double(b->size());
  double var_b = 0.0, cross = 0.0;
  for (size_t k = 0; k < b->size(); ++k) {
    const double v = (*b)[k] - mean;
    var_b += v * v;
    cross += w.values[k] * v;
  }
  return var_b > 0.0 ? cross / std::sqrt(w.sum_squares * var_b) : -1.0;
}

}  // namespace sv::matching
