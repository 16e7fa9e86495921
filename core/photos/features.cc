#include "core/photos/features.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/fundamental.h"

namespace sv::photos {

ViewFeatures ExtractFeatures(const cv::Mat& grey, const FeatureOptions& options) {
  CV_Assert(grey.type() == CV_8U);
  const int side = std::max(grey.cols, grey.rows);
  const double scale = side > options.max_side ? double(options.max_side) / side : 1.0;
  cv::Mat work = grey;
  if (scale < 1.0) cv::resize(grey, work, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(0, 3, options.contrast_threshold);
  std::vector<cv::KeyPoint> kp;
  sift->detect(work, kp);
  // A total order (position, then scale, angle, response), so that which keypoints survive the
  // cap does not depend on how the detector's threads interleaved.
  std::sort(kp.begin(), kp.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
    if (a.size != b.size) return a.size < b.size;
    return a.angle < b.angle;
  });
  if (int(kp.size()) > options.max_features) kp.resize(size_t(options.max_features));
  ViewFeatures out;
  if (kp.empty()) {
    out.descriptors = cv::Mat(0, 128, CV_32F);
    return out;
  }
  cv::Mat desc;
  sift->compute(work, kp, desc);
  // compute() may drop keypoints it cannot describe; it keeps the order of the rest.
  out.descriptors = cv::Mat(desc.rows, desc.cols, CV_32F);
  for (int r = 0; r < desc.rows; ++r) {
    // RootSIFT: L1-normalize, square root (Hellinger kernel as a Euclidean distance).
    const float* in = desc.ptr<float>(r);
    float* o = out.descriptors.ptr<float>(r);
    double l1 = 0.0;
    for (int c = 0; c < desc.cols; ++c)
      l1 += std::abs(in[c]);
    for (int c = 0; c < desc.cols; ++c)
      o[c] = l1 > 0 ? float(std::sqrt(std::abs(in[c]) / l1)) : 0.f;
  }
  out.x.reserve(kp.size());
  for (const cv::KeyPoint& k : kp)
    out.x.emplace_back((k.pt.x + 0.5) / scale - 0.5, (k.pt.y + 0.5) / scale - 0.5);
  return out;
}

namespace {

// For each row of `q`, its nearest row of `t` when it passes the ratio test, else -1.
std::vector<int> RatioMatches(const cv::Mat& q, const cv::Mat& t, double ratio) {
  std::vector<int> best(size_t(q.rows), -1);
  if (q.rows == 0 || t.rows < 2) return best;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(q, t, knn, 2);
  for (const auto& m : knn) {
    if (m.size() < 2) continue;
    if (m[0].distance < ratio * m[1].distance) best[size_t(m[0].queryIdx)] = m[0].trainIdx;
  }
  return best;
}

}  // namespace

std::vector<std::pair<int, int>> MatchFeatures(const ViewFeatures& a, const ViewFeatures& b,
                                               double ratio) {
  const std::vector<int> ab = RatioMatches(a.descriptors, b.descriptors, ratio);
  const std::vector<int> ba = RatioMatches(b.descriptors, a.descriptors, ratio);
  std::vector<std::pair<int, int>> out;
  for (size_t i = 0; i < ab.size(); ++i)
    if (ab[i] >= 0 && ba[size_t(ab[i])] == int(i)) out.emplace_back(int(i), ab[i]);
  return out;
}

bool ExplainedByHomography(const std::vector<Eigen::Vector2d>& x_in_a,
                           const std::vector<Eigen::Vector2d>& x_in_b, double threshold_px,
                           double ratio, Eigen::Matrix3d* H_b_from_a, int* inliers) {
  *inliers = 0;
  if (x_in_a.size() < 4) return false;
  std::vector<cv::Point2d> pa, pb;
  for (size_t i = 0; i < x_in_a.size(); ++i) {
    pa.emplace_back(x_in_a[i].x(), x_in_a[i].y());
    pb.emplace_back(x_in_b[i].x(), x_in_b[i].y());
  }
  cv::Mat mask, H;
  try {
    H = cv::findHomography(pa, pb, cv::RANSAC, threshold_px, mask, 5000, 0.999);
  } catch (const cv::Exception&) {
    return false;
  }
  if (H.empty()) return false;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      (*H_b_from_a)(r, c) = H.at<double>(r, c);
  *inliers = cv::countNonZero(mask);
  return *inliers >= ratio * double(x_in_a.size());
}

SeedPairGeometry EstimateSeedGeometry(const ViewFeatures& a, const ViewFeatures& b,
                                      const std::vector<std::pair<int, int>>& matches,
                                      const PairGeometryOptions& options) {
  SeedPairGeometry g;
  g.matches = int(matches.size());
  if (matches.size() < 8) return g;
  std::vector<Eigen::Vector2d> xa, xb;
  for (const auto& [i, j] : matches) {
    xa.push_back(a.x[size_t(i)]);
    xb.push_back(b.x[size_t(j)]);
  }
  std::vector<std::uint8_t> in;
  const auto F = EstimateFundamentalMagsac(xa, xb, options.f_threshold_px, &in);
  if (!F) return g;
  double sum2 = 0.0;
  for (size_t k = 0; k < xa.size(); ++k) {
    if (!in[k]) continue;
    // MAGSAC++ marks inliers by its own soft score; keep those within the bound.
    const EpipolarResidual r = EpipolarDistances(*F, xa[k], xb[k]);
    if (r.Max() > options.f_threshold_px) continue;
    g.inliers_a.push_back(xa[k]);
    g.inliers_b.push_back(xb[k]);
    sum2 += r.in_a * r.in_a + r.in_b * r.in_b;
  }
  g.inliers = int(g.inliers_a.size());
  if (g.inliers < options.min_inliers) {
    g.inliers_a.clear();
    g.inliers_b.clear();
    return g;
  }
  g.has_fundamental = true;
  g.F_b_from_a = *F;
  g.rms_px = std::sqrt(sum2 / (2.0 * g.inliers));
  g.planar = ExplainedByHomography(g.inliers_a, g.inliers_b, options.h_threshold_px,
                                   options.planar_ratio, &g.H_b_from_a, &g.homography_inliers) ||
             g.inliers - g.homography_inliers < options.min_off_plane;
  return g;
}

}  // namespace sv::photos
