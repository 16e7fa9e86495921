// Points in square cells of an image, for the radius queries of corner detection, matching and
// edge snapping (a module-internal helper of core/photos).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace sv::photos {

// Points in square cells, for radius queries.
class PointGrid {
 public:
  PointGrid(double cell, int width, int height)
      : cell_(cell),
        nx_(std::max(1, int(width / cell) + 2)),
        ny_(std::max(1, int(height / cell) + 2)),
        cells_(size_t(nx_) * size_t(ny_)) {}
  void Add(const Eigen::Vector2d& p, int index) { cells_[Cell(p)].push_back(index); }
  template <class Fn>
  void ForNear(const Eigen::Vector2d& p, double r, const Fn& fn) const {
    const int x0 = Clamp(int(std::floor((p.x() - r) / cell_)) + 1, nx_);
    const int x1 = Clamp(int(std::floor((p.x() + r) / cell_)) + 1, nx_);
    const int y0 = Clamp(int(std::floor((p.y() - r) / cell_)) + 1, ny_);
    const int y1 = Clamp(int(std::floor((p.y() + r) / cell_)) + 1, ny_);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int i : cells_[size_t(y) * size_t(nx_) + size_t(x)])
          fn(i);
  }

 private:
  static int Clamp(int v, int n) { return std::clamp(v, 0, n - 1); }
  size_t Cell(const Eigen::Vector2d& p) const {
    return size_t(Clamp(int(std::floor(p.y() / cell_)) + 1, ny_)) * size_t(nx_) +
           size_t(Clamp(int(std::floor(p.x() / cell_)) + 1, nx_));
  }
  double cell_;
  int nx_, ny_;
  std::vector<std::vector<int>> cells_;
};

}  // namespace sv::photos
