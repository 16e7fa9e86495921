// The VGG importer on VGG-layout data written by the synthetic generator (core/synth/vgg_fixture.h)
// from a rendered world with known ground truth: the imported scene must be the expected scene
// (ids = nview-corners rows, positions, visible edges), whatever the layout variation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "core/scene/scene_dir_writer.h"
#include "core/scene/scene_io.h"
#include "core/synth/synth.h"
#include "core/synth/vgg_fixture.h"
#include "core/vgg/vgg_import.h"
#include "tests/testing/testing.h"

namespace sv::vgg {
namespace {

using ::sv::testing::TempDir;

synth::SynthScene SmallHouse(int views, double noise_sigma_px, synth::Preset preset) {
  synth::SynthOptions o;
  o.preset = preset;
  o.path.num_views = views;
  o.path.width = 320;
  o.path.height = 240;
  o.path.focal_px = 300;
  o.view.noise_sigma_px = noise_sigma_px;
  o.view.seed = ::sv::testing::TestSeed();
  o.default_novel_views = false;
  return synth::Synthesize(o);
}

std::set<std::pair<PointId, PointId>> EdgeSet(const std::vector<ViewEdge>& edges) {
  std::set<std::pair<PointId, PointId>> s;
  for (const ViewEdge& e : edges)
    s.insert({std::min(e.a, e.b), std::max(e.a, e.b)});
  return s;
}

// The importer's scene against the fixture's expected scene.
void ExpectSameScene(const Scene& got, const synth::VggFixture& fx) {
  ASSERT_EQ(got.views.size(), fx.expected.views.size());
  for (size_t v = 0; v < got.views.size(); ++v) {
    SCOPED_TRACE("view " + std::to_string(v));
    const SceneView& g = got.views[v];
    const SceneView& e = fx.expected.views[v];
    EXPECT_EQ(g.width, e.width);
    EXPECT_EQ(g.height, e.height);
    ASSERT_EQ(g.points.size(), e.points.size());
    std::vector<ViewPoint> ge = e.points;
    std::sort(ge.begin(), ge.end(), [](auto& a, auto& b) { return a.id < b.id; });
    for (size_t i = 0; i < ge.size(); ++i) {
      ASSERT_EQ(g.points[i].id, ge[i].id);
      // The fixture prints 11 significant digits: rounding <= 5e-11 relative, < 1e-7 px here.
      EXPECT_NEAR(g.points[i].x, ge[i].x, 1e-7);
      EXPECT_NEAR(g.points[i].y, ge[i].y, 1e-7);
    }
    EXPECT_EQ(EdgeSet(g.edges), EdgeSet(e.edges));
    EXPECT_EQ(g.edges.size(), e.edges.size());  // No duplicates.
  }
}

TEST(VggSynth, PlainLayoutWithDecoysAndExtraColumns) {
  SCOPED_TRACE("seed " + std::to_string(::sv::testing::TestSeed()));
  const synth::SynthScene s = SmallHouse(3, 0.0, synth::Preset::kHouse);
  TempDir dir;
  synth::VggFixtureOptions o;
  o.decoy_every = 2;
  o.extra_line_columns = 2;
  o.seed = ::sv::testing::TestSeed();
  const synth::VggFixture fx = synth::WriteVggFixture(s, dir.path(), o);
  ASSERT_GT(fx.decoy_lines, 0u);
  const ImportedScene imp = ReadVggDirectory(dir.path());
  ExpectSameScene(imp.scene, fx);
  std::cout << FormatImportReport(imp.report);
  // Every real segment ends on two tracked corners; decoys end 8+ px from any corner.
  EXPECT_EQ(imp.report.snap.segments, fx.lines);
  EXPECT_EQ(imp.report.snap.dropped_unsnapped, fx.decoy_lines);
  EXPECT_EQ(imp.report.snap.dropped_same_point, 0u);
  EXPECT_EQ(imp.report.snap.dropped_duplicate, 0u);
  // Matched lines snap to the same pair in every view that has them.
  EXPECT_GT(imp.report.line_matches.agree, 0u);
  EXPECT_EQ(imp.report.line_matches.disagree, 0u);

  TempDir out;
  WriteSceneDirAtomic(imp.scene, imp.image_sources, out / "scene", {});
  ExpectSameScene(LoadScene(out / "scene"), fx);
}

TEST(VggSynth, PrefixPgmRenumberedRowsAndNoise) {
  SCOPED_TRACE("seed " + std::to_string(::sv::testing::TestSeed()));
  // Noise moves the exported corners; the lines follow them, so snapping stays exact.
  const synth::SynthScene s = SmallHouse(4, 0.7, synth::Preset::kHouseOccluded);
  TempDir dir;
  synth::VggFixtureOptions o;
  o.prefix = "house";
  o.first_index = 0;
  o.image_format = synth::VggImageFormat::kPgm;
  o.min_views_per_row = 2;  // Rows only for points seen twice: ids are rows, not world ids.
  o.seed = ::sv::testing::TestSeed() + 1;
  const synth::VggFixture fx = synth::WriteVggFixture(s, dir.path(), o);
  ASSERT_TRUE(std::filesystem::exists(dir / "2D/house.nview-corners"));
  ASSERT_TRUE(std::filesystem::exists(dir / "images/house.000.pgm"));
  const ImportedScene imp = ReadVggDirectory(dir.path());
  ExpectSameScene(imp.scene, fx);
  EXPECT_EQ(imp.report.ids, fx.row_point_id.size());
  EXPECT_EQ(imp.scene.views[0].image, "000.pgm");
  EXPECT_EQ(imp.report.line_matches.disagree, 0u);
  size_t one_view = imp.report.points_by_views.at(1) + imp.report.points_by_views.at(0);
  EXPECT_EQ(one_view, 0u);
}

}  // namespace
}  // namespace sv::vgg
