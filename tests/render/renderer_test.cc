// The renderer against ground truth: exactness of the projective fill (vs cv::warpPerspective),
// the pixel convention, composition of sources on crafted plans, MSAA, texture filtering, coverage
// counts and input errors. Every test runs on each backend (EGL, OSMesa).
#include "core/render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/render/gl_objects.h"
#include "core/render/scene_textures.h"
#include "core/util/error.h"
#include "tests/render/gl_test_util.h"
#include "tests/testing/testing.h"

namespace sv::render {
namespace {

using testing::AddFullFrame;
using testing::AddRect;
using testing::GlBackendTest;
using testing::MakeTriangle;
using testing::Px;

using RendererTest = GlBackendTest;

Eigen::Matrix3d Translation(double tx, double ty) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 2) = tx;
  m(1, 2) = ty;
  return m;
}

Eigen::Matrix3d ToEigen(const cv::Mat& m) {
  Eigen::Matrix3d e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      e(r, c) = m.at<double>(r, c);
  return e;
}

cv::Mat Smooth3(int width, int height) {
  // Smooth colour pattern with a known bound on neighbour differences (checked in the test); each
  // channel different so that a channel swap shows.
  cv::Mat img(height, width, CV_8UC3);
  const double pi = 3.14159265358979;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double b = 128 + 50 * std::sin(2 * pi * x / 23 + 0.3) + 40 * std::cos(2 * pi * y / 17);
      const double g = 128 + 60 * std::sin(2 * pi * (x + y) / 29);
      const double r = 128 + 45 * std::cos(2 * pi * x / 19) * std::sin(2 * pi * y / 31) +
                       30 * std::sin(2 * pi * y / 41);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(b), cv::saturate_cast<uchar>(g),
                                          cv::saturate_cast<uchar>(r));
    }
  }
  return img;
}

// Largest absolute difference between horizontal (x) and vertical (y) neighbours, any channel.
std::pair<double, double> MaxNeighbourDifference(const cv::Mat& img) {
  cv::Mat f;
  img.convertTo(f, CV_32F);
  cv::Mat dx = cv::abs(f.colRange(1, f.cols) - f.colRange(0, f.cols - 1));
  cv::Mat dy = cv::abs(f.rowRange(1, f.rows) - f.rowRange(0, f.rows - 1));
  double mx = 0, my = 0;
  cv::minMaxLoc(dx.reshape(1), nullptr, &mx);
  cv::minMaxLoc(dy.reshape(1), nullptr, &my);
  return {mx, my};
}

struct QuadScene {
  cv::Mat source;
  Eigen::Matrix3d src_from_dst;
  std::vector<cv::Point2f> dst_corners;
  RenderPlan plan;
};

// A textured planar quad under strong perspective: the source rectangle (16,12)-(240,180) of a
// 256x192 image lands on a trapezoid whose far edge minifies ~2.3x and whose near edge magnifies.
QuadScene MakeQuadScene() {
  QuadScene s;
  s.source = Smooth3(256, 192);
  const std::vector<cv::Point2f> src = {{16, 12}, {240, 12}, {240, 180}, {16, 180}};
  s.dst_corners = {{110.3f, 30.7f}, {208.9f, 28.2f}, {300.4f, 221.6f}, {18.2f, 219.1f}};
  s.src_from_dst = ToEigen(cv::getPerspectiveTransform(s.dst_corners, src));
  s.plan.width = 320;
  s.plan.height = 240;
  SourcePlan sp;
  sp.view = 0;
  auto d = [&](int i) { return Eigen::Vector2d(s.dst_corners[i].x, s.dst_corners[i].y); };
  sp.triangles.push_back(MakeTriangle(d(0), d(1), d(2), s.src_from_dst));
  sp.triangles.push_back(MakeTriangle(d(0), d(2), d(3), s.src_from_dst));
  s.plan.sources.push_back(sp);
  return s;
}

cv::Mat QuadMask(const QuadScene& s, int erode_px) {
  cv::Mat mask = cv::Mat::zeros(s.plan.height, s.plan.width, CV_8U);
  std::vector<cv::Point> poly;
  for (const cv::Point2f& p : s.dst_corners) {
    poly.emplace_back(static_cast<int>(std::lround(p.x * 16)),
                      static_cast<int>(std::lround(p.y * 16)));
  }
  cv::fillConvexPoly(mask, poly, 255, cv::LINE_8, 4);
  if (erode_px > 0) {
    cv::erode(mask, mask,
              cv::getStructuringElement(cv::MORPH_RECT, {2 * erode_px + 1, 2 * erode_px + 1}));
  } else if (erode_px < 0) {
    cv::dilate(mask, mask,
               cv::getStructuringElement(cv::MORPH_RECT, {-2 * erode_px + 1, -2 * erode_px + 1}));
  }
  return mask;
}

cv::Mat Bgr(const cv::Mat& bgra) {
  cv::Mat bgr;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  return bgr;
}

