#include "core/render/hole_fill.h"

#include <algorithm>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace sv::render {

int FillHoles(cv::Mat& bgra, const cv::Mat& depth, const HoleFillOptions& options) {
  if (bgra.type() != CV_8UC4) throw std::invalid_argument("FillHoles: image is not CV_8UC4");
  if (!depth.empty() && (depth.type() != CV_32F || depth.size() != bgra.size()))
    throw std::invalid_argument("FillHoles: depth is not CV_32F of the image's size");
  const int w = bgra.cols, h = bgra.rows;
  // The region the render claims: the convex hull of its covered pixels.
  std::vector<cv::Point> covered;
  for (int y = 0; y < h; ++y) {
    const cv::Vec4b* p = bgra.ptr<cv::Vec4b>(y);
    int first = -1, last = -1;
    for (int x = 0; x < w; ++x)
      if (p[x][3] > 0) {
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
  cv::Mat inside = cv::Mat::zeros(h, w, CV_8U);
  cv::fillConvexPoly(inside, hull, 1);
  // Nearest fully covered pixel in each of the four directions (-1: none within max_gap).
  const auto solid = [&](int x, int y) { return bgra.at<cv::Vec4b>(y, x)[3] == 255; };
  const int max_gap = std::max(1, options.max_gap_px);
  cv::Mat left(h, w, CV_32S), right(h, w, CV_32S), up(h, w, CV_32S), down(h, w, CV_32S);
  for (int y = 0; y < h; ++y) {
    int last = -1;
    for (int x = 0; x < w; ++x) {
      left.at<int>(y, x) = last >= 0 && x - last <= max_gap ? last : -1;
      if (solid(x, y)) last = x;
    }
    last = -1;
    for (int x = w - 1; x >= 0; --x) {
      right.at<int>(y, x) = last >= 0 && last - x <= max_gap ? last : -1;
      if (solid(x, y)) last = x;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -1;
    for (int y = 0; y < h; ++y) {
      up.at<int>(y, x) = last >= 0 && y - last <= max_gap ? last : -1;
      if (solid(x, y)) last = y;
    }
    last = -1;
    for (int y = h - 1; y >= 0; --y) {
      down.at<int>(y, x) = last >= 0 && last - y <= max_gap ? last : -1;
      if (solid(x, y)) last = y;
    }
  }
  // Decide every hole pixel from the image as drawn (fills do not feed later fills).
  const cv::Mat drawn = bgra.clone();
  int filled = 0;
  for (int y = 0; y < h; ++y) {
    cv::Vec4b* out = bgra.ptr<cv::Vec4b>(y);
    const uchar* in = inside.ptr<uchar>(y);
    for (int x = 0; x < w; ++x) {
      const int a = out[x][3];
      if (a == 255 || !in[x]) continue;
      const cv::Point candidates[4] = {{left.at<int>(y, x), y},
                                       {right.at<int>(y, x), y},
                                       {x, up.at<int>(y, x)},
                                       {x, down.at<int>(y, x)}};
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
      const cv::Vec4b f = drawn.at<cv::Vec4b>(candidates[best]);
      for (int c = 0; c < 3; ++c)
        out[x][c] = uchar((out[x][c] * a + f[c] * (255 - a) + 127) / 255);
      out[x][3] = 255;
      ++filled;
    }
  }
  return filled;
}

}  // namespace sv::render
