// Merton College I from photos alone (issue 15): a scene imported from photos 0 and 2 only
// (`sparseview import photos`, no hand-made corners, matches or lines), the seeds of photo 1 -
// which the scene does not hold - from `sparseview seeds --photo`, and the render scored against
// photo 1 (grey PSNR, uncovered pixels black) over the hull of its hand-made points seen in all
// three views (the region and the measure of tests/pipeline's MertonRender, 23.2 dB with the
// hand-made correspondences); the same through the HTTP service (PUT of a tar of the two photos,
// the import job, POST .../seeds with photo 1, POST .../render). Skipped when the data are absent.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/synth/reference_warp.h"
#include "core/util/fs.h"
#include "core/vgg/vgg_import.h"
#include "tests/render/gl_test_util.h"
#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The hull of photo 1's hand-made points that the data see in all three views, in photo 1.
cv::Mat HandMadeHull(const fs::path& merton) {
  const vgg::ImportedScene vgg = vgg::ReadVggDirectory(merton);
  const Scene& s = vgg.scene;
  std::vector<cv::Point2f> pts;
  for (const ViewPoint& p : s.views[1].points)
    if (s.views[0].FindPoint(p.id) && s.views[2].FindPoint(p.id))
      pts.emplace_back(float(p.x), float(p.y));
  EXPECT_EQ(pts.size(), 241u);
  std::vector<cv::Point2f> hullf;
  cv::convexHull(pts, hullf);
  std::vector<cv::Point> hull;
  for (const auto& p : hullf)
    hull.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::Mat mask(s.views[1].height, s.views[1].width, CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  return mask;
}

struct Score {
  double psnr = 0.0;  // Uncovered hull pixels count as black.
  double psnr_covered = 0.0;
  double coverage = 0.0;
};

Score ScoreAgainstPhoto(const cv::Mat& bgra, const cv::Mat& photo, const cv::Mat& mask) {
  std::vector<cv::Mat> ch;
  cv::split(bgra, ch);
  cv::Mat bgr, grey, truth;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(photo, truth, cv::COLOR_BGR2GRAY);
  grey.setTo(0, ch[3] == 0);
  const cv::Mat covered = mask & (ch[3] > 0);
  Score s;
  s.coverage = double(cv::countNonZero(covered)) / cv::countNonZero(mask);
  s.psnr = synth::Psnr(grey, truth, mask);
  s.psnr_covered = synth::Psnr(grey, truth, covered);
  return s;
}

// Photos 0 and 2 (001.jpg, 003.jpg) in a directory of their own.
fs::path TwoPhotos(const fs::path& merton, const fs::path& dir) {
  fs::create_directories(dir);
  for (const char* name : {"001.jpg", "003.jpg"})
    fs::copy_file(merton / "images" / name, dir / name);
  return dir;
}

constexpr double kMinPsnrDb = 22.0;  // The bound (hand-made correspondences: 23.2 dB).

TEST(MertonFromPhotos, PhotosZeroAndTwoThenSeedsFromPhotoOne) {
  SV_REQUIRE_REAL_DATA(merton, "merton_college");
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  ::sv::testing::TempDir tmp;
  const fs::path photos = TwoPhotos(merton, tmp / "photos");
  const fs::path scene_dir = tmp / "scene", seeds_file = tmp / "seeds.json";
  auto r =
      ::sv::testing::RunCli({"import", "photos", photos.string(), "--out", scene_dir.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  r = ::sv::testing::RunCli({"seeds", scene_dir.string(), "--photo",
                             (merton / "images" / "002.jpg").string(), "--out",
                             seeds_file.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  const json seeds = json::parse(ReadFile(seeds_file));

  const Scene scene = LoadScene(scene_dir);
  const ScenePrecomputation pre = PrecomputeScene(scene);
  const NovelViewPlan plan = PlanNovelView(scene, pre, seeds);
  std::shared_ptr<render::GlShareGroup> group = render::GlShareGroup::Create();
  const auto textures = render::SceneTextures::Upload(group, scene);
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  NovelViewOutputOptions out;
  out.encode_image = false;
  const RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);
  const cv::Mat photo1 = cv::imread((merton / "images" / "002.jpg").string(), cv::IMREAD_COLOR);
  const Score s = ScoreAgainstPhoto(img.bgra, photo1, HandMadeHull(merton));
  std::printf(
      "[merton photos] %zu seeds from photo 1: grey PSNR %.2f dB in the hand-made hull (%.2f over "
      "the covered part), coverage %.4f; triangles drawn %d of %d\n",
      seeds["seeds"].size(), s.psnr, s.psnr_covered, s.coverage, plan.plan.counts.drawn,
      plan.plan.counts.total);
  if (const char* keep = std::getenv("SPARSEVIEW_KEEP_RENDER")) cv::imwrite(keep, img.bgra);
  EXPECT_GE(s.psnr, kMinPsnrDb);
  EXPECT_GE(s.coverage, 0.95);
}

TEST(MertonFromPhotos, TheSameThroughTheHttpService) {
  SV_REQUIRE_REAL_DATA(merton, "merton_college");
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  ::sv::testing::TempDir tmp;
  const fs::path photos = TwoPhotos(merton, tmp / "photos");
  ::sv::testing::ServerProcess server(tmp / "data", {.args = {"--no-demo"}});
  server.WaitLoaded();
  const int port = server.port();
  auto put = ::sv::testing::HttpRequest(port, "PUT", "/v1/scenes/merton-photos",
                                        ::sv::testing::TarOfDirectory(photos),
                                        {{"Content-Type", "application/x-tar"}}, 60.0);
  ASSERT_EQ(put.status, 202) << put.body;
  const std::string job_url = put.Header("location");
  ASSERT_EQ(job_url.rfind("/v1/jobs/", 0), 0u) << job_url;
  json job;
  const auto t0 = std::chrono::steady_clock::now();
  double last_progress = -1.0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(400)) {
    const auto g = server.Get(job_url);
    ASSERT_EQ(g.status, 200) << g.body;
    job = g.Json();
    EXPECT_GE(job["progress"].get<double>(), last_progress);  // Never goes back.
    last_progress = job["progress"].get<double>();
    if (job["state"] == "succeeded" || job["state"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_EQ(job["state"], "succeeded") << job.dump(1);
  EXPECT_EQ(job["progress"], 1.0);
  EXPECT_EQ(job["result"]["url"], "/v1/scenes/merton-photos");
  const auto list = server.Get("/v1/scenes").Json();
  ASSERT_EQ(list["scenes"].size(), 1u);
  EXPECT_EQ(list["scenes"][0]["name"], "merton-photos");

  const std::string photo1 = ReadFile(merton / "images" / "002.jpg");
  auto seeds = ::sv::testing::HttpRequest(port, "POST", "/v1/scenes/merton-photos/seeds", photo1,
                                          {{"Content-Type", "image/jpeg"}}, 120.0);
  ASSERT_EQ(seeds.status, 200) << seeds.body;
  json body = seeds.Json();
  body["format"] = "png";
  auto render =
      ::sv::testing::HttpRequest(port, "POST", "/v1/scenes/merton-photos/render", body.dump(),
                                 {{"Content-Type", "application/json"}}, 120.0);
  ASSERT_EQ(render.status, 200) << render.body;
  const cv::Mat bgra = cv::imdecode(cv::Mat(1, int(render.body.size()), CV_8U, render.body.data()),
                                    cv::IMREAD_UNCHANGED);
  ASSERT_EQ(bgra.type(), CV_8UC4);
  const Score s = ScoreAgainstPhoto(
      bgra, cv::imread((merton / "images" / "002.jpg").string(), cv::IMREAD_COLOR),
      HandMadeHull(merton));
  std::printf(
      "[merton photos http] %zu seeds: grey PSNR %.2f dB in the hand-made hull, coverage "
      "%.4f\n",
      body["seeds"].size(), s.psnr, s.coverage);
  EXPECT_GE(s.psnr, kMinPsnrDb);
  EXPECT_GE(s.coverage, 0.95);
}

}  // namespace
}  // namespace sv
