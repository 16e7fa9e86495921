// `sparseview synth` as a user runs it: writes a scene the loader accepts (plus ground truth),
// or the VGG layout; refuses bad options with exit code 2 and a message naming the option.
#include <gtest/gtest.h>

#include <fstream>

#include "core/scene/scene_io.h"
#include "core/synth/synth.h"
#include "core/util/error.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

using sv::testing::RunCli;

TEST(SynthCli, WritesALoadableSceneWithGroundTruth) {
  sv::testing::TempDir dir;
  const auto out = dir / "scene";
  const auto r =
      RunCli({"synth", "--out", out.string(), "--preset", "house-occluded", "--views", "4",
              "--noise", "0.5", "--seed", "7", "--size", "320x240", "--focal", "300"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("4 views 320x240"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("novel views"), std::string::npos) << r.out;
  const Scene scene = LoadScene(out);
  ASSERT_EQ(scene.views.size(), 4u);
  EXPECT_EQ(scene.views[0].width, 320);
  EXPECT_GE(scene.views[0].points.size(), 20u);
  const synth::GroundTruthFile g = synth::LoadGroundTruth(out / synth::kGroundTruthFile);
  EXPECT_EQ(g.seed, 7u);
  EXPECT_EQ(g.noise_sigma_px, 0.5);
  EXPECT_EQ(g.novel.size(), 5u);
  // With noise the exported points scatter around the projections, by about 0.5 px.
  double sum2 = 0;
  int n = 0;
  for (size_t v = 0; v < 4; ++v)
    for (const ViewPoint& p : scene.views[v].points) {
      const Eigen::Vector2d x =
          (g.views[v].camera.P() * g.points.at(p.id).homogeneous()).hnormalized();
      sum2 += (x - Eigen::Vector2d(p.x, p.y)).squaredNorm();
      n += 2;
    }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.5, 0.1);
}

TEST(SynthCli, WritesTheVggLayout) {
  sv::testing::TempDir dir;
  const auto r = RunCli(
      {"synth", "--out", dir.path().string(), "--vgg", "--size", "256x192", "--focal", "233"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"images/001.png", "images/003.png", "2D/001.corners", "2D/002.lines",
                        "2D/003.P", "2D/nview-corners", "2D/nview-lines", "3D/p3d"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  EXPECT_FALSE(std::filesystem::exists(dir / "scene.json"));
}

TEST(SynthCli, RejectsBadOptions) {
  sv::testing::TempDir dir;
  const std::string out = (dir / "x").string();
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"synth", "--out", out, "--preset", "castle"}, "\"castle\""},
      {{"synth", "--out", out, "--views", "1"}, "views"},
      {{"synth", "--out", out, "--views", "many"}, "--views"},
      {{"synth", "--out", out, "--size", "12x12"}, "12x12"},
      {{"synth", "--out", out, "--size", "wide"}, "WIDTHxHEIGHT"},
      {{"synth", "--out", out, "--noise", "-1"}, "noise"},
      {{"synth", "--out", out, "--focal", "0"}, "focal"},
      {{"synth"}, "--out"},
  };
  for (const Case& c : cases) {
    const auto r = RunCli(c.args);
    EXPECT_EQ(r.exit_code, kExitBadInput) << c.message << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  // --out naming a file.
  const auto file = dir / "file";
  { std::ofstream(file.string()) << "x"; }
  const auto r = RunCli({"synth", "--out", file.string()});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("not a directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sv
