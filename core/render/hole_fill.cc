#include "core/render/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace sv::render {

// The work is proportional to the hole pixels, not to the image: the row and column searches run
// only where there are holes, and the per-hole results live in arrays of the hole count. Full-size
// per-pixel maps (four int images) cost more in page faults on first touch than the search
// itself (about 5 us per 4 KiB page on the development VM: 50 ms at 768x576 for a render without
// holes); the alpha planes are kept per thread and reused.
int FillHoles(cv::Mat& bgra, const cv::Mat& depth, const HoleFillOptions& options) {
  if (bgra.type() != CV_8UC4) throw std::invalid_argument("FillHoles: image is not CV_8UC4");
  if (!depth.empty() && (depth.type() != CV_32F || depth.size() != bgra.size()))
    throw std::invalid_argument("FillHoles: depth is not CV_32F of the image's size");
  const int w = bgra.cols, h = bgra.rows;
  thread_local cv::Mat alpha, alpha_t;
  cv::extractChannel(bgra, alpha, 3);
  // The region the render claims: the convex hull of its covered pixels, as spans per row.
  std::vector<cv::Point> covered;
  for (int y = 0; y < h; ++y) {
    const uchar* a = alpha.ptr<uchar>(y);
    int first = -1, last = -1;
    for (int x = 0; x < w; ++x)
      if (a[x] > 0) {
        if (first < 0) first = x;
        last = x;
      }
    if (first >= 0) {
      covered.emplace_back(first, y);
      covered.emplace_back(last, y);
    }
  }
  if (covered.size() < 3) return 0;
  std::vector<cv::Point> hull;
  cv::convexHull(covered, hull);
  std::vector<int> lo(size_t(h), w), hi(size_t(h), -1);
  const auto span = [&](int y, double x0, double x1) {
    if (y < 0 || y >= h) return;
    lo[size_t(y)] = std::min(lo[size_t(y)], std::max(0, int(std::floor(std::min(x0, x1)))));
    hi[size_t(y)] = std::max(hi[size_t(y)], std::min(w - 1, int(std::ceil(std::max(x0, x1)))));
  };
  for (size_t i = 0; i < hull.size(); ++i) {
    const cv::Point a = hull[i], b = hull[(i + 1) % hull.size()];
    if (a.y == b.y) {
      span(a.y, a.x, b.x);
      continue;
    }
    for (int y = std::min(a.y, b.y); y <= std::max(a.y, b.y); ++y) {
      const double x = a.x + double(b.x - a.x) * double(y - a.y) / double(b.y - a.y);
      span(y, x, x);
    }
  }
  // Hole pixels (inside the hull, not fully covered) in row order.
  std::vector<cv::Point> holes;
  std::vector<int> row_start(size_t(h) + 1, 0);
  for (int y = 0; y < h; ++y) {
    row_start[size_t(y)] = int(holes.size());
    const uchar* a = alpha.ptr<uchar>(y);
    for (int x = lo[size_t(y)]; x <= hi[size_t(y)]; ++x)
      if (a[x] < 255) holes.emplace_back(x, y);
  }
  row_start[size_t(h)] = int(holes.size());
  const int n = int(holes.size());
  if (n == 0) return 0;
  // Nearest fully covered pixel in each of the four directions (-1: none within max_gap).
  const int max_gap = std::max(1, options.max_gap_px);
  const size_t count = static_cast<size_t>(n);
  std::vector<int> left(count), right(count), up(count), down(count);
  for (int y = 0; y < h; ++y) {
    const int k0 = row_start[size_t(y)], k1 = row_start[size_t(y) + 1];
    if (k0 == k1) continue;
    const uchar* a = alpha.ptr<uchar>(y);
    int last = -1;
    for (int x = 0, k = k0; k < k1; ++x) {
      if (holes[size_t(k)].x == x) left[size_t(k++)] = last >= 0 && x - last <= max_gap ? last : -1;
      if (a[x] == 255) last = x;
    }
    last = -1;
    for (int x = w - 1, k = k1 - 1; k >= k0; --x) {
      if (holes[size_t(k)].x == x)
        right[size_t(k--)] = last >= 0 && last - x <= max_gap ? last : -1;
      if (a[x] == 255) last = x;
    }
  }
  // Columns as rows of the transposed alpha (contiguous scans); the holes of each column, in
  // increasing y, by a counting sort of the row-ordered list.
  cv::transpose(alpha, alpha_t);
  std::vector<int> col_start(static_cast<size_t>(w) + 1, 0), by_col(count);
  for (const cv::Point& p : holes)
    ++col_start[size_t(p.x) + 1];
  for (int x = 0; x < w; ++x)
    col_start[size_t(x) + 1] += col_start[size_t(x)];
  {
    std::vector<int> next(col_start.begin(), col_start.end() - 1);
    for (int k = 0; k < n; ++k)
      by_col[size_t(next[size_t(holes[size_t(k)].x)]++)] = k;
  }
  for (int x = 0; x < w; ++x) {
    const int j0 = col_start[size_t(x)], j1 = col_start[size_t(x) + 1];
    if (j0 == j1) continue;
    const uchar* a = alpha_t.ptr<uchar>(x);
    int last = -1;
    for (int y = 0, j = j0; j < j1; ++y) {
      const int k = by_col[size_t(j)];
      if (holes[size_t(k)].y == y)
        up[size_t(k)] = last >= 0 && y - last <= max_gap ? last : -1, ++j;
      if (a[y] == 255) last = y;
    }
    last = -1;
    for (int y = h - 1, j = j1 - 1; j >= j0; --y) {
      const int k = by_col[size_t(j)];
      if (holes[size_t(k)].y == y)
        down[size_t(k)] = last >= 0 && last - y <= max_gap ? last : -1, --j;
      if (a[y] == 255) last = y;
    }
  }
  // Candidates are fully covered pixels, which the fill never changes: fills do not feed later
  // fills.
  int filled = 0;
  for (int k = 0; k < n; ++k) {
    const int x = holes[size_t(k)].x, y = holes[size_t(k)].y;
    const cv::Point candidates[4] = {
        {left[size_t(k)], y}, {right[size_t(k)], y}, {x, up[size_t(k)]}, {x, down[size_t(k)]}};
    const bool valid[4] = {candidates[0].x >= 0, candidates[1].x >= 0, candidates[2].y >= 0,
                           candidates[3].y >= 0};
    // A hole is enclosed along a row or a column; a pixel covered from one side only is the
    // outside of an edge, not a hole.
    if (!((valid[0] && valid[1]) || (valid[2] && valid[3]))) continue;
    int best = -1;
    double best_key = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < 4; ++c) {
      if (!valid[c]) continue;
      const cv::Point q = candidates[c];
      const double dist = std::abs(q.x - x) + std::abs(q.y - y);
      // Farther wins; between equals (or without depth) the nearer pixel.
      const double key = (depth.empty() ? 0.0 : double(depth.at<float>(q)) * 1e6) - dist;
      if (key > best_key) best_key = key, best = c;
    }
    cv::Vec4b& out = bgra.at<cv::Vec4b>(y, x);
    const int a = out[3];
    const cv::Vec4b f = bgra.at<cv::Vec4b>(candidates[best]);
    for (int c = 0; c < 3; ++c)
      out[c] = uchar((out[c] * a + f[c] * (255 - a) + 127) / 255);
    out[3] = 255;
    ++filled;
  }
  return filled;
}

}  // namespace sv::render