// Largest per-channel absolute difference over the pixels where `mask` is set (all if empty).
double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  std::vector<cv::Mat> channels;
  cv::split(diff, channels);
  cv::Mat worst_channel = channels[0];
  for (const cv::Mat& c : channels)
    worst_channel = cv::max(worst_channel, c);
  double worst = 0;
  cv::Mat all;
  if (mask.empty()) all = cv::Mat(a.size(), CV_8U, cv::Scalar(255));
  cv::minMaxLoc(worst_channel, nullptr, &worst, nullptr, nullptr, mask.empty() ? all : mask);
  return worst;
}

// --- Exactness ----------------------------------------------------------------------------------

// Nearest-texel fetches (label images): every interior pixel is one texel of the source, the one
// under the exact homography's image of the pixel centre (or, where that point is within GL's
// 1/512 sub-texel precision of a texel border, its neighbour): no blending of two texels.
TEST_P(RendererTest, NearestFilterFetchesOneTexel) {
  const QuadScene s = MakeQuadScene();
  auto textures = SceneTextures::Upload(group, {s.source});
  Renderer renderer(*context);
  RenderOptions options;
  options.filter = TextureFilter::kNearest;
  options.msaa_samples = 1;
  const RenderResult r = renderer.Render(s.plan, *textures, options);
  EXPECT_EQ(r.stats.filter, TextureFilter::kNearest);
  const cv::Mat interior = QuadMask(s, 2);
  int checked = 0, exact = 0, blended = 0;
  for (int y = 0; y < interior.rows; ++y)
    for (int x = 0; x < interior.cols; ++x) {
      if (!interior.at<uchar>(y, x)) continue;
      const Eigen::Vector3d q = s.src_from_dst * Eigen::Vector3d(x, y, 1);
      const double sx = q.x() / q.z(), sy = q.y() / q.z();
      const cv::Vec4b px = r.bgra.at<cv::Vec4b>(y, x);
      bool any = false;
      for (int dy = -1; dy <= 1 && !any; ++dy)
        for (int dx = -1; dx <= 1 && !any; ++dx) {
          const int tx = std::clamp(int(std::lround(sx)) + dx, 0, s.source.cols - 1);
          const int ty = std::clamp(int(std::lround(sy)) + dy, 0, s.source.rows - 1);
          const cv::Vec3b t = s.source.at<cv::Vec3b>(ty, tx);
          const bool same = t[0] == px[0] && t[1] == px[1] && t[2] == px[2];
          any = same;
          if (same && dx == 0 && dy == 0) ++exact;
        }
      ++checked;
      blended += any ? 0 : 1;
    }
  ASSERT_GT(checked, 20000);
  EXPECT_EQ(blended, 0);
  EXPECT_GT(exact, checked * 98 / 100);
}

TEST_P(RendererTest, PerspectiveQuadMatchesWarpPerspectiveWithinOneGreyLevel) {
  const QuadScene s = MakeQuadScene();
  auto textures = SceneTextures::Upload(group, {s.source});
  Renderer renderer(*context);
  RenderOptions options;
  options.filter = TextureFilter::kBilinear;  // cv::warpPerspective does no prefiltering.
  const RenderResult r = renderer.Render(s.plan, *textures, options);
  EXPECT_NO_THROW(CheckGlError("after render"));
  ASSERT_EQ(r.bgra.type(), CV_8UC4);
  ASSERT_EQ(r.bgra.cols, 320);
  ASSERT_EQ(r.bgra.rows, 240);
  EXPECT_EQ(r.stats.msaa_samples, 4);
  EXPECT_EQ(r.stats.triangles_drawn, 2);

  cv::Mat reference;
  cv::Mat h(3, 3, CV_64F);
  for (int i = 0; i < 9; ++i)
    h.at<double>(i / 3, i % 3) = s.src_from_dst(i / 3, i % 3);
  cv::warpPerspective(s.source, reference, h, {320, 240}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT);

  // Tolerance from the sampling: both sides interpolate bilinearly at the same source point, but
  // OpenCV rounds that point to 1/32 px (error <= 1/64 px a coordinate) and GL to 8 sub-texel
  // bits (<= 1/512). A bilinear interpolant changes by at most the largest neighbour difference
  // per pixel, so the two values differ by less than (gx + gy) * (1/64 + 1/512); below 1, their
  // 8-bit roundings differ by at most one level.
  const auto [gx, gy] = MaxNeighbourDifference(s.source);
  const double bound = (gx + gy) * (1.0 / 64 + 1.0 / 512) + 0.05;  // + coefficient rounding
  ASSERT_LT(bound, 1.0) << "test texture too sharp for a one-level comparison: gx=" << gx
                        << " gy=" << gy;

  const cv::Mat interior = QuadMask(s, 2);  // MSAA and OpenCV's border blend touch only edges.
  ASSERT_GT(cv::countNonZero(interior), 20000);
  const double worst = MaxAbsDiff(Bgr(r.bgra), reference, interior);
  cv::Mat diff;
  cv::absdiff(Bgr(r.bgra), reference, diff);
  const cv::Scalar mean_diff = cv::mean(diff, interior);
  std::cout << "[ EXACT   ] max |GL - warpPerspective| = " << worst << " grey levels, mean "
            << (mean_diff[0] + mean_diff[1] + mean_diff[2]) / 3 << " (bound " << bound << ")\n";
  EXPECT_LE(worst, 1.0);

  std::vector<cv::Mat> channels;
  cv::split(r.bgra, channels);
  double alpha_min = 0;
  cv::minMaxLoc(channels[3], &alpha_min, nullptr, nullptr, nullptr, interior);
  EXPECT_EQ(alpha_min, 255.0) << "interior fully covered";
  double alpha_max_outside = 0;
  cv::minMaxLoc(channels[3], nullptr, &alpha_max_outside, nullptr, nullptr, ~QuadMask(s, -2));
  EXPECT_EQ(alpha_max_outside, 0.0) << "nothing drawn outside the quad";

  // The comparison can fail: the same warp half a pixel off (the classic +0.5 mistake) is far
  // outside the tolerance.
  cv::Mat shifted;
  cv::Mat h_shift = h.clone();
  const Eigen::Matrix3d off = ToEigen(h) * Translation(0.5, 0.5);
  for (int i = 0; i < 9; ++i)
    h_shift.at<double>(i / 3, i % 3) = off(i / 3, i % 3);
  cv::warpPerspective(s.source, shifted, h_shift, {320, 240},
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT);
  EXPECT_GT(MaxAbsDiff(shifted, reference, interior), 4.0);
}

