#include "core/eval/image_metrics.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace sv::eval {

cv::Mat HullMask(const std::vector<Eigen::Vector2d>& points, int width, int height) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  if (points.size() < 3) return mask;
  std::vector<cv::Point2f> p;
  p.reserve(points.size());
  for (const auto& x : points)
    p.emplace_back(float(x.x()), float(x.y()));
  std::vector<cv::Point2f> hull;
  cv::convexHull(p, hull);
  std::vector<cv::Point> vertices;
  for (const auto& h : hull)
    vertices.emplace_back(int(h.x), int(h.y));  // Truncated, as the checks' script does.
  cv::fillConvexPoly(mask, vertices, 1);
  return mask;
}

cv::Mat ToGrey(const cv::Mat& image) {
  if (image.depth() != CV_8U) throw std::invalid_argument("ToGrey: not an 8-bit image");
  cv::Mat grey;
  switch (image.channels()) {
    case 1:
      return image;
    case 3:
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
      return grey;
    case 4:
      cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
      return grey;
  }
  throw std::invalid_argument("ToGrey: " + std::to_string(image.channels()) + " channels");
}

cv::Mat SsimMap(const cv::Mat& grey_a, const cv::Mat& grey_b) {
  cv::Mat a, b;
  grey_a.convertTo(a, CV_32F);
  grey_b.convertTo(b, CV_32F);
  const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
  const cv::Size window(11, 11);
  const double sigma = 1.5;
  cv::Mat mu_a, mu_b, aa, bb, ab;
  cv::GaussianBlur(a, mu_a, window, sigma);
  cv::GaussianBlur(b, mu_b, window, sigma);
  cv::GaussianBlur(a.mul(a), aa, window, sigma);
  cv::GaussianBlur(b.mul(b), bb, window, sigma);
  cv::GaussianBlur(a.mul(b), ab, window, sigma);
  const cv::Mat mu_aa = mu_a.mul(mu_a), mu_bb = mu_b.mul(mu_b), mu_ab = mu_a.mul(mu_b);
  const cv::Mat var_a = aa - mu_aa, var_b = bb - mu_bb, cov = ab - mu_ab;
  cv::Mat num = (2 * mu_ab + c1).mul(2 * cov + c2);
  cv::Mat den = (mu_aa + mu_bb + c1).mul(var_a + var_b + c2);
  cv::Mat ssim;
  cv::divide(num, den, ssim);
  return ssim;
}

ImageScore ScoreImage(const cv::Mat& render_bgra, const cv::Mat& truth, const cv::Mat& hull,
                      int gross_grey) {
  if (render_bgra.type() != CV_8UC4) throw std::invalid_argument("ScoreImage: render not 8UC4");
  if (render_bgra.size() != truth.size() || hull.size() != truth.size() || hull.type() != CV_8U)
    throw std::invalid_argument("ScoreImage: render, truth and hull differ in size");
  const cv::Mat rg = ToGrey(render_bgra), tg = ToGrey(truth);
  const cv::Mat ssim = SsimMap(rg, tg);
  ImageScore s;
  double sse = 0.0, sad = 0.0, ssim_sum = 0.0;
  long gross = 0;
  for (int y = 0; y < hull.rows; ++y) {
    const uchar* m = hull.ptr<uchar>(y);
    const cv::Vec4b* r = render_bgra.ptr<cv::Vec4b>(y);
    const uchar* a = rg.ptr<uchar>(y);
    const uchar* b = tg.ptr<uchar>(y);
    const float* q = ssim.ptr<float>(y);
    for (int x = 0; x < hull.cols; ++x) {
      if (!m[x]) continue;
      ++s.hull_px;
      if (r[x][3] == 0) {
        ++gross;
        continue;
      }
      ++s.covered_px;
      const double e = double(a[x]) - double(b[x]);
      sse += e * e;
      sad += std::abs(e);
      ssim_sum += q[x];
      if (std::abs(e) > gross_grey) ++gross;
    }
  }
  s.gross_px = gross;
  s.sse = sse;
  if (s.hull_px > 0) {
    s.coverage = double(s.covered_px) / double(s.hull_px);
    s.gross = double(gross) / double(s.hull_px);
  }
  if (s.covered_px > 0) {
    const double mse = std::max(sse / double(s.covered_px), 1e-9);
    s.psnr_db = 10.0 * std::log10(255.0 * 255.0 / mse);
    s.ssim = ssim_sum / double(s.covered_px);
    s.mean_abs_grey = sad / double(s.covered_px);
  }
  return s;
}

cv::Mat ErrorImage(const cv::Mat& render_bgra, const cv::Mat& truth, const cv::Mat& hull) {
  cv::Mat diff;
  cv::absdiff(ToGrey(render_bgra), ToGrey(truth), diff);
  cv::Mat gain;
  diff.convertTo(gain, CV_8U, 3.0);
  cv::Mat heat;
  cv::applyColorMap(gain, heat, cv::COLORMAP_JET);
  for (int y = 0; y < heat.rows; ++y) {
    const cv::Vec4b* r = render_bgra.ptr<cv::Vec4b>(y);
    cv::Vec3b* h = heat.ptr<cv::Vec3b>(y);
    for (int x = 0; x < heat.cols; ++x)
      if (r[x][3] == 0) h[x] = cv::Vec3b(255, 255, 255);
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(hull.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(heat, contours, -1, cv::Scalar(0, 0, 0), 2);
  return heat;
}

cv::Mat DisplayRender(const cv::Mat& render_bgra) {
  cv::Mat out(render_bgra.size(), CV_8UC3);
  for (int y = 0; y < out.rows; ++y) {
    const cv::Vec4b* r = render_bgra.ptr<cv::Vec4b>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x) {
      const int check = ((x / 8 + y / 8) & 1) ? 170 : 110;
      const int a = r[x][3];
      for (int c = 0; c < 3; ++c)
        o[x][c] = uchar((r[x][c] * a + check * (255 - a) + 127) / 255);
    }
  }
  return out;
}

}  // namespace sv::eval
