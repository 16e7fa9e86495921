// Photometric alignment of a plane between two views (group_alignment.h) against a known
// homography: the second image is the first warped by it, the corners are its images with 0.5 px
// of noise. The corners' own fit then errs by a few tenths of a pixel; the pixels pin it down to
// the interpolation's accuracy.
#include "core/mesh/group_alignment.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace sv::mesh {
namespace {

constexpr int kWidth = 320, kHeight = 240;
constexpr double kCornerNoisePx = 0.5;

// Smooth random texture (a stone wall's scale: blobs of a few pixels), fixed seed.
cv::Mat Texture(unsigned seed) {
  cv::Mat noise(kHeight, kWidth, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 20, 235, cv::NORM_MINMAX);
  cv::Mat out;
  noise.convertTo(out, CV_8U);
  return out;
}

Eigen::Matrix3d TrueWFromV() {
  Eigen::Matrix3d H;
  H << 1.04, 0.03, 9.0, -0.02, 0.97, -6.0, 1.2e-4, -6e-5, 1.0;
  return H;
}

cv::Mat Warp(const cv::Mat& v, const Eigen::Matrix3d& w_from_v) {
  cv::Mat H(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      H.at<double>(r, c) = w_from_v(r, c);
  cv::Mat w;
  cv::warpPerspective(v, w, H, v.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return w;
}

Eigen::Vector2d Map(const Eigen::Matrix3d& H, const Eigen::Vector2d& x) {
  return (H * x.homogeneous()).hnormalized();
}

// Largest distance between two maps over the region's corners and centre.
double MaxDifference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  double worst = 0.0;
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(60, 50), Eigen::Vector2d(260, 50), Eigen::Vector2d(60, 190),
        Eigen::Vector2d(260, 190), Eigen::Vector2d(160, 120)})
    worst = std::max(worst, (Map(a, x) - Map(b, x)).norm());
  return worst;
}

struct Problem {
  std::vector<Eigen::Vector2i> samples;
  std::vector<Eigen::Vector2d> corners_v, corners_w;
  Eigen::Matrix3d start;
};

Problem MakeProblem(unsigned seed) {
  Problem p;
  for (int y = 50; y <= 190; y += 2)
    for (int x = 60; x <= 260; x += 2)
      p.samples.emplace_back(x, y);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kCornerNoisePx);
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(60, 50), Eigen::Vector2d(260, 52), Eigen::Vector2d(58, 190),
        Eigen::Vector2d(262, 188), Eigen::Vector2d(150, 48), Eigen::Vector2d(162, 192)}) {
    p.corners_v.push_back(x);
    p.corners_w.push_back(Map(TrueWFromV(), x) + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  p.start = FitHomography(p.corners_v, p.corners_w)->dst_from_src;
  return p;
}

TEST(GroupAlignment, RecoversTheHomographyOfATexturedPlane) {
  const cv::Mat v = Texture(3);
  const cv::Mat w = Warp(v, TrueWFromV());
  const AlignmentImage av = MakeAlignmentImage(v, 1.0), aw = MakeAlignmentImage(w, 1.0);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Problem p = MakeProblem(seed);
    const double before = MaxDifference(p.start, TrueWFromV());
    const auto r =
        AlignPlaneHomography(av, aw, p.samples, p.start, p.corners_v, p.corners_w, kCornerNoisePx);
    ASSERT_TRUE(r.has_value()) << "seed " << seed;
    EXPECT_GT(before, 0.2) << "the corners' noise must matter for the test to mean anything";
    // Bilinear interpolation of 8-bit grey levels: a few hundredths of a pixel.
    EXPECT_LT(MaxDifference(r->w_from_v, TrueWFromV()), 0.05) << "seed " << seed;
    EXPECT_GT(r->inlier_fraction, 0.95);
  }
}

TEST(GroupAlignment, PixelsThatShowSomethingElseAreOutliers) {
  // A third of the plane is covered in w by another surface (an occluder in front of it).
  const cv::Mat v = Texture(3);
  cv::Mat w = Warp(v, TrueWFromV());
  Texture(99)(cv::Rect(0, 0, 130, kHeight)).copyTo(w(cv::Rect(0, 0, 130, kHeight)));
  const Problem p = MakeProblem(2);
  const auto r = AlignPlaneHomography(MakeAlignmentImage(v, 1.0), MakeAlignmentImage(w, 1.0),
                                      p.samples, p.start, p.corners_v, p.corners_w, kCornerNoisePx);
  ASSERT_TRUE(r.has_value());
  EXPECT_LT(MaxDifference(r->w_from_v, TrueWFromV()), 0.1);
  EXPECT_LT(r->inlier_fraction, 0.85);  // The covered part is not counted.
}