// EGL and OSMesa are both Mesa llvmpipe here: the same plan must give the same bytes.
TEST(RendererBackends, EglAndOsmesaRenderIdentically) {
  const QuadScene s = MakeQuadScene();
  std::vector<cv::Mat> images;
  for (GlBackend backend : {GlBackend::kEgl, GlBackend::kOsmesa}) {
    GlContextOptions options;
    options.backend = backend;
    std::shared_ptr<GlShareGroup> group;
    std::unique_ptr<GlContext> context;
    try {
      group = GlShareGroup::Create(options);
      context = group->CreateContext();
    } catch (const GlUnavailableError& e) {
      GTEST_SKIP() << "needs both backends: " << e.what();
    }
    if (!images.empty() && context->info().renderer.find("llvmpipe") == std::string::npos) {
      GTEST_SKIP() << "backends use different drivers; outputs may legitimately differ";
    }
    auto textures = SceneTextures::Upload(group, {s.source});
    Renderer renderer(*context);
    images.push_back(renderer.Render(s.plan, *textures).bgra);
  }
  EXPECT_EQ(MaxAbsDiff(images[0], images[1], {}), 0.0);
}

// --- Pixel convention ---------------------------------------------------------------------------

TEST_P(RendererTest, ASinglePixelLandsWhereThePixelConventionSaysForEveryMsaaSetting) {
  // Grey 64x48 source, black but one white texel at (37, 21); the novel view is a translation
  // src = dst + (10, 5) on a 50x40 target, so the white pixel must land exactly on (27, 16).
  cv::Mat source = cv::Mat::zeros(48, 64, CV_8UC1);
  source.at<uchar>(21, 37) = 255;
  auto textures = SceneTextures::Upload(group, {source});
  Renderer renderer(*context);
  RenderPlan plan;
  plan.width = 50;
  plan.height = 40;
  plan.sources.push_back({0, {}});
  AddFullFrame(&plan.sources[0], 50, 40, Translation(10, 5));
  for (int samples : {1, 4}) {
    for (TextureFilter filter :
         {TextureFilter::kBilinear, TextureFilter::kTrilinear, TextureFilter::kAuto}) {
      SCOPED_TRACE("samples " + std::to_string(samples) + " filter " + TextureFilterName(filter));
      RenderOptions options;
      options.msaa_samples = samples;
      options.filter = filter;
      const cv::Mat out = renderer.Render(plan, *textures, options).bgra;
      std::vector<cv::Mat> ch;
      cv::split(out, ch);
      EXPECT_EQ(cv::countNonZero(ch[3] != 255), 0) << "full frame covered";
      EXPECT_EQ(Px(out, 27, 16), cv::Vec4b(255, 255, 255, 255));
      EXPECT_EQ(cv::countNonZero(ch[0]), 1) << "exactly one lit pixel";
    }
  }

  // Geometry: the square [26.5, 27.5] x [15.5, 16.5] in sparseview pixels is pixel (27, 16).
  cv::Mat white(48, 64, CV_8UC1, cv::Scalar(200));
  auto white_textures = SceneTextures::Upload(group, {white});
  RenderPlan square;
  square.width = 50;
  square.height = 40;
  square.sources.push_back({0, {}});
  AddRect(&square.sources[0], 26.5, 15.5, 27.5, 16.5, Eigen::Matrix3d::Identity());
  for (int samples : {1, 4}) {
    SCOPED_TRACE("samples " + std::to_string(samples));
    RenderOptions options;
    options.msaa_samples = samples;
    const cv::Mat out = renderer.Render(square, *white_textures, options).bgra;
    std::vector<cv::Mat> ch;
    cv::split(out, ch);
    EXPECT_EQ(Px(out, 27, 16), cv::Vec4b(200, 200, 200, 255));
    EXPECT_EQ(cv::countNonZero(ch[3]), 1) << "only that pixel covered";
  }
  EXPECT_NO_THROW(CheckGlError("pixel convention"));
}

// --- Composition --------------------------------------------------------------------------------

