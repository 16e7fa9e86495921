#include "core/photos/corners.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/photos/point_grid.h"

namespace sv::photos {
std::vector<Segment> DetectSegments(const cv::Mat& grey, double min_length_px) {
  CV_Assert(grey.type() == CV_8U);
  // LSD's default scale: it smooths and subsamples by 0.8 first (less noise, fewer broken
  // segments), then divides its coordinates by the scale, which maps a subsampled pixel centre x
  // to x / s instead of (x + 0.5) / s - 0.5: every coordinate comes out 0.5 / s - 0.5 = 0.125 px
  // short (measured on a square: 99.357 for an edge at 99.5, 99.491 at scale 1).
  constexpr double kScale = 0.8;
  constexpr double kOffset = 0.5 / kScale - 0.5;
  cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD, kScale);
  std::vector<cv::Vec4f> lines;
  lsd->detect(grey, lines);
  std::vector<Segment> out;
  out.reserve(lines.size());
  for (const cv::Vec4f& l : lines) {
    Segment s{{l[0] + kOffset, l[1] + kOffset}, {l[2] + kOffset, l[3] + kOffset}};
    if (s.length() >= min_length_px) out.push_back(s);
  }
  return out;
}

void RefineCorners(const cv::Mat& grey, std::vector<Eigen::Vector2d>* points, int half_window,
                   double max_shift_px) {
  if (points->empty()) return;
  std::vector<cv::Point2f> p;
  p.reserve(points->size());
  for (const Eigen::Vector2d& x : *points)
    p.emplace_back(float(x.x()), float(x.y()));
  const std::vector<cv::Point2f> start = p;
  cv::cornerSubPix(grey, p, cv::Size(half_window, half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 40, 0.001));
  const double lo = -0.5, hx = grey.cols - 0.5, hy = grey.rows - 0.5;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d x(p[i].x, p[i].y);
    const bool ok = std::isfinite(x.x()) && std::isfinite(x.y()) &&
                    std::hypot(p[i].x - start[i].x, p[i].y - start[i].y) <= max_shift_px &&
                    x.x() >= lo && x.y() >= lo && x.x() <= hx && x.y() <= hy;
    (*points)[i] = ok ? x : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
}

ViewCorners DetectCorners(const cv::Mat& grey, const CornerOptions& o) {
  CV_Assert(grey.type() == CV_8U);
  ViewCorners out;
  std::vector<cv::Point2f> harris;
  cv::goodFeaturesToTrack(grey, harris, o.max_corners, o.quality, o.min_distance_px, cv::noArray(),
                          o.block_size, /*useHarrisDetector=*/true, o.harris_k);
  out.segments = DetectSegments(grey, o.min_segment_px);

  std::vector<Eigen::Vector2d> candidates;
  for (const cv::Point2f& p : harris)
    candidates.emplace_back(p.x, p.y);

  // L-junctions of segment pairs: an end of each within junction_px of the lines' crossing.
  PointGrid ends(16.0, grey.cols, grey.rows);
  const auto& segs = out.segments;
  for (size_t i = 0; i < segs.size(); ++i) {
    ends.Add(segs[i].a, int(2 * i));
    ends.Add(segs[i].b, int(2 * i + 1));
  }
  const double min_sine = std::sin(o.junction_min_deg * M_PI / 180.0);
  std::vector<Eigen::Vector2d> junctions;
  for (size_t i = 0; i < segs.size(); ++i) {
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector2d& e = end ? segs[i].b : segs[i].a;
      ends.ForNear(e, 2.0 * o.junction_px, [&](int k) {
        const size_t j = size_t(k / 2);
        if (j <= i) return;  // Each pair once.
        const Eigen::Vector2d& f = (k % 2) ? segs[j].b : segs[j].a;
        const Eigen::Vector2d u = segs[i].b - segs[i].a, v = segs[j].b - segs[j].a;
        const double cross = u.x() * v.y() - u.y() * v.x();
        if (std::abs(cross) < min_sine * u.norm() * v.norm()) return;
        // a_i + s u = a_j + t v.
        const Eigen::Vector2d d = segs[j].a - segs[i].a;
        const double s = (d.x() * v.y() - d.y() * v.x()) / cross;
        const Eigen::Vector2d x = segs[i].a + s * u;
        if ((x - e).norm() <= o.junction_px && (x - f).norm() <= o.junction_px)
          junctions.push_back(x);
      });
    }
  }
  RefineCorners(grey, &candidates, o.subpix_half_window, o.max_subpix_shift_px);
  // Junctions come first: two lines fitted along their whole length meet more precisely than a
  // window of gradients localizes a blurred corner, and a Harris corner next to one is usually
  // another (texture) corner that cornerSubPix would not move onto it.
  std::vector<Eigen::Vector2d> ordered;
  for (const Eigen::Vector2d& x : junctions)
    if (x.x() >= -0.5 && x.y() >= -0.5 && x.x() <= grey.cols - 0.5 && x.y() <= grey.rows - 0.5)
      ordered.push_back(x);
  const size_t num_junctions = ordered.size();
  ordered.insert(ordered.end(), candidates.begin(), candidates.end());
  candidates = std::move(ordered);
  PointGrid kept(8.0, grey.cols, grey.rows);
  for (size_t i = 0; i < candidates.size(); ++i) {
    const Eigen::Vector2d& x = candidates[i];
    if (!x.allFinite()) continue;
    bool near = false;
    kept.ForNear(x, o.min_separation_px, [&](int k) {
      near = near || (out.corners[size_t(k)] - x).norm() < o.min_separation_px;
    });
    if (near) continue;
    kept.Add(x, int(out.corners.size()));
    out.corners.push_back(x);
    ++(i < num_junctions ? out.junctions : out.harris);
  }
  return out;
}

}  // namespace sv::photos
