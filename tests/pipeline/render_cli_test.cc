// `sparseview render` as a user runs it, on both GL backends: a synthetic scene written by
// `sparseview synth`, one of its seeds documents, PNG and JPEG output of the requested size, the
// report's contract (transfer fields, triangle counts, timing per stage), overlays; refusals exit
// 2 with a message naming the option or field, and leave no output file behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/synth/synth.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

class RenderCli : public ::testing::TestWithParam<std::string> {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const auto r = RunCli({"synth", "--preset", "house-occluded", "--out", Scene().string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Scene() { return dir_->path() / "scene"; }
  static fs::path Seeds() { return Scene() / synth::NovelSeedsPath(0); }
  static fs::path Out(const std::string& name) { return dir_->path() / name; }
  static testing::TempDir* dir_;
};
testing::TempDir* RenderCli::dir_ = nullptr;

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST_P(RenderCli, WritesTheImageAndTheReport) {
  const std::string gl = GetParam();
  const fs::path png = Out(gl + ".png"), report = Out(gl + ".json");
  const auto r = RunCli({"render", Scene().string(), "--seeds", Seeds().string(), "--out",
                         png.string(), "--report", report.string(), "--gl", gl});
  if (r.exit_code == 2 && r.err.find("no OpenGL context") != std::string::npos)
    GTEST_SKIP() << gl << " unavailable: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("triangles drawn"), std::string::npos) << r.out;
  const nlohmann::json seeds = ReadJson(Seeds());
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, seeds["width"].get<int>());
  EXPECT_EQ(img.rows, seeds["height"].get<int>());
  EXPECT_EQ(img.channels(), 4);  // PNG keeps alpha: uncovered pixels transparent.

  const nlohmann::json rep = ReadJson(report);
  for (const char* key : {"points", "views_used", "warnings", "method", "triangles", "timing_ms"})
    EXPECT_TRUE(rep.contains(key)) << key;
  for (const char* key :
       {"total", "drawn", "culled_backfacing", "tjunctions", "order_cycles_broken"})
    EXPECT_TRUE(rep["triangles"].contains(key)) << key;
  EXPECT_GT(rep["triangles"]["drawn"].get<int>(), 0);
  for (const char* key : {"transfer", "plan", "draw", "readback", "encode", "total"})
    EXPECT_TRUE(rep["timing_ms"].contains(key)) << key;
  EXPECT_EQ(rep["render"]["gl"].get<std::string>().rfind(gl, 0), 0u) << rep["render"];
  EXPECT_GT(rep["points"].size(), 10u);
}

TEST_P(RenderCli, JpegOfAnotherSizeWithOverlays) {
  const std::string gl = GetParam();
  const fs::path jpg = Out(gl + "_small.jpg");
  const auto r =
      RunCli({"render", Scene().string(), "--seeds", Seeds().string(), "--out", jpg.string(),
              "--size", "320x240", "--overlay", "triangles,gaps,uncertainty,epipolar",
              "--background", "255,255,255", "--gl", gl});
  if (r.exit_code == 2 && r.err.find("no OpenGL context") != std::string::npos)
    GTEST_SKIP() << gl << " unavailable: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat img = cv::imread(jpg.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 320);
  EXPECT_EQ(img.rows, 240);
  EXPECT_EQ(img.channels(), 3);
  // The top-left corner is sky, outside every triangle: the background colour.
  const cv::Vec3b c = img.at<cv::Vec3b>(0, 0);
  EXPECT_GT(c[0] + c[1] + c[2], 3 * 240);
}

// --draw-sources: one of the transfer's views drawn alone (the others still transfer).
TEST_P(RenderCli, DrawsOnlyTheGivenSources) {
  const std::string gl = GetParam();
  const fs::path both = Out(gl + "_both.json"), one = Out(gl + "_one.json");
  const auto r = RunCli({"render", Scene().string(), "--seeds", Seeds().string(), "--out",
                         Out(gl + "_both.png").string(), "--report", both.string(), "--sources",
                         "0,1", "--gl", gl});
  if (r.exit_code == 2 && r.err.find("no OpenGL context") != std::string::npos)
    GTEST_SKIP() << gl << " unavailable: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto r1 = RunCli({"render", Scene().string(), "--seeds", Seeds().string(), "--out",
                          Out(gl + "_one.png").string(), "--report", one.string(), "--sources",
                          "0,1", "--draw-sources", "1", "--gl", gl});
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const nlohmann::json a = ReadJson(both), b = ReadJson(one);
  ASSERT_EQ(a["sources_plan"].size(), 2u) << a["sources_plan"];
  ASSERT_EQ(b["sources_plan"].size(), 1u) << b["sources_plan"];
  EXPECT_EQ(b["sources_plan"][0]["view"].get<int>(), 1);
  EXPECT_EQ(b["sources_plan"][0]["drawn"], a["sources_plan"][1]["drawn"]);
  EXPECT_EQ(b["views_used"], a["views_used"]);  // The transfer is the same.
}