struct TwoSourceFixture {
  std::shared_ptr<const SceneTextures> textures;
  RenderPlan plan;
};

const cv::Vec3b kBlue(200, 0, 0), kGreen(0, 200, 0);

// Source 0 (blue) covers x in [-0.5, 40.5], source 1 (green) covers [20.5, 63.5], full height.
TwoSourceFixture MakeOverlap(std::shared_ptr<GlShareGroup> group, float q0_top, float q0_bottom,
                             float q1) {
  TwoSourceFixture f;
  f.textures = SceneTextures::Upload(
      group, {cv::Mat(48, 64, CV_8UC3, cv::Scalar(kBlue[0], kBlue[1], kBlue[2])),
              cv::Mat(48, 64, CV_8UC3, cv::Scalar(kGreen[0], kGreen[1], kGreen[2]))});
  f.plan.width = 64;
  f.plan.height = 48;
  f.plan.sources = {{0, {}}, {1, {}}};
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  AddRect(&f.plan.sources[0], -0.5, -0.5, 40.5, 23.5, id, q0_top);
  AddRect(&f.plan.sources[0], -0.5, 23.5, 40.5, 47.5, id, q0_bottom);
  AddRect(&f.plan.sources[1], 20.5, -0.5, 63.5, 47.5, id, q1);
  return f;
}

cv::Vec3b Colour(const cv::Mat& bgra, int x, int y) {
  const cv::Vec4b p = Px(bgra, x, y);
  return {p[0], p[1], p[2]};
}

TEST_P(RendererTest, BestQualityWinsPerTriangleAndOthersFillGaps) {
  // Top half: source 0 is better (3 > 2); bottom half: source 1 (0.5 < 2).
  TwoSourceFixture f = MakeOverlap(group, 3.0f, 0.5f, 2.0f);
  Renderer renderer(*context);
  RenderOptions options;
  options.composition = Composition::kBestQuality;
  const cv::Mat out = renderer.Render(f.plan, *f.textures, options).bgra;
  EXPECT_EQ(Colour(out, 10, 10), kBlue) << "only source 0";
  EXPECT_EQ(Colour(out, 10, 40), kBlue) << "only source 0, although worse";
  EXPECT_EQ(Colour(out, 30, 10), kBlue) << "overlap, source 0 better";
  EXPECT_EQ(Colour(out, 30, 40), kGreen) << "overlap, source 1 better";
  EXPECT_EQ(Colour(out, 55, 10), kGreen) << "only source 1";
  EXPECT_EQ(Px(out, 30, 10)[3], 255);
  EXPECT_NO_THROW(CheckGlError("best quality"));
}

// The renderer reads back into the image of its last render only when the caller has let go of
// it: an image a caller keeps is never overwritten by a later render (of another plan here: one
// source instead of two), and a released one is reused.
TEST_P(RendererTest, AKeptImageIsNeverOverwrittenByTheNextRender) {
  TwoSourceFixture f = MakeOverlap(group, 3.0f, 0.5f, 2.0f);
  RenderPlan only_green = f.plan;
  only_green.sources.erase(only_green.sources.begin());
  Renderer renderer(*context);
  RenderOptions options;
  options.composition = Composition::kBestQuality;
  const cv::Mat kept = renderer.Render(f.plan, *f.textures, options).bgra;
  const cv::Mat before = kept.clone();
  cv::Mat second = renderer.Render(only_green, *f.textures, options).bgra;
  EXPECT_NE(second.data, kept.data);
  EXPECT_EQ(cv::norm(kept, before, cv::NORM_INF), 0.0) << "the kept image changed";
  EXPECT_EQ(Colour(second, 10, 10), cv::Vec3b(0, 0, 0)) << "source 0 is not in that plan";
  EXPECT_EQ(Colour(second, 55, 10), kGreen);
  const std::uint8_t* released = second.data;
  second.release();
  const cv::Mat third = renderer.Render(f.plan, *f.textures, options).bgra;
  EXPECT_EQ(third.data, released) << "a released image is read back into again";
  EXPECT_EQ(cv::norm(third, before, cv::NORM_INF), 0.0) << "the same plan, the same image";
}

TEST_P(RendererTest, BestQualityFillsTheAntialiasedEdgeOfTheBestSource) {
  // Source 0 (blue, better) ends at x = 20.0, through the centres of column 20; source 1 (green)
  // covers everything. Column 20 is half blue, half green per sample, and fully opaque.
  TwoSourceFixture f = MakeOverlap(group, 1.0f, 1.0f, 1.0f);
  f.plan.sources[0].triangles.clear();
  f.plan.sources[1].triangles.clear();
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  AddRect(&f.plan.sources[0], -0.5, -0.5, 20.0, 47.5, id, 2.0f);
  AddRect(&f.plan.sources[1], -0.5, -0.5, 63.5, 47.5, id, 1.0f);
  Renderer renderer(*context);
  RenderOptions best;
  best.composition = Composition::kBestQuality;
  const cv::Mat out = renderer.Render(f.plan, *f.textures, best).bgra;
  EXPECT_EQ(Colour(out, 19, 20), kBlue);
  EXPECT_EQ(Colour(out, 21, 20), kGreen);
  const cv::Vec4b seam = Px(out, 20, 20);
  EXPECT_EQ(seam[3], 255) << "no transparent seam between sources";
  EXPECT_GT(seam[0], 40);
  EXPECT_GT(seam[1], 40);
  EXPECT_EQ(int(seam[0]) + int(seam[1]), 200) << "samples split between the two colours";
}

