// Merton College I (real photographs, VGG): view index 1 rendered from views 0 and 2 with a random
// half of the points seen in all three views as seeds, compared with the real photo of view 1:
// grey-level PSNR inside the convex hull of the shared points in view 1 must beat the single-source
// oracle of ../shared/data/README.md (a piecewise-affine Delaunay warp onto the TRUE corner
// positions: 22.9 dB), and the render must cover >= 95% of that hull. Through the user's path:
// `sparseview import vgg`, then the scene loader, then the pipeline. Skipped when the data are
// absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/synth/reference_warp.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

TEST(MertonRender, View1FromViews0And2BeatsTheSingleSourceOracle) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  testing::TempDir tmp;
  const auto scene_dir = tmp.path() / "merton";
  const auto imported = testing::RunCli({"import", "vgg", dir.string(), "--out", scene_dir.string()});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  const Scene scene = LoadScene(scene_dir);
  ASSERT_EQ(scene.views.size(), 3u);
  const ScenePrecomputation pre = PrecomputeScene(scene);

  const SceneView& target = scene.views[1];
  std::vector<ViewPoint> all3;
  for (const ViewPoint& p : target.points)
    if (pre.geometry.views[0].Find(p.id) && pre.geometry.views[2].Find(p.id)) all3.push_back(p);
  ASSERT_GT(all3.size(), 200u);
  auto rng = testing::TestRng();
  std::shuffle(all3.begin(), all3.end(), rng);
  nlohmann::json seeds = nlohmann::json::array();
  for (size_t k = 0; k < all3.size() / 2; ++k)
    seeds.push_back({{"id", all3[k].id}, {"x", all3[k].x}, {"y", all3[k].y}});
  const nlohmann::json doc = {
      {"width", target.width}, {"height", target.height}, {"seeds", seeds}, {"sources", {0, 2}}};
  const NovelViewPlan plan = PlanNovelView(scene, pre, doc);
  EXPECT_EQ(plan.transfer.views, (std::vector<int>{0, 2}));

  std::shared_ptr<render::GlShareGroup> group;
  try {
    group = render::GlShareGroup::Create();
  } catch (const render::GlUnavailableError& e) {
    GTEST_SKIP() << "no GL context: " << e.what();
  }
  const auto textures = render::SceneTextures::Upload(group, scene);
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  NovelViewOutputOptions out;
  out.encode_image = false;
  const RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);

  // The convex hull of the shared points (seen in all three views, seeds and scored ones), in the
  // target view: the region the two sources can transfer. (Points that view 1 shares with only
  // one of the sources cannot be transferred from views 0 and 2.)
  std::vector<cv::Point2f> pts;
  for (const ViewPoint& p : all3)
    pts.emplace_back(float(p.x), float(p.y));
  std::vector<cv::Point> hull;
  std::vector<cv::Point2f> hullf;
  cv::convexHull(pts, hullf);
  for (const auto& p : hullf)
    hull.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::Mat mask(target.height, target.width, CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));

  std::vector<cv::Mat> ch;
  cv::split(img.bgra, ch);
  const cv::Mat covered = mask & (ch[3] > 0);
  const double coverage = double(cv::countNonZero(covered)) / cv::countNonZero(mask);
  cv::Mat grey_render, grey_photo, bgr;
  cv::cvtColor(img.bgra, bgr, cv::COLOR_BGRA2BGR);
  cv::cvtColor(bgr, grey_render, cv::COLOR_BGR2GRAY);
  const cv::Mat& photo = target.pixels;
  if (photo.channels() == 3) {
    cv::cvtColor(photo, grey_photo, cv::COLOR_BGR2GRAY);
  } else {
    grey_photo = photo;
  }
  // Uncovered pixels inside the hull count as black: a gap is an error, not a free pass.
  grey_render.setTo(0, ch[3] == 0);
  const double psnr = synth::Psnr(grey_render, grey_photo, mask);
  const double psnr_covered = synth::Psnr(grey_render, grey_photo, covered);
  std::printf(
      "[merton] view 1 from 0 and 2, %zu seeds: grey PSNR %.2f dB in the hull (%.2f dB over the "
      "covered part), coverage %.4f; triangles drawn %d of %d, culled %d, T-junctions %d\n",
      seeds.size(), psnr, psnr_covered, coverage, plan.plan.counts.drawn, plan.plan.counts.total,
      plan.plan.counts.culled_backfacing, plan.plan.counts.tjunctions);
  if (const char* keep = std::getenv("SPARSEVIEW_KEEP_RENDER")) cv::imwrite(keep, img.bgra);
  if (std::getenv("SV_EXPERIMENT")) {
    for (int d : {-1, 0, 2})
      for (auto comp : {render::Composition::kBestQuality, render::Composition::kBlend,
                        render::Composition::kSourcePriority})
        for (int msaa : {1, 4}) {
          if (comp != render::Composition::kBestQuality) continue;
          NovelViewOptions nv;
          if (d >= 0) nv.draw_sources = {d};
          const NovelViewPlan p2 = PlanNovelView(scene, pre, doc, nv);
          NovelViewOutputOptions o2;
          o2.encode_image = false;
          o2.render.composition = comp;
          o2.render.msaa_samples = 4;
          o2.render.filter = msaa == 1 ? render::TextureFilter::kBilinear : render::TextureFilter::kAuto;
          const RenderedNovelView i2 = RenderNovelView(renderer, *textures, p2, o2);
          std::vector<cv::Mat> c2;
          cv::split(i2.bgra, c2);
          cv::Mat b2, g2;
          cv::cvtColor(i2.bgra, b2, cv::COLOR_BGRA2BGR);
          cv::cvtColor(b2, g2, cv::COLOR_BGR2GRAY);
          g2.setTo(0, c2[3] == 0);
          std::printf("draw %d comp %s msaa %d: %.2f dB\n", d, render::CompositionName(comp), msaa,
                      synth::Psnr(g2, grey_photo, mask));
        }
  }
  EXPECT_GT(psnr, 22.9);
  EXPECT_GE(coverage, 0.95);
}

}  // namespace
}  // namespace sv
