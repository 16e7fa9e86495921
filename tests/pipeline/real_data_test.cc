// Merton College I (real photographs, VGG): view index 1 rendered from views 0 and 2 with a random
// half of the points seen in all three views as seeds, compared with the real photo of view 1:
// grey-level PSNR inside the convex hull of the shared points in view 1, against the baselines of
// ../shared/data/README.md (the piecewise-affine oracle on TRUE corners, 22.9 dB, is also
// recomputed and printed on the same hull), and the render must cover >= 95% of it. Through the
// user's path: `sparseview import vgg [--densify-views 0,2]`, the scene loader, the pipeline.
// Skipped when the data are absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/mesh/tessellation.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/synth/reference_warp.h"
#include "tests/render/gl_test_util.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

// The single-source oracle of ../shared/data/README.md: a piecewise-affine warp of the Delaunay
// mesh of the TRUE corner positions in the target (points the target shares with `src`, as
// detected) from view `src`. The Delaunay triangulation is the mesh module's (CGAL, no
// constraints), which covers the whole hull (cv::Subdiv2D leaves out slivers on the hull's border,
// which read as black and cost the oracle 0.9 dB). Pixels outside every triangle stay 0 and
// `covered` says where it painted.
cv::Mat PiecewiseAffineOracle(const Scene& scene, int src, int target, cv::Mat* covered) {
  const SceneView& t = scene.views[size_t(target)];
  const SceneView& s = scene.views[size_t(src)];
  std::map<PointId, cv::Point2f> in_src;
  for (const ViewPoint& p : s.points)
    if (!p.guided) in_src[p.id] = cv::Point2f(float(p.x), float(p.y));
  SceneView shared;
  shared.width = t.width;
  shared.height = t.height;
  for (const ViewPoint& p : t.points)
    if (!p.guided && in_src.count(p.id)) shared.points.push_back(p);
  const mesh::ViewTessellation tess = mesh::TessellateView(shared, target);
  cv::Mat grey_src, out(t.height, t.width, CV_8U, cv::Scalar(0));
  *covered = cv::Mat(t.height, t.width, CV_8U, cv::Scalar(0));
  cv::cvtColor(s.pixels, grey_src, cv::COLOR_BGR2GRAY);
  for (const mesh::TessTriangle& tri : tess.triangles) {
    std::array<cv::Point2f, 3> dst, from;
    for (int k = 0; k < 3; ++k) {
      const mesh::TessVertex& v = tess.vertices[size_t(tri.v[size_t(k)])];
      dst[size_t(k)] = cv::Point2f(float(v.x_in_src.x()), float(v.x_in_src.y()));
      from[size_t(k)] = in_src.at(v.id);
    }
    const cv::Mat A = cv::getAffineTransform(dst.data(), from.data());  // target -> source
    cv::Mat warped;
    cv::warpAffine(grey_src, warped, A, out.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
    cv::Mat tri_mask(out.size(), CV_8U, cv::Scalar(0));
    std::vector<cv::Point> poly;
    for (const auto& p : dst)
      poly.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(tri_mask, poly, cv::Scalar(255));
    warped.copyTo(out, tri_mask);
    covered->setTo(255, tri_mask);
  }
  return out;
}

struct MertonRender {
  double psnr = 0.0;          // Grey PSNR inside the hull, uncovered pixels black.
  double psnr_covered = 0.0;  // Over the covered part of the hull.
  double coverage = 0.0;
  double oracle_psnr = 0.0;      // The README's oracle recomputed on the same hull ...
  double oracle_own_psnr = 0.0;  // ... and over its own mesh (the README's 22.9 dB).
  TriangleCounts counts;
  size_t seeds = 0;
};

// Imports Merton with `sparseview import vgg DIR --out ... [extra]`, renders view 1 from views 0
// and 2 with a random half of the points seen in all three (as the data README defines them) as
// seeds, and scores it against the real photo of view 1.
MertonRender RenderView1(const std::filesystem::path& dir, const std::vector<std::string>& extra) {
  MertonRender r;
  testing::TempDir tmp;
  const auto scene_dir = tmp.path() / "merton";
  std::vector<std::string> args = {"import", "vgg", dir.string(), "--out", scene_dir.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto imported = testing::RunCli(args);
  EXPECT_EQ(imported.exit_code, 0) << imported.err;
  const Scene scene = LoadScene(scene_dir);
  EXPECT_EQ(scene.views.size(), 3u);
  const ScenePrecomputation pre = PrecomputeScene(scene);

  const SceneView& target = scene.views[1];
  // The shared points of the data (seen in all three views as detected, not as matched by the
  // densifying step): the seeds are drawn from them and their hull is the scored region.
  std::vector<ViewPoint> all3;
  auto detected_in = [&](int v, PointId id) {
    const auto i = scene.views[size_t(v)].FindPoint(id);
    return i && !scene.views[size_t(v)].points[*i].guided;
  };
  for (const ViewPoint& p : target.points)
    if (!p.guided && detected_in(0, p.id) && detected_in(2, p.id)) all3.push_back(p);
  EXPECT_EQ(all3.size(), 241u);  // The data README's count.
  auto rng = testing::TestRng();
  std::shuffle(all3.begin(), all3.end(), rng);
  nlohmann::json seeds = nlohmann::json::array();
  for (size_t k = 0; k < all3.size() / 2; ++k)
    seeds.push_back({{"id", all3[k].id}, {"x", all3[k].x}, {"y", all3[k].y}});
  r.seeds = seeds.size();
  // View 1 withheld: its own points place nothing in the sources' meshes.
  const nlohmann::json doc = {{"width", target.width},
                              {"height", target.height},
                              {"seeds", seeds},
                              {"sources", {0, 2}},
                              {"withhold", {1}}};
  const NovelViewPlan plan = PlanNovelView(scene, pre, doc);
  EXPECT_EQ(plan.transfer.views, (std::vector<int>{0, 2}));
  r.counts = plan.plan.counts;

  std::shared_ptr<render::GlShareGroup> group = render::GlShareGroup::Create();
  const auto textures = render::SceneTextures::Upload(group, scene);
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  NovelViewOutputOptions out;
  out.encode_image = false;
  const RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);

  // The convex hull of the shared points in the target view: the region the two sources can
  // transfer.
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
  r.coverage = double(cv::countNonZero(covered)) / cv::countNonZero(mask);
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
  r.psnr = synth::Psnr(grey_render, grey_photo, mask);
  r.psnr_covered = synth::Psnr(grey_render, grey_photo, covered);
  if (const char* keep = std::getenv("SPARSEVIEW_KEEP_RENDER")) {
    // Debugging aid: render | photo | 3 x |difference| (grey) inside the hull.
    cv::Mat diff, row, masked(mask.size(), CV_8U, cv::Scalar(0));
    cv::absdiff(grey_render, grey_photo, diff);
    diff *= 3;
    diff.copyTo(masked, mask);
    cv::hconcat(std::vector<cv::Mat>{grey_render, grey_photo, masked}, row);
    cv::imwrite(keep, row);
  }
  // The README's oracle on the same mask: a piecewise-affine warp of view 0 onto the TRUE corner
  // positions of view 1 (Delaunay of every point the two share as detected).
  cv::Mat oracle_covered;
  const cv::Mat oracle = PiecewiseAffineOracle(scene, 0, 1, &oracle_covered);
  r.oracle_psnr = synth::Psnr(oracle, grey_photo, mask);
  r.oracle_own_psnr = synth::Psnr(oracle, grey_photo, oracle_covered);
  return r;
}

// The renderer issue's line: with the scene densified by guided matching among the two source
// views only (view 1, the one rendered, takes no part), the render beats the single-source oracle
// of ../shared/data/README.md, 22.9 dB, and covers >= 95% of the hull.
TEST(MertonRender, View1FromViews0And2BeatsTheSingleSourceOracle) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  const MertonRender r = RenderView1(dir, {"--densify-views", "0,2"});
  std::printf(
      "[merton] densified among views 0 and 2; view 1 from 0 and 2, %zu seeds: grey PSNR %.2f dB "
      "in the hull (%.2f over the covered part), coverage %.4f; triangles drawn %d of %d, culled "
      "%d, invalid %d; the README oracle recomputed: %.2f dB over its own mesh (README: 22.9), "
      "%.2f dB on this hull\n",
      r.seeds, r.psnr, r.psnr_covered, r.coverage, r.counts.drawn, r.counts.total,
      r.counts.culled_backfacing, r.counts.invalid, r.oracle_own_psnr, r.oracle_psnr);
  constexpr double kReadmeOracleDb = 22.9;
  EXPECT_GT(r.psnr, kReadmeOracleDb);
  EXPECT_GE(r.coverage, 0.95);
}

// Without densifying, the mesh has only the points the data match in views 0 and 2: still far
// above the README's non-oracle baselines (the photo unwarped 13.5-13.8 dB, one global homography
// 12.0-14.8 dB).
TEST(MertonRender, UndensifiedSceneBeatsTheNonOracleBaselines) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  const MertonRender r = RenderView1(dir, {});
  std::printf(
      "[merton] as imported; view 1 from 0 and 2, %zu seeds: grey PSNR %.2f dB in the hull, "
      "coverage %.4f; triangles drawn %d of %d\n",
      r.seeds, r.psnr, r.coverage, r.counts.drawn, r.counts.total);
  EXPECT_GT(r.psnr, 14.8);
  EXPECT_GE(r.coverage, 0.95);
}

}  // namespace
}  // namespace sv