TEST_P(RendererTest, SourcePriorityRanksWholeSourcesByMeanQuality) {
  // Mean quality of source 0 = (3 + 0.5) / 2 = 1.75 < 2: source 1 wins all of the overlap.
  TwoSourceFixture f = MakeOverlap(group, 3.0f, 0.5f, 2.0f);
  Renderer renderer(*context);
  RenderOptions options;
  options.composition = Composition::kSourcePriority;
  const cv::Mat out = renderer.Render(f.plan, *f.textures, options).bgra;
  EXPECT_EQ(Colour(out, 10, 10), kBlue);
  EXPECT_EQ(Colour(out, 30, 10), kGreen);
  EXPECT_EQ(Colour(out, 30, 40), kGreen);
  EXPECT_EQ(Colour(out, 55, 10), kGreen);

  // Raise source 0 above source 1: now it wins the whole overlap.
  TwoSourceFixture g = MakeOverlap(group, 3.0f, 2.5f, 2.0f);
  const cv::Mat out2 = renderer.Render(g.plan, *g.textures, options).bgra;
  EXPECT_EQ(Colour(out2, 30, 10), kBlue);
  EXPECT_EQ(Colour(out2, 30, 40), kBlue);
  EXPECT_EQ(Colour(out2, 55, 40), kGreen) << "source 1 still fills where source 0 is absent";
  EXPECT_NO_THROW(CheckGlError("priority"));
}

TEST_P(RendererTest, BlendAveragesByQuality) {
  TwoSourceFixture f = MakeOverlap(group, 1.0f, 1.0f, 3.0f);
  Renderer renderer(*context);
  RenderOptions options;
  options.composition = Composition::kBlend;
  const cv::Mat out = renderer.Render(f.plan, *f.textures, options).bgra;
  // (1 * blue + 3 * green) / 4 = (50, 150, 0).
  const cv::Vec4b p = Px(out, 30, 20);
  EXPECT_NEAR(p[0], 50, 1);
  EXPECT_NEAR(p[1], 150, 1);
  EXPECT_EQ(p[2], 0);
  EXPECT_EQ(p[3], 255);
  EXPECT_EQ(Colour(out, 10, 20), kBlue);
  EXPECT_EQ(Colour(out, 55, 20), kGreen);
}

TEST_P(RendererTest, PainterOrderWithinASourceBeatsQuality) {
  // One source, two triangles over the same pixels: the first maps to the red left half of the
  // texture, the second to the blue right half. The later one must be on top even though the
  // first has the higher quality.
  cv::Mat tex(48, 64, CV_8UC3, cv::Scalar(0, 0, 255));
  tex.colRange(32, 64).setTo(cv::Scalar(255, 0, 0));
  auto textures = SceneTextures::Upload(group, {tex});
  RenderPlan plan;
  plan.width = 20;
  plan.height = 20;
  plan.sources.push_back({0, {}});
  AddRect(&plan.sources[0], -0.5, -0.5, 19.5, 19.5, Translation(5, 5), 10.0f);  // red
  AddRect(&plan.sources[0], -0.5, -0.5, 19.5, 19.5, Translation(40, 5), 0.1f);  // blue
  Renderer renderer(*context);
  // Alone, and (below) with a second source whose quality lies between the two triangles'.
  for (Composition c :
       {Composition::kBestQuality, Composition::kBlend, Composition::kSourcePriority}) {
    SCOPED_TRACE(CompositionName(c));
    RenderOptions options;
    options.composition = c;
    const cv::Mat out = renderer.Render(plan, *textures, options).bgra;
    EXPECT_EQ(Px(out, 10, 10), cv::Vec4b(255, 0, 0, 255));
    EXPECT_EQ(Px(out, 0, 19), cv::Vec4b(255, 0, 0, 255));
  }
  // Source 1 (green, quality 5) over the same pixels. kBestQuality compares it with source 0's
  // topmost triangle (blue, 0.1), not with the hidden red one (10): green wins. kSourcePriority
  // ranks source 0 first (mean (10 + 0.1) / 2 > 5): its painter's result, blue, wins.
  auto two = SceneTextures::Upload(group, {tex, cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 255, 0))});
  plan.sources.push_back({1, {}});
  AddRect(&plan.sources[1], -0.5, -0.5, 19.5, 19.5, Eigen::Matrix3d::Identity(), 5.0f);
  RenderOptions best, priority;
  best.composition = Composition::kBestQuality;
  priority.composition = Composition::kSourcePriority;
  EXPECT_EQ(Px(renderer.Render(plan, *two, best).bgra, 10, 10), cv::Vec4b(0, 255, 0, 255));
  EXPECT_EQ(Px(renderer.Render(plan, *two, priority).bgra, 10, 10), cv::Vec4b(255, 0, 0, 255));
  // kBlend averages source 0's topmost (blue, 0.1) with green (5), not the hidden red (10):
  // (0.1 * blue + 5 * green) / 5.1.
  RenderOptions blend;
  blend.composition = Composition::kBlend;
  const cv::Vec4b p = Px(renderer.Render(plan, *two, blend).bgra, 10, 10);
  EXPECT_NEAR(p[0], 0.1 / 5.1 * 255, 1.5);
  EXPECT_NEAR(p[1], 5.0 / 5.1 * 255, 1.5);
  EXPECT_EQ(p[2], 0);
  EXPECT_EQ(p[3], 255);
}

