// ScoreImage against counts done by hand on small images: coverage, gross pixels (uncovered or
// off by more than the threshold), the squared error behind PSNR, and only hull pixels counted.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "core/eval/image_metrics.h"

namespace sv::eval {
namespace {

TEST(ScoreImage, CountsGrossPixelsAndSquaredErrorInsideTheHull) {
  const cv::Mat truth(4, 5, CV_8UC3, cv::Scalar::all(100));
  cv::Mat render(4, 5, CV_8UC4, cv::Scalar(100, 100, 100, 255));
  render.at<cv::Vec4b>(0, 0) = {110, 110, 110, 255};  // Off by 10: not gross.
  render.at<cv::Vec4b>(0, 1) = {200, 200, 200, 255};  // Off by 100: gross.
  render.at<cv::Vec4b>(0, 2) = {0, 0, 0, 0};          // Uncovered: gross, not in PSNR.
  render.at<cv::Vec4b>(3, 4) = {255, 255, 255, 255};  // Outside the hull: not counted.
  cv::Mat hull(4, 5, CV_8U, cv::Scalar(1));
  hull.at<uchar>(3, 4) = 0;
  const ImageScore s = ScoreImage(render, truth, hull, 48);
  EXPECT_EQ(s.hull_px, 19);
  EXPECT_EQ(s.covered_px, 18);
  EXPECT_EQ(s.gross_px, 2);
  EXPECT_DOUBLE_EQ(s.gross, 2.0 / 19.0);
  EXPECT_DOUBLE_EQ(s.coverage, 18.0 / 19.0);
  EXPECT_DOUBLE_EQ(s.sse, 10.0 * 10.0 + 100.0 * 100.0);
  EXPECT_NEAR(s.psnr_db, 10.0 * std::log10(255.0 * 255.0 / (s.sse / 18.0)), 1e-9);
  EXPECT_DOUBLE_EQ(s.mean_abs_grey, 110.0 / 18.0);
}

TEST(ScoreImage, AnEmptyHullScoresNothing) {
  const cv::Mat truth(3, 3, CV_8UC3, cv::Scalar::all(50));
  const cv::Mat render(3, 3, CV_8UC4, cv::Scalar(50, 50, 50, 255));
  const ImageScore s = ScoreImage(render, truth, cv::Mat::zeros(3, 3, CV_8U));
  EXPECT_EQ(s.hull_px, 0);
  EXPECT_EQ(s.gross_px, 0);
  EXPECT_EQ(s.sse, 0.0);
  EXPECT_EQ(s.psnr_db, 0.0);
}

}  // namespace
}  // namespace sv::eval