INSTANTIATE_TEST_SUITE_P(Backends, RenderCli, ::testing::Values("egl", "osmesa"));

TEST(RenderCliRefusals, BadInputExitsTwoAndWritesNothing) {
  testing::TempDir dir;
  const fs::path scene = dir.path() / "scene";
  ASSERT_EQ(RunCli({"synth", "--preset", "house", "--out", scene.string()}).exit_code, 0);
  const std::string seeds = (scene / synth::NovelSeedsPath(0)).string();
  const fs::path out = dir.path() / "out.png";
  struct Case {
    std::vector<std::string> extra;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--size", "12x"}, "--size"},
      {{"--size", "0x10"}, "--size"},
      {{"--gl", "vulkan"}, "--gl"},
      {{"--overlay", "triangles,sparkles"}, "sparkles"},
      {{"--sources", "0,9"}, "9"},
      {{"--method", "magic"}, "--method"},
      {{"--quality", "0"}, "--quality"},
      {{"--sources", "0,1", "--draw-sources", "2"}, "draw source 2"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"render", scene.string(), "--seeds",
                                     seeds,    "--out",        out.string()};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const auto r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << c.extra[0] << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.extra[0];
  }
  // Output format from the extension.
  auto r = RunCli(
      {"render", scene.string(), "--seeds", seeds, "--out", (dir.path() / "out.bmp").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(".bmp"), std::string::npos) << r.err;
  // Seeds that are not JSON, and too few seeds (the geometry refuses).
  const fs::path bad = dir.path() / "bad.json";
  std::ofstream(bad) << "{\"width\": 10,";
  r = RunCli({"render", scene.string(), "--seeds", bad.string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not valid JSON"), std::string::npos) << r.err;
  std::ofstream(bad, std::ios::trunc)
      << R"({"width": 640, "height": 480, "seeds": [{"id": 0, "x": 1, "y": 2}]})";
  r = RunCli({"render", scene.string(), "--seeds", bad.string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("seeds"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace sv

namespace sv {
namespace {

// `sparseview seeds` makes a source view the novel view; rendering it from the other views and
// the real image can then be compared. `synth --tjunctions` marks junctions the render uses.
TEST(SeedsCli, WritesTheDocumentAndRefusesBadOptions) {
  testing::TempDir dir;
  const fs::path scene = dir.path() / "scene";
  const auto s =
      RunCli({"synth", "--preset", "house-occluded", "--tjunctions", "--out", scene.string()});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(s.out.find("T-junctions marked per view"), std::string::npos) << s.out;
  const fs::path seeds = dir.path() / "v1.json";
  auto r = RunCli(
      {"seeds", scene.string(), "--view", "1", "--fraction", "0.5", "--out", seeds.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json doc = ReadJson(seeds);
  EXPECT_EQ(doc["sources"], nlohmann::json::array({0, 2}));
  // View 1 withheld: the render of its seeds is a leave-one-out render (its own points place
  // nothing), as `sparseview eval` makes it.
  EXPECT_EQ(doc["withhold"], nlohmann::json::array({1}));
  EXPECT_EQ(doc["width"], 768);
  EXPECT_GT(doc["seeds"].size(), 10u);
  // The render of view 1 from views 0 and 2 goes through (T-junctions detected on the way).
  const fs::path report = dir.path() / "v1_report.json";
  r = RunCli({"render", scene.string(), "--seeds", seeds.string(), "--out",
              (dir.path() / "v1.png").string(), "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadJson(report)["views_used"], nlohmann::json::array({0, 2}));

  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"--view", "9"}, "--view 9"},
      {{"--view", "1", "--fraction", "0"}, "--fraction"},
      {{"--view", "1", "--sources", "1"}, "--sources"},
  };
  for (const auto& [extra, message] : bad) {
    std::vector<std::string> args = {"seeds", scene.string(), "--out",
                                     (dir.path() / "bad.json").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << message;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "bad.json"));
  }
  r = RunCli({"synth", "--tjunctions", "--vgg", "--out", (dir.path() / "vgg").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--tjunctions"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sv