TEST_P(RendererTest, UncoveredPixelsAreTransparentAndEdgesAntialiased) {
  cv::Mat tex(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
  auto textures = SceneTextures::Upload(group, {tex});
  RenderPlan plan;
  plan.width = 64;
  plan.height = 48;
  plan.sources.push_back({0, {}});
  // A vertical edge through the pixel centres of column 20: MSAA covers about half of them.
  AddRect(&plan.sources[0], 5.5, 5.5, 20.0, 40.5, Eigen::Matrix3d::Identity());
  Renderer renderer(*context);
  const cv::Mat msaa = renderer.Render(plan, *textures).bgra;  // Default options: MSAA on.
  EXPECT_EQ(Px(msaa, 2, 2), cv::Vec4b(0, 0, 0, 0));
  EXPECT_EQ(Px(msaa, 10, 10), cv::Vec4b(90, 90, 90, 255));
  const cv::Vec4b edge = Px(msaa, 20, 20);
  EXPECT_GT(edge[3], 64);
  EXPECT_LT(edge[3], 192);
  EXPECT_EQ(edge[0], 90) << "straight alpha: colour not darkened by coverage";
  RenderOptions no_msaa;
  no_msaa.msaa_samples = 1;
  const cv::Mat single = renderer.Render(plan, *textures, no_msaa).bgra;
  const uchar a = Px(single, 20, 20)[3];
  EXPECT_TRUE(a == 0 || a == 255) << int(a);
}

TEST_P(RendererTest, SamplingDensityPrefersTheSourceWithMoreResolution) {
  // Both sources see the same pixels with the same plan quality; source 0 is a 2x magnification
  // (src = dst / 2: a quarter of a source pixel per novel pixel), source 1 is 1:1.
  cv::Mat a(24, 32, CV_8UC3, cv::Scalar(kBlue[0], kBlue[1], kBlue[2]));
  cv::Mat b(48, 64, CV_8UC3, cv::Scalar(kGreen[0], kGreen[1], kGreen[2]));
  auto textures = SceneTextures::Upload(group, {a, b});
  RenderPlan plan;
  plan.width = 64;
  plan.height = 48;
  plan.sources = {{0, {}}, {1, {}}};
  Eigen::Matrix3d half = Eigen::Matrix3d::Identity();
  half(0, 0) = half(1, 1) = 0.5;
  half(0, 2) = half(1, 2) = -0.25;  // Pixel centres: src = (dst + 0.5) / 2 - 0.5.
  AddFullFrame(&plan.sources[0], 64, 48, half);
  AddFullFrame(&plan.sources[1], 64, 48, Eigen::Matrix3d::Identity());
  Renderer renderer(*context);
  RenderOptions options;
  options.composition = Composition::kBestQuality;
  EXPECT_EQ(Colour(renderer.Render(plan, *textures, options).bgra, 30, 20), kGreen);
  options.weight_by_sampling = false;  // Tie: plan order decides.
  EXPECT_EQ(Colour(renderer.Render(plan, *textures, options).bgra, 30, 20), kBlue);
}

// --- Texture filtering --------------------------------------------------------------------------

double RmsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  return std::sqrt(cv::mean((fa - fb).mul(fa - fb))[0]);
}

