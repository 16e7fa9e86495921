// The disocclusion fill (core/render/hole_fill): which pixels it fills, from where, and what it
// leaves alone.
#include "core/render/hole_fill.h"

#include <gtest/gtest.h>

namespace sv::render {
namespace {

const cv::Vec4b kNear{10, 20, 30, 255}, kFar{200, 100, 50, 255}, kNone{0, 0, 0, 0};

// A 40x20 image: the left half (x < 18) near, the right half (x >= 22) far, a 4 px gap between.
cv::Mat TwoSurfaces(cv::Mat* depth) {
  cv::Mat img(20, 40, CV_8UC4, kNone);
  img.colRange(0, 18).setTo(kNear);
  img.colRange(22, 40).setTo(kFar);
  if (depth) {
    *depth = cv::Mat(20, 40, CV_32F, cv::Scalar(0.2f));
    depth->colRange(22, 40).setTo(0.8f);  // larger = farther
  }
  return img;
}

TEST(HoleFill, GapTakesTheFartherSideWithDepth) {
  cv::Mat depth;
  cv::Mat img = TwoSurfaces(&depth);
  EXPECT_EQ(FillHoles(img, depth), 4 * 20);
  for (int y = 0; y < 20; ++y)
    for (int x = 18; x < 22; ++x)
      ASSERT_EQ(img.at<cv::Vec4b>(y, x), kFar) << x << "," << y;
  EXPECT_EQ(img.at<cv::Vec4b>(5, 17), kNear);  // Covered pixels are not touched.
}

TEST(HoleFill, GapTakesTheNearerPixelWithoutDepth) {
  cv::Mat img = TwoSurfaces(nullptr);
  EXPECT_EQ(FillHoles(img, cv::Mat()), 4 * 20);
  EXPECT_EQ(img.at<cv::Vec4b>(3, 18), kNear);
  EXPECT_EQ(img.at<cv::Vec4b>(3, 21), kFar);
}

TEST(HoleFill, OutsideTheCoveredHullAndOneSidedEdgesStayUncovered) {
  // A covered square in the middle: everything around it is outside its hull or open on one side.
  cv::Mat img(30, 30, CV_8UC4, kNone);
  img(cv::Rect(10, 10, 10, 10)).setTo(kNear);
  const cv::Mat before = img.clone();
  EXPECT_EQ(FillHoles(img, cv::Mat()), 0);
  EXPECT_EQ(cv::norm(img, before, cv::NORM_INF), 0.0);
}

TEST(HoleFill, GapsWiderThanTheLimitStayHoles) {
  cv::Mat img(10, 60, CV_8UC4, kNone);
  img.colRange(0, 10).setTo(kNear);
  img.colRange(50, 60).setTo(kFar);  // 40 px gap
  HoleFillOptions narrow;
  narrow.max_gap_px = 15;
  EXPECT_EQ(FillHoles(img, cv::Mat(), narrow), 0);
  HoleFillOptions wide;
  wide.max_gap_px = 41;
  EXPECT_EQ(FillHoles(img, cv::Mat(), wide), 40 * 10);
}

TEST(HoleFill, PartialEdgePixelsGetTheFillUnderneath) {
  cv::Mat depth;
  cv::Mat img = TwoSurfaces(&depth);
  img.at<cv::Vec4b>(4, 18) = cv::Vec4b(255, 255, 255, 128);  // an antialiased edge pixel
  FillHoles(img, depth);
  const cv::Vec4b p = img.at<cv::Vec4b>(4, 18);
  EXPECT_EQ(p[3], 255);
  EXPECT_EQ(p[0], (255 * 128 + 200 * 127 + 127) / 255);
  EXPECT_EQ(p[2], (255 * 128 + 50 * 127 + 127) / 255);
}

TEST(HoleFill, ColumnsCountAsRows) {
  // A horizontal gap (rows 8-11) between a top and a bottom surface: closed along columns only.
  cv::Mat img(20, 30, CV_8UC4, kNone);
  img.rowRange(0, 8).setTo(kNear);
  img.rowRange(12, 20).setTo(kFar);
  cv::Mat depth(20, 30, CV_32F, cv::Scalar(0.9f));
  depth.rowRange(0, 8).setTo(0.1f);
  EXPECT_EQ(FillHoles(img, depth), 4 * 30);
  EXPECT_EQ(img.at<cv::Vec4b>(8, 7), kFar);
}

TEST(HoleFill, RejectsWrongTypes) {
  cv::Mat grey(4, 4, CV_8U);
  EXPECT_THROW(FillHoles(grey, cv::Mat()), std::invalid_argument);
  cv::Mat img(4, 4, CV_8UC4, kNone), depth(3, 4, CV_32F);
  EXPECT_THROW(FillHoles(img, depth), std::invalid_argument);
}

}  // namespace
}  // namespace sv::render
