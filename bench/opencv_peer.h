// The CPU peer a user could pick instead of the GL fill: OpenCV piecewise-affine warping, one
// cv::warpAffine per triangle's bounding box of the novel view, pasted through a mask of the
// triangle (8-connected, 4 fractional bits), in the plan's painter's order, no anti-aliasing.
// Used by bench/render_bench.cc (draw against draw, same plan) and bench/speed_vs_error.cc
// (whole request against whole request).
#pragma once

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/plan/render_plan.h"

namespace sv::bench {

// Warps `tex` (the source image of `source`) into `out` (CV_8UC3/4 like `tex`, the novel view;
// later triangles on top). Returns the triangles warped (absurd or off-frame ones skipped).
inline int PiecewiseAffineWarp(const SourcePlan& source, const cv::Mat& tex, cv::Mat& out) {
  const cv::Rect frame(0, 0, out.cols, out.rows);
  int warped = 0;
  for (const PlanTriangle& t : source.triangles) {
    cv::Point2f src[3], dst[3];
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (int k = 0; k < 3; ++k) {
      src[k] = cv::Point2f(float(t.src[size_t(k)].x()), float(t.src[size_t(k)].y()));
      dst[k] = cv::Point2f(float(t.dst[size_t(k)].x()), float(t.dst[size_t(k)].y()));
      x0 = std::min(x0, dst[k].x), y0 = std::min(y0, dst[k].y);
      x1 = std::max(x1, dst[k].x), y1 = std::max(y1, dst[k].y);
    }
    if (!(x1 - x0 < 1e5f && y1 - y0 < 1e5f)) continue;  // Not finite or absurd.
    const cv::Rect box(cv::Point(int(std::floor(x0)), int(std::floor(y0))),
                       cv::Point(int(std::ceil(x1)) + 1, int(std::ceil(y1)) + 1));
    const cv::Rect roi = box & frame;
    if (roi.area() == 0) continue;
    cv::Point poly[3];
    for (int k = 0; k < 3; ++k) {
      dst[k] -= cv::Point2f(float(roi.x), float(roi.y));
      poly[k] = cv::Point(int(std::lround(dst[k].x * 16)), int(std::lround(dst[k].y * 16)));
    }
    const cv::Mat A = cv::getAffineTransform(src, dst);
    cv::Mat patch;
    cv::warpAffine(tex, patch, A, roi.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                   cv::Scalar::all(0));
    cv::Mat mask(roi.size(), CV_8U, cv::Scalar(0));
    cv::fillConvexPoly(mask, poly, 3, cv::Scalar(255), cv::LINE_8, 4);
    patch.copyTo(out(roi), mask);
    ++warped;
  }
  return warped;
}

}  // namespace sv::bench