// Why mipmaps: under minification, bilinear lookups alias. Against the ideal (the area average of
// each novel pixel's footprint, cv::INTER_AREA), on white noise where aliasing is worst.
TEST_P(RendererTest, MipmapsRemoveMinificationAliasing) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE("seed " + std::to_string(sv::testing::TestSeed()));
  cv::Mat noise(256, 256, CV_8UC1);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      noise.at<uchar>(y, x) = static_cast<uchar>(u(rng));
  auto textures = SceneTextures::Upload(group, {noise});
  Renderer renderer(*context);

  auto render = [&](double sx, double sy, TextureFilter filter) {
    RenderPlan plan;
    plan.width = static_cast<int>(256 / sx);
    plan.height = static_cast<int>(256 / sy);
    Eigen::Matrix3d h = Eigen::Matrix3d::Identity();  // Pixel footprints tile the source.
    h(0, 0) = sx, h(0, 2) = (sx - 1) / 2;
    h(1, 1) = sy, h(1, 2) = (sy - 1) / 2;
    plan.sources.push_back({0, {}});
    AddFullFrame(&plan.sources[0], plan.width, plan.height, h);
    RenderOptions options;
    options.filter = filter;
    cv::Mat grey;
    cv::extractChannel(renderer.Render(plan, *textures, options).bgra, grey, 0);
    cv::Mat ideal;
    cv::resize(noise, ideal, {plan.width, plan.height}, 0, 0, cv::INTER_AREA);
    return RmsDiff(grey, ideal);
  };
  // Uniform 4x minification. Bilinear takes the 2x2 centre of each 4x4 footprint: expected RMS
  // error sigma * sqrt(3/16) ~ 32 for sigma = 74; the level-2 mip texel is the footprint's mean.
  const double bilinear = render(4, 4, TextureFilter::kBilinear);
  const double trilinear = render(4, 4, TextureFilter::kTrilinear);
  // 4x in x only (foreshortening): isotropic mipmapping must pick level 2 and blurs y as well.
  const double bilinear_x = render(4, 1, TextureFilter::kBilinear);
  const double trilinear_x = render(4, 1, TextureFilter::kTrilinear);
  const double anisotropic_x = render(4, 1, TextureFilter::kAnisotropic);
  std::cout << "[ FILTER  ] RMS vs area average: 4x4 bilinear " << bilinear << ", trilinear "
            << trilinear << "; 4x1 bilinear " << bilinear_x << ", trilinear " << trilinear_x
            << ", anisotropic " << anisotropic_x << " (max anisotropy "
            << context->info().max_anisotropy << ")\n";
  EXPECT_NEAR(bilinear, 73.9 * std::sqrt(3.0 / 16), 4.0);
  EXPECT_LT(trilinear, 0.25 * bilinear);
  if (context->info().max_anisotropy >= 4.0f) {
    EXPECT_LT(anisotropic_x, std::min(bilinear_x, trilinear_x));
  }
}

// kAuto: anisotropic on GPUs; trilinear on software rasterizers, whose anisotropic filter blurs
// even a 1:1 mapping (why auto avoids it there; this test notices if that changes).
TEST_P(RendererTest, AutoFilterAvoidsSoftwareAnisotropicBlur) {
  cv::Mat source = cv::Mat::zeros(32, 32, CV_8UC1);
  source.at<uchar>(16, 16) = 255;
  auto textures = SceneTextures::Upload(group, {source});
  Renderer renderer(*context);
  RenderPlan plan;
  plan.width = plan.height = 32;
  plan.sources.push_back({0, {}});
  AddFullFrame(&plan.sources[0], 32, 32, Eigen::Matrix3d::Identity());
  RenderOptions options;
  const RenderResult automatic = renderer.Render(plan, *textures, options);
  options.filter = TextureFilter::kAnisotropic;
  const RenderResult aniso = renderer.Render(plan, *textures, options);
  cv::Mat a, b;
  cv::extractChannel(automatic.bgra, a, 0);
  cv::extractChannel(aniso.bgra, b, 0);
  const bool software = context->info().software;
  EXPECT_EQ(automatic.stats.filter,
            software ? TextureFilter::kTrilinear : TextureFilter::kAnisotropic);
  EXPECT_EQ(cv::countNonZero(a), 1) << "auto is exact at 1:1";
  std::cout << "[ FILTER  ] anisotropic at 1:1 lights " << cv::countNonZero(b) << " pixels (peak "
            << int(b.at<uchar>(16, 16)) << ") on " << context->info().renderer << "\n";
  if (software) {
    EXPECT_GT(cv::countNonZero(b), 1)
        << "llvmpipe's anisotropic filter got exact: reconsider kAuto";
  }
}

// --- Coverage counts and input errors
// -------------------------------------------------------------

TEST_P(RendererTest, CoverageCountsCountSharedEdgesOnce) {
  RenderPlan plan;
  plan.width = 40;
  plan.height = 30;
  plan.sources = {{0, {}}, {1, {}}};
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  AddRect(&plan.sources[0], 4.5, 4.5, 20.5, 20.5, id);    // Two triangles sharing the diagonal.
  AddRect(&plan.sources[0], 10.5, 10.5, 14.5, 14.5, id);  // Overlaps 4x4 = 16 pixels.
  AddRect(&plan.sources[1], 0.0, 0.0, 5.0, 5.0, id);
  Renderer renderer(*context);
  const std::vector<cv::Mat> counts = renderer.CoverageCounts(plan);
  ASSERT_EQ(counts.size(), 2u);
  EXPECT_EQ(cv::countNonZero(counts[0] == 1), 16 * 16 - 16);
  EXPECT_EQ(cv::countNonZero(counts[0] == 2), 16);
  EXPECT_EQ(cv::countNonZero(counts[0] > 2), 0);
  EXPECT_EQ(cv::countNonZero(counts[1]), 25) << "pixel centres 0..4 in x and y";
  EXPECT_NO_THROW(CheckGlError("coverage"));
}