TEST(GroupAlignment, AFlatPlaneKeepsTheCornersFit) {
  const cv::Mat v(kHeight, kWidth, CV_8U, cv::Scalar(128));
  const Problem p = MakeProblem(4);
  const auto r = AlignPlaneHomography(MakeAlignmentImage(v, 1.0), MakeAlignmentImage(v, 1.0),
                                      p.samples, p.start, p.corners_v, p.corners_w, kCornerNoisePx);
  ASSERT_TRUE(r.has_value());
  // Only the corners' prior acts: the result is their geometric least-squares fit, which is at
  // least as close to them as the algebraic (DLT) start and differs from it by a small fraction of
  // their 0.5 px noise.
  const auto rms = [&](const Eigen::Matrix3d& H) {
    double ss = 0.0;
    for (size_t k = 0; k < p.corners_v.size(); ++k)
      ss += (Map(H, p.corners_v[k]) - p.corners_w[k]).squaredNorm();
    return std::sqrt(ss / double(p.corners_v.size()));
  };
  EXPECT_LE(rms(r->w_from_v), rms(p.start) + 1e-9);
  EXPECT_LT(MaxDifference(r->w_from_v, p.start), 0.1 * kCornerNoisePx);
}

TEST(GroupAlignment, StripesFixOnlyTheDirectionTheyVaryIn) {
  // Horizontal stripes: the texture says nothing about horizontal shifts, so those stay with the
  // corners; vertically the pixels win.
  cv::Mat v(kHeight, kWidth, CV_8U);
  for (int y = 0; y < kHeight; ++y)
    v.row(y).setTo(cv::Scalar(128 + 90 * std::sin(y * 0.45) + 20 * std::sin(y * 1.3)));
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // An affine map keeps stripes stripes.
  H << 1.02, 0.0, 7.0, 0.0, 0.98, -4.0, 0.0, 0.0, 1.0;
  const cv::Mat w = Warp(v, H);
  Problem p = MakeProblem(5);
  for (size_t k = 0; k < p.corners_v.size(); ++k)
    p.corners_w[k] = Map(H, p.corners_v[k]) + (p.corners_w[k] - Map(TrueWFromV(), p.corners_v[k]));
  p.start = FitHomography(p.corners_v, p.corners_w)->dst_from_src;
  const auto r = AlignPlaneHomography(MakeAlignmentImage(v, 1.0), MakeAlignmentImage(w, 1.0),
                                      p.samples, p.start, p.corners_v, p.corners_w, kCornerNoisePx);
  ASSERT_TRUE(r.has_value());
  double worst_y = 0.0, worst_y_start = 0.0;
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(60, 50), Eigen::Vector2d(260, 190), Eigen::Vector2d(160, 120)}) {
    worst_y = std::max(worst_y, std::abs(Map(r->w_from_v, x).y() - Map(H, x).y()));
    worst_y_start = std::max(worst_y_start, std::abs(Map(p.start, x).y() - Map(H, x).y()));
  }
  EXPECT_GT(worst_y_start, 0.1);
  EXPECT_LT(worst_y, 0.05);
  // No drift along the stripes beyond the corners' own error.
  EXPECT_LT(MaxDifference(r->w_from_v, H), MaxDifference(p.start, H) + 0.1);
}

TEST(GroupAlignment, RefusesAPlaneItsCornersContradict) {
  // The corners say the plane is 3 px to the right of where its pixels put it (within the basin
  // of convergence): not the same plane (a wrong match, or a group that joined two surfaces), so
  // the pixels' answer contradicts the corners and neither is kept.
  const cv::Mat v = Texture(3);
  const cv::Mat w = Warp(v, TrueWFromV());
  Problem p = MakeProblem(1);
  for (auto& x : p.corners_w)
    x.x() += 3.0;
  p.start = FitHomography(p.corners_v, p.corners_w)->dst_from_src;
  EXPECT_FALSE(AlignPlaneHomography(MakeAlignmentImage(v, 1.0), MakeAlignmentImage(w, 1.0),
                                    p.samples, p.start, p.corners_v, p.corners_w, kCornerNoisePx)
                   .has_value());
}

}  // namespace
}  // namespace sv::mesh