TEST_P(RendererTest, RefusesPlansItCannotDraw) {
  cv::Mat tex(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  auto textures = SceneTextures::Upload(group, {tex});
  Renderer renderer(*context);
  RenderPlan plan;
  plan.width = 0;
  plan.height = 10;
  EXPECT_THROW(renderer.Render(plan, *textures), InputError);
  plan.width = 10;
  plan.sources.push_back({3, {}});
  AddFullFrame(&plan.sources[0], 10, 10, Eigen::Matrix3d::Identity());
  EXPECT_THROW(renderer.Render(plan, *textures), InputError) << "view 3 has no texture";
  plan.sources.assign(kMaxSources, plan.sources[0]);
  for (auto& s : plan.sources)
    s.view = 0;
  for (Composition c :
       {Composition::kBlend, Composition::kBestQuality, Composition::kSourcePriority}) {
    RenderOptions options;
    options.composition = c;
    EXPECT_NO_THROW(renderer.Render(plan, *textures, options)) << CompositionName(c);
  }
  plan.sources.assign(kMaxSources + 1, plan.sources[0]);
  EXPECT_THROW(renderer.Render(plan, *textures), InputError);

  // A triangle crossing the source's line at infinity is skipped, not drawn inside out.
  RenderPlan horizon;
  horizon.width = horizon.height = 10;
  horizon.sources.push_back({0, {}});
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(2, 0) = -0.2;  // w = 1 - 0.2 x: zero at x = 5.
  horizon.sources[0].triangles.push_back(MakeTriangle({0, 0}, {9, 0}, {0, 9}, h));
  const RenderResult r = renderer.Render(horizon, *textures);
  EXPECT_EQ(r.stats.triangles_skipped, 1);
  EXPECT_EQ(r.stats.triangles_drawn, 0);

  // Textures of another share group.
  auto other_group = GlShareGroup::Create({GetParam(), -1});
  auto other = SceneTextures::Upload(other_group, {tex});
  plan.sources.resize(1);
  EXPECT_THROW(renderer.Render(plan, *other), std::logic_error);
  EXPECT_NO_THROW(CheckGlError("after refusals"));
}

TEST_P(RendererTest, UploadRefusesBadImages) {
  EXPECT_THROW(SceneTextures::Upload(group, {cv::Mat()}), InputError);
  EXPECT_THROW(SceneTextures::Upload(group, {cv::Mat(4, 4, CV_16UC1, cv::Scalar(0))}), InputError);
  const int too_big = context->info().max_texture_size + 1;
  EXPECT_THROW(SceneTextures::Upload(group, {cv::Mat(1, too_big, CV_8UC1, cv::Scalar(0))}),
               InputError);
  // A region of interest (non-contiguous rows) uploads correctly.
  cv::Mat big(20, 30, CV_8UC3, cv::Scalar(0, 0, 0));
  big(cv::Rect(5, 5, 10, 8)).setTo(cv::Scalar(7, 8, 9));
  auto textures = SceneTextures::Upload(group, {big(cv::Rect(5, 5, 10, 8))});
  EXPECT_EQ(textures->view(0).width, 10);
  RenderPlan plan;
  plan.width = 10;
  plan.height = 8;
  plan.sources.push_back({0, {}});
  AddFullFrame(&plan.sources[0], 10, 8, Eigen::Matrix3d::Identity());
  Renderer renderer(*context);
  const cv::Mat out = renderer.Render(plan, *textures).bgra;
  EXPECT_EQ(MaxAbsDiff(out, cv::Mat(8, 10, CV_8UC4, cv::Scalar(7, 8, 9, 255)), {}), 0.0);
  EXPECT_EQ(Px(out, 0, 0), cv::Vec4b(7, 8, 9, 255));
  EXPECT_EQ(Px(out, 9, 7), cv::Vec4b(7, 8, 9, 255));
}

TEST_P(RendererTest, UploadsEveryViewOfAScene) {
  Scene scene;
  scene.views.resize(2);
  scene.views[0].pixels = cv::Mat(12, 16, CV_8UC1, cv::Scalar(33));
  scene.views[1].pixels = cv::Mat(10, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  auto textures = SceneTextures::Upload(group, scene);
  ASSERT_EQ(textures->size(), 2u);
  EXPECT_EQ(textures->view(0).channels, 1);
  EXPECT_EQ(textures->view(1).width, 20);
  EXPECT_EQ(textures->view(1).height, 10);
  EXPECT_THROW(textures->view(2), InputError);
  // 16x12 grey (1 byte) and 20x10 colour (4 bytes), each plus a third for the mip chain.
  EXPECT_EQ(textures->gl_bytes(), static_cast<size_t>(16 * 12 * 4 / 3) + 20 * 10 * 4 * 4 / 3);
  RenderPlan plan;
  plan.width = 8;
  plan.height = 8;
  plan.sources = {{0, {}}, {1, {}}};
  AddRect(&plan.sources[0], -0.5, -0.5, 3.5, 7.5, Eigen::Matrix3d::Identity());
  AddRect(&plan.sources[1], 3.5, -0.5, 7.5, 7.5, Eigen::Matrix3d::Identity());
  Renderer renderer(*context);
  const cv::Mat out = renderer.Render(plan, *textures).bgra;
  EXPECT_EQ(Px(out, 1, 4), cv::Vec4b(33, 33, 33, 255)) << "grey view read as g, g, g";
  EXPECT_EQ(Px(out, 6, 4), cv::Vec4b(1, 2, 3, 255)) << "colour view keeps its byte order";
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererTest,
                         ::testing::Values(GlBackend::kEgl, GlBackend::kOsmesa),
                         testing::BackendParamName);

}  // namespace
}  // namespace sv::render
