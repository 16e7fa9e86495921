// Tests of the VGG importer library (core/vgg): the contract on hand-written fixtures for every
// accepted variation, every class of bad input, the atomic writer, and Merton College.
#include "core/vgg/vgg_import.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "core/scene/scene_dir_writer.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/vgg/vgg_text.h"
#include "tests/testing/testing.h"
#include "tests/vgg/vgg_fixture.h"

namespace sv::vgg {
namespace {

namespace fs = std::filesystem;
using ::sv::testing::FileSet;
using ::sv::testing::FixtureCorner;
using ::sv::testing::GoodVggFiles;
using ::sv::testing::kFixtureCorners;
using ::sv::testing::kFixtureMatches;
using ::sv::testing::kFixtureViews;
using ::sv::testing::TempDir;
using ::sv::testing::WriteFileSet;
using ::testing::HasSubstr;

// The endpoint-snap contract alone (line chains are tested by themselves below).
ImportOptions SnapOnly() {
  ImportOptions o;
  o.chain_lines = false;
  return o;
}

ImportedScene ImportFiles(const FileSet& files, const ImportOptions& options = SnapOnly()) {
  TempDir dir;
  WriteFileSet(files, dir.path());
  return ReadVggDirectory(dir.path(), options);
}

// The message of the InputError that importing `files` throws ("" when it does not throw).
std::string ImportError(const FileSet& files) {
  try {
    ImportFiles(files);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Checks the imported scene against the fixture's ground truth: views, ids = rows, positions.
void ExpectFixtureScene(const ImportedScene& imp) {
  ASSERT_EQ(imp.scene.views.size(), static_cast<size_t>(kFixtureViews));
  for (int v = 0; v < kFixtureViews; ++v) {
    SCOPED_TRACE("view " + std::to_string(v));
    const SceneView& view = imp.scene.views[v];
    EXPECT_EQ(view.width, sv::testing::kFixtureWidth);
    EXPECT_EQ(view.height, sv::testing::kFixtureHeight);
    std::vector<ViewPoint> expected;
    for (int k = 0; k < 6; ++k)
      if (kFixtureMatches[k][v] >= 0) {
        const cv::Point2d p = FixtureCorner(v, kFixtureMatches[k][v]);
        expected.push_back({k, p.x, p.y});
      }
    ASSERT_EQ(view.points.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(view.points[i].id, expected[i].id);
      // The text holds 8 significant digits, exact for these small values.
      EXPECT_DOUBLE_EQ(view.points[i].x, expected[i].x);
      EXPECT_DOUBLE_EQ(view.points[i].y, expected[i].y);
    }
    const auto edges = sv::testing::FixtureEdges()[v];
    ASSERT_EQ(view.edges.size(), edges.size());
    for (size_t i = 0; i < edges.size(); ++i) {
      EXPECT_EQ(view.edges[i].a, edges[i].a);
      EXPECT_EQ(view.edges[i].b, edges[i].b);
    }
  }
}

TEST(VggImport, GoodFixtureFollowsTheContract) {
  const ImportedScene imp = ImportFiles(GoodVggFiles());
  ExpectFixtureScene(imp);
  EXPECT_EQ(imp.scene.views[0].image, "000.png");
  EXPECT_EQ(imp.scene.views[2].image, "002.png");
  const ImportReport& r = imp.report;
  EXPECT_EQ(r.ids, 6u);
  EXPECT_EQ(r.points_by_views, (std::vector<size_t>{0, 1, 3, 2}));
  EXPECT_EQ(r.views[0].corners, 6u);
  EXPECT_EQ(r.views[0].points, 5u);
  // View 0: 7 segments: 2 edges, 3 unsnapped, 1 on one point, 1 duplicate.
  EXPECT_EQ(r.views[0].snap.segments, 7u);
  EXPECT_EQ(r.views[0].snap.snapped, 2u);
  EXPECT_EQ(r.views[0].snap.dropped_unsnapped, 3u);
  EXPECT_EQ(r.views[0].snap.dropped_same_point, 1u);
  EXPECT_EQ(r.views[0].snap.dropped_duplicate, 1u);
  EXPECT_EQ(r.snap.segments, 12u);
  EXPECT_EQ(r.snap.snapped, 6u);
  EXPECT_EQ(r.snap.dropped(), 6u);
  EXPECT_EQ(r.line_matches.rows, 3u);
  EXPECT_EQ(r.line_matches.snapped_in_two_or_more, 2u);
  EXPECT_EQ(r.line_matches.agree, 1u);
  EXPECT_EQ(r.line_matches.disagree, 1u);
  const std::string text = FormatImportReport(r);
  EXPECT_THAT(text,
              HasSubstr("view 0: images/001.png 64x48, 5 points (of 6 corners in 2D/001.corners)"));
  EXPECT_THAT(text, HasSubstr("edges: 6 snapped, 6 dropped of 12 segments"));
  EXPECT_THAT(text, HasSubstr("3 seen in 2 views, 2 in 3+ views, 1 in only 1 view"));
}

TEST(VggImport, SnapToleranceDecidesWhichSegmentsBecomeEdges) {
  // Segment 6 of view 0 starts 3.11 px from corner 1: an edge at 3.2 px, not at the default.
  ImportOptions options = SnapOnly();
  options.snap_tolerance_px = 3.2;
  const ImportedScene wide = ImportFiles(GoodVggFiles(), options);
  EXPECT_EQ(wide.report.views[0].snap.snapped, 3u);
  EXPECT_EQ(wide.scene.views[0].edges.back().a, 1);
  EXPECT_EQ(wide.scene.views[0].edges.back().b, 2);
  options.snap_tolerance_px = 0.0;  // Only exact endpoints: view 1's segments.
  const ImportedScene exact = ImportFiles(GoodVggFiles(), options);
  EXPECT_EQ(exact.report.views[1].snap.snapped, 2u);
  // View 0: only segment 1 (corner 3 to corner 2, exact) snaps; segment 0 is offset.
  ASSERT_EQ(exact.scene.views[0].edges.size(), 1u);
  EXPECT_EQ(exact.scene.views[0].edges[0].a, 2);
  EXPECT_EQ(exact.scene.views[0].edges[0].b, 3);
  options.snap_tolerance_px = -1;
  EXPECT_THROW(ImportFiles(GoodVggFiles(), options), InputError);
}

TEST(VggImport, LineChainsJoinTheCornersOnASegment) {
  // A segment from (0, 0) to (100, 0): corners 1..4 lie on it (within 0.8 px, one 2 px past an
  // end), 5 is 1.5 px off its line, 6 lies on the line but 20 px past the end, 7 is far away.
  const std::vector<ViewPoint> pts = {{1, -2, 0.3}, {2, 30, -0.8}, {3, 60, 0.5}, {4, 100.5, 0},
                                      {5, 45, 1.5}, {6, 120, 0},   {7, 50, 40}};
  const ChainResult r =
      ChainSegmentsThroughPoints({{0, 0, 100, 0}, {50, 40, 60, 60}}, pts, 1.0, 3.0, {{3, 4}});
  EXPECT_EQ(r.chained, 1u);  // The second segment has one corner on it only.
  // Consecutive along the segment: 1-2, 2-3, 3-4 (already an edge: not repeated).
  ASSERT_EQ(r.edges.size(), 2u);
  EXPECT_EQ(r.edges[0].a, 1);
  EXPECT_EQ(r.edges[0].b, 2);
  EXPECT_EQ(r.edges[1].a, 2);
  EXPECT_EQ(r.edges[1].b, 3);
  // The noise of the corners about the lines, from those within the snap distance of an end.
  // Corners 1 and 4 (0.3 and 0 px off the line): the upper median of two, 0.3 px.
  EXPECT_NEAR(CornerLineNoisePx({{0, 0, 100, 0}}, pts, 3.0), 1.4826 * 0.3, 1e-9);
}

TEST(VggImport, LineChainsAddEdgesOnTopOfTheSnappedOnes) {
  const ImportedScene snap = ImportFiles(GoodVggFiles());
  const ImportedScene chain = ImportFiles(GoodVggFiles(), ImportOptions{});
  size_t snapped = 0, chained = 0;
  for (size_t v = 0; v < snap.scene.views.size(); ++v) {
    snapped += snap.scene.views[v].edges.size();
    chained += chain.scene.views[v].edges.size();
    // Every snapped edge is still there.
    for (const ViewEdge& e : snap.scene.views[v].edges)
      EXPECT_TRUE(std::any_of(chain.scene.views[v].edges.begin(), chain.scene.views[v].edges.end(),
                              [&](const ViewEdge& f) { return f.a == e.a && f.b == e.b; }));
  }
  EXPECT_EQ(chained, snapped + chain.report.snap.chain_edges);
}

TEST(VggImport, SnapPicksTheNearestPointAndBreaksTiesByLowerId) {
  const std::vector<ViewPoint> pts = {
      {7, 10, 10}, {8, 12, 10}, {9, 30, 30}, {4, 11, 10}, {3, 12, 12}};
  // (11.6, 10): 0.4 px from id 8, 0.6 from id 4, 1.6 from id 7. (12, 11): 1 px from ids 8 and 3.
  const SnapResult r =
      SnapSegmentsToPoints({{11.6, 10, 30, 31}, {12, 11, 30, 29.5}, {20, 20, 30, 30}}, pts, 1.5);
  ASSERT_EQ(r.edges.size(), 2u);
  EXPECT_EQ(r.edges[0].a, 8);
  EXPECT_EQ(r.edges[0].b, 9);
  EXPECT_EQ(r.edges[1].a, 3);
  EXPECT_EQ(r.edges[1].b, 9);
  EXPECT_EQ(r.stats.dropped_unsnapped, 1u);
  EXPECT_FALSE(r.per_segment[2]);
}

TEST(VggImport, DatasetPrefixAndGreyscalePgm) {
  FileSet files;
  for (auto& [path, bytes] : GoodVggFiles()) {
    std::string p = path;
    if (p.rfind("images/", 0) == 0) continue;
    p.replace(p.find("2D/") + 3, 0, "house.");  // 2D/house.001.corners, 2D/house.nview-corners
    files[p] = bytes;
  }
  for (int v = 0; v < 3; ++v)
    files["images/house.00" + std::to_string(v + 1) + ".pgm"] = sv::testing::EncodeImage(
        ".pgm", sv::testing::kFixtureWidth, sv::testing::kFixtureHeight, true);
  const ImportedScene imp = ImportFiles(files);
  ExpectFixtureScene(imp);
  EXPECT_EQ(imp.scene.views[1].image, "001.pgm");
  EXPECT_EQ(imp.report.views[1].image_file.filename(), "house.002.pgm");
  EXPECT_EQ(imp.report.line_matches.agree, 1u);
}

TEST(VggImport, ImagesMatchByNumberWhenStemsDiffer) {
  // 2D/house.001.corners with images/001.jpg: matched by the number.
  FileSet files;
  for (auto& [path, bytes] : GoodVggFiles()) {
    std::string p = path;
    if (p.rfind("images/", 0) == 0) continue;
    p.replace(p.find("2D/") + 3, 0, "house.");
    files[p] = bytes;
  }
  for (int v = 0; v < 3; ++v)
    files["images/00" + std::to_string(v + 1) + ".jpg"] = sv::testing::EncodeImage(
        ".jpg", sv::testing::kFixtureWidth, sv::testing::kFixtureHeight, false);
  files["images/notes.txt"] = "not an image";
  files["images/004.jpg"] = files["images/001.jpg"];  // No view: reported as unused.
  const ImportedScene imp = ImportFiles(files);
  ExpectFixtureScene(imp);
  EXPECT_EQ(imp.report.views[0].image_file.filename(), "001.jpg");
  ASSERT_EQ(imp.report.unused_images.size(), 1u);
  EXPECT_EQ(imp.report.unused_images[0].filename(), "004.jpg");
}

TEST(VggImport, ViewsInFileNameOrderWithNumbersByValue) {
  // Views named 8, 9, 10: plain string order would put 10 first.
  FileSet good = GoodVggFiles(), files;
  const char* names[3] = {"8", "9", "10"};
  for (int v = 0; v < 3; ++v) {
    const std::string old = "00" + std::to_string(v + 1);
    files["2D/" + std::string(names[v]) + ".corners"] = good["2D/" + old + ".corners"];
    files["2D/" + std::string(names[v]) + ".lines"] = good["2D/" + old + ".lines"];
    files["images/" + std::string(names[v]) + ".png"] = good["images/" + old + ".png"];
  }
  files["2D/nview-corners"] = good["2D/nview-corners"];
  const ImportedScene imp = ImportFiles(files);
  ExpectFixtureScene(imp);
  EXPECT_EQ(imp.report.views[2].corners_file.filename(), "10.corners");
  EXPECT_TRUE(imp.report.line_matches.file.empty());
}

TEST(VggImport, LinesWithExtraColumnsAndWrongReadme) {
  FileSet files = GoodVggFiles();
  for (int v = 1; v <= 3; ++v) {
    std::string& lines = files["2D/00" + std::to_string(v) + ".lines"];
    std::istringstream in(lines);
    std::string out, row;
    int i = 0;
    while (std::getline(in, row))
      out += row + "   " + std::to_string(i++) + "   1.5e+00\r\n";
    lines = out;  // Two extra columns and CRLF line endings.
  }
  files["2D/README-2D"] =
      "nview-corners: 5 columns, one per view\n###.lines: x0 y0 x1 y1 (4 columns)\n";
  files["README"] = "12 views\n";
  const ImportedScene imp = ImportFiles(files);
  ExpectFixtureScene(imp);
  EXPECT_EQ(imp.report.snap.snapped, 6u);
}

TEST(VggImport, FlatDirectoryWithoutSubfolders) {
  FileSet files;
  for (auto& [path, bytes] : GoodVggFiles())
    files[path.substr(path.find('/') + 1)] = bytes;
  ExpectFixtureScene(ImportFiles(files));
}

TEST(VggImport, MissingLinesFilesGiveNoEdges) {
  FileSet files = GoodVggFiles();
  files.erase("2D/002.lines");
  files.erase("2D/nview-lines");
  const ImportedScene imp = ImportFiles(files);
  EXPECT_TRUE(imp.scene.views[1].edges.empty());
  EXPECT_EQ(imp.scene.views[0].edges.size(), 2u);
  EXPECT_THAT(FormatImportReport(imp.report), HasSubstr("no .lines file, 0 edges"));
}

// ---- Bad input: every class names the file, the line and what is accepted. ----

std::string Corners(const FileSet& f, int view) {
  return f.at("2D/00" + std::to_string(view) + ".corners");
}

// Replaces line `line` (1-based) of `text`.
std::string ReplaceLine(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::string out, row;
  for (int i = 1; std::getline(in, row); ++i)
    out += (i == line ? with : row) + "\n";
  return out;
}

TEST(VggImportBadInput, NonFiniteAndNonNumericCoordinates) {
  for (const std::string bad : {"nan", "inf", "-inf", "1e999", "12,5", "0x1p3", "abc"}) {
    SCOPED_TRACE(bad);
    FileSet f = GoodVggFiles();
    f["2D/002.corners"] = ReplaceLine(Corners(f, 2), 3, "   2.3000000e+01 " + bad);
    const std::string err = ImportError(f);
    EXPECT_THAT(err, HasSubstr("2D/002.corners:3: column 2: \"" + bad + "\""));
    EXPECT_THAT(err, HasSubstr("accepted: finite decimal numbers"));
  }
  FileSet f = GoodVggFiles();
  f["2D/003.lines"] = ReplaceLine(f["2D/003.lines"], 2, "1 2 3 nan");
  EXPECT_THAT(ImportError(f), HasSubstr("2D/003.lines:2: column 4: \"nan\" is not finite"));
}

TEST(VggImportBadInput, RaggedRowsBlankLinesAndBinary) {
  FileSet f = GoodVggFiles();
  f["2D/001.corners"] = ReplaceLine(Corners(f, 1), 4, "1 2 3");
  EXPECT_THAT(ImportError(f), HasSubstr("2D/001.corners:4: 3 columns, but line 1 has 2"));
  f = GoodVggFiles();
  f["2D/001.corners"] = ReplaceLine(Corners(f, 1), 2, "");
  EXPECT_THAT(ImportError(f), HasSubstr("2D/001.corners:2: blank line between rows"));
  f = GoodVggFiles();
  f["2D/001.corners"] = "5\n6\n";
  EXPECT_THAT(ImportError(f), HasSubstr("2D/001.corners:1: 1 column, expected at least 2 (x y"));
  f = GoodVggFiles();
  f["2D/001.lines"] = "1 2 3\n";
  EXPECT_THAT(ImportError(f),
              HasSubstr("2D/001.lines:1: 3 columns, expected at least 4 (x0 y0 x1 y1"));
  f = GoodVggFiles();
  f["2D/nview-corners"] = std::string("0 1\0 2\n", 7);
  EXPECT_THAT(ImportError(f), HasSubstr("nview-corners: contains NUL bytes"));
  // Trailing blank lines are fine.
  f = GoodVggFiles();
  f["2D/001.corners"] += "\n\n  \n";
  EXPECT_EQ(ImportError(f), "");
}

TEST(VggImportBadInput, OutOfRangeNegativeAndDuplicateIndices) {
  FileSet f = GoodVggFiles();
  f["2D/nview-corners"] = ReplaceLine(f["2D/nview-corners"], 4, "3 2 4");
  std::string err = ImportError(f);
  EXPECT_THAT(err, HasSubstr("nview-corners:4: column 3 (view 2, 003.corners): corner index 4 is "
                             "out of range"));
  EXPECT_THAT(err, HasSubstr("has 4 corners (accepted: 0..3, or *)"));
  f = GoodVggFiles();
  f["2D/nview-corners"] = ReplaceLine(f["2D/nview-corners"], 2, "1 -1 *");
  EXPECT_THAT(ImportError(f), HasSubstr("nview-corners:2: column 2: \"-1\" is not a corner index"));
  f = GoodVggFiles();
  f["2D/nview-corners"] = ReplaceLine(f["2D/nview-corners"], 2, "1 0.5 *");
  EXPECT_THAT(ImportError(f), HasSubstr("\"0.5\" is not a corner index"));
  f = GoodVggFiles();
  f["2D/nview-corners"] =
      ReplaceLine(f["2D/nview-corners"], 6, "0 * *");  // Corner 0 of view 0 again.
  err = ImportError(f);
  EXPECT_THAT(err, HasSubstr("nview-corners:6: column 1 (view 0, 001.corners): corner 0 is already "
                             "scene point 0 (line 1)"));
  f = GoodVggFiles();
  f["2D/nview-lines"] = ReplaceLine(f["2D/nview-lines"], 1, "0 * 3");
  EXPECT_THAT(ImportError(f), HasSubstr("nview-lines:1: column 3 (view 2): line index 3 is out of "
                                        "range: "));
}

TEST(VggImportBadInput, ColumnCountMustEqualViews) {
  FileSet f = GoodVggFiles();
  f["2D/nview-corners"] = sv::testing::Table({{"0", "*"}, {"1", "0"}});
  std::string err = ImportError(f);
  EXPECT_THAT(err, HasSubstr("nview-corners:1: 2 columns, but 3 views were found (0: 001.corners, "
                             "1: 002.corners, 2: 003.corners)"));
  f = GoodVggFiles();
  f["2D/004.corners"] = Corners(f, 3);
  f["images/004.png"] = f["images/003.png"];
  EXPECT_THAT(ImportError(f), HasSubstr("3 columns, but 4 views were found"));
  f = GoodVggFiles();
  f["2D/nview-lines"] = "0 0\n";
  EXPECT_THAT(ImportError(f), HasSubstr("nview-lines:1: 2 columns, but 3 views were found"));
}

TEST(VggImportBadInput, ImagesMissingUndecodableAmbiguousOrWrongSize) {
  FileSet f = GoodVggFiles();
  f.erase("images/002.png");
  std::string err = ImportError(f);
  EXPECT_THAT(err, HasSubstr("no image for view 1 ("));
  EXPECT_THAT(err, HasSubstr("looked for 002.{pgm,ppm,pnm,jpg,jpeg,png} or an image numbered 2"));

  f = GoodVggFiles();
  f["images/002.png"] = "this is not a png";
  EXPECT_THAT(ImportError(f), HasSubstr("002.png (image of view 1): not a PNG, JPEG or PGM/PPM"));

  f = GoodVggFiles();
  f["images/002.png"].resize(f["images/002.png"].size() / 2);
  EXPECT_THAT(ImportError(f), HasSubstr("002.png (image of view 1): cannot be decoded"));

  f = GoodVggFiles();
  f.erase("images/002.png");
  std::string jpg = sv::testing::EncodeImage(".jpg", 64, 48, false);
  f["images/002.jpg"] = jpg.substr(0, jpg.size() * 2 / 3);
  EXPECT_THAT(ImportError(f), HasSubstr("002.jpg (image of view 1): truncated or corrupt JPEG"));

  f = GoodVggFiles();
  f.erase("images/002.png");
  const std::string pgm = sv::testing::EncodeImage(".pgm", 64, 48, true);
  f["images/002.pgm"] = pgm.substr(0, pgm.size() - 100);
  EXPECT_THAT(ImportError(f), HasSubstr("002.pgm (image of view 1): cannot be decoded"));

  f = GoodVggFiles();
  f["images/002.jpg"] = sv::testing::EncodeImage(".jpg", 64, 48, false);
  EXPECT_THAT(ImportError(f),
              HasSubstr("several images match view 1 (002.corners): 002.jpg, 002.png"));

  // Corners beyond a smaller image: the wrong image for these corners.
  f = GoodVggFiles();
  f["images/003.png"] = sv::testing::EncodeImage(".png", 32, 24, false);
  err = ImportError(f);
  EXPECT_THAT(err, HasSubstr("2D/003.corners:4: corner 3 at (34, 31) is outside"));
  EXPECT_THAT(err, HasSubstr("which is 32x24 (accepted: x in [-1.5, 32.5], y in [-1.5, 24.5]"));
  // Within the 1 px tolerance is accepted, beyond is not.
  f = GoodVggFiles();
  f["2D/001.corners"] = ReplaceLine(Corners(f, 1), 6, "64.4 -1.4");
  EXPECT_EQ(ImportError(f), "");
  f["2D/001.corners"] = ReplaceLine(Corners(f, 1), 6, "64.6 -1.4");
  EXPECT_THAT(ImportError(f), HasSubstr("2D/001.corners:6: corner 5 at (64.6, -1.4) is outside"));
}

TEST(VggImportBadInput, TooFewViewsOrNoMatches) {
  FileSet f = GoodVggFiles();
  f.erase("2D/002.corners");
  f.erase("2D/003.corners");
  EXPECT_THAT(ImportError(f),
              HasSubstr("found 1 per-view corner file (*.corners); a scene needs at "
                        "least two views"));
  f = GoodVggFiles();
  f.erase("2D/nview-corners");
  EXPECT_THAT(ImportError(f), HasSubstr("no nview-corners file"));
  f = GoodVggFiles();
  f["2D/house.nview-corners"] = f["2D/nview-corners"];
  EXPECT_THAT(ImportError(f), HasSubstr("several files end in \"nview-corners\""));
  f = GoodVggFiles();
  f["2D/nview-corners"] = "\n";
  EXPECT_THAT(ImportError(f), HasSubstr("nview-corners: no rows"));
  EXPECT_THAT(ImportError({}), HasSubstr("found 0 per-view corner files"));
  EXPECT_THROW(ReadVggDirectory("/nonexistent/vgg"), InputError);
}

// ---- The atomic writer. ----

// Entries of `dir` whose names start with ".", i.e. temporary directories left behind.
std::vector<std::string> HiddenEntries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string()[0] == '.') out.push_back(e.path().filename().string());
  return out;
}

TEST(SceneDirWriter, WritesAValidSceneCopyingImagesByteForByte) {
  FileSet files = GoodVggFiles();
  for (int v = 1; v <= 3; ++v) {
    files.erase("images/00" + std::to_string(v) + ".png");
    files["images/00" + std::to_string(v) + ".jpg"] =
        sv::testing::EncodeImage(".jpg", 64, 48, v == 2);
  }
  TempDir src, dst;
  WriteFileSet(files, src.path());
  const ImportedScene imp = ReadVggDirectory(src.path(), {.name = "fixture"});
  const fs::path out = dst / "nested/scene";
  WriteSceneDirAtomic(imp.scene, imp.image_sources, out, {});
  const Scene loaded = LoadScene(out);
  EXPECT_EQ(loaded.name, "fixture");
  ASSERT_EQ(loaded.views.size(), 3u);
  for (int v = 0; v < 3; ++v) {
    EXPECT_EQ(loaded.views[v].image, "00" + std::to_string(v) + ".jpg");
    std::ifstream in(out / loaded.views[v].image, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(bytes, files["images/00" + std::to_string(v + 1) + ".jpg"]) << "view " << v;
    EXPECT_EQ(loaded.views[v].points.size(), imp.scene.views[v].points.size());
    EXPECT_EQ(loaded.views[v].edges.size(), imp.scene.views[v].edges.size());
  }
  EXPECT_EQ(loaded.extra["imported_from"]["format"], "vgg");
  EXPECT_EQ(loaded.extra["imported_from"]["views"][0]["corners"], "2D/001.corners");
  EXPECT_TRUE(HiddenEntries(dst / "nested").empty());
}

TEST(SceneDirWriter, RefusesOrReplacesExistingTargets) {
  TempDir src, dst;
  WriteFileSet(GoodVggFiles(), src.path());
  const ImportedScene imp = ReadVggDirectory(src.path());
  const fs::path out = dst / "scene";

  // An empty directory is taken.
  fs::create_directories(out);
  WriteSceneDirAtomic(imp.scene, imp.image_sources, out, {});
  ASSERT_TRUE(fs::exists(out / "scene.json"));

  // A scene there: refused without force, replaced with it.
  std::ofstream(out / "marker") << "old";
  try {
    WriteSceneDirAtomic(imp.scene, imp.image_sources, out, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("already exists and is not empty; pass --force"));
  }
  EXPECT_TRUE(fs::exists(out / "marker"));
  WriteSceneDirAtomic(imp.scene, imp.image_sources, out, {.force = true});
  EXPECT_FALSE(fs::exists(out / "marker"));
  EXPECT_NO_THROW(LoadScene(out));

  // A non-empty directory that is not a scene is never deleted, and a file is not a directory.
  const fs::path other = dst / "home";
  fs::create_directories(other);
  std::ofstream(other / "thesis.tex") << "precious";
  EXPECT_THROW(WriteSceneDirAtomic(imp.scene, imp.image_sources, other, {.force = true}),
               InputError);
  EXPECT_TRUE(fs::exists(other / "thesis.tex"));
  std::ofstream(dst / "file") << "x";
  EXPECT_THROW(WriteSceneDirAtomic(imp.scene, imp.image_sources, dst / "file", {.force = true}),
               InputError);
  EXPECT_TRUE(HiddenEntries(dst.path()).empty());
}

TEST(SceneDirWriter, FailureLeavesNothingAtTheTargetAndKeepsAnOldScene) {
  TempDir src, dst;
  WriteFileSet(GoodVggFiles(), src.path());
  const ImportedScene imp = ReadVggDirectory(src.path());
  // A scene the loader refuses (a point outside its image) fails validation after it was built.
  Scene bad = imp.scene;
  bad.views[1].points[0].x = 500;
  const fs::path out = dst / "scene";
  try {
    WriteSceneDirAtomic(bad, imp.image_sources, out, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not pass validation"));
    EXPECT_THAT(e.what(), HasSubstr("outside the 64x48 image"));
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(HiddenEntries(dst.path()).empty());

  // With --force over a good scene: the failure keeps the old scene intact.
  WriteSceneDirAtomic(imp.scene, imp.image_sources, out, {});
  const std::string before = sv::ReadFile(out / "scene.json");
  EXPECT_THROW(WriteSceneDirAtomic(bad, imp.image_sources, out, {.force = true}), InputError);
  EXPECT_EQ(sv::ReadFile(out / "scene.json"), before);
  EXPECT_TRUE(HiddenEntries(dst.path()).empty());

  // A missing source image (an I/O failure mid-copy) also leaves nothing.
  std::vector<fs::path> sources = imp.image_sources;
  sources[2] = src / "images/gone.png";
  EXPECT_THROW(WriteSceneDirAtomic(imp.scene, sources, dst / "other", {}), InputError);
  EXPECT_FALSE(fs::exists(dst / "other"));
  EXPECT_TRUE(HiddenEntries(dst.path()).empty());
}

// ---- Real data: Merton College I. ----

// Reads a whitespace table of a real data file independently of the importer.
std::vector<std::vector<std::string>> ReadTokens(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> row;
    for (std::string t; ss >> t;)
      row.push_back(t);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

TEST(VggImportMerton, ThreeViewsWithIdsFollowingTheContract) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  const auto start = std::chrono::steady_clock::now();
  const ImportedScene imp = ReadVggDirectory(dir);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::cout << "[ merton ] ReadVggDirectory: " << ms << " ms\n" << FormatImportReport(imp.report);

  ASSERT_EQ(imp.scene.views.size(), 3u);
  EXPECT_EQ(imp.scene.name, "merton_college");
  EXPECT_EQ(imp.report.ids, 717u);
  // Data README: 476 points in 2 views, 241 in all 3.
  EXPECT_EQ(imp.report.points_by_views, (std::vector<size_t>{0, 0, 476, 241}));
  EXPECT_EQ(imp.scene.NumScenePoints(), 717u);

  const auto nview = ReadTokens(dir / "2D/nview-corners");
  ASSERT_EQ(nview.size(), 717u);
  for (int v = 0; v < 3; ++v) {
    SCOPED_TRACE("view " + std::to_string(v));
    const SceneView& view = imp.scene.views[v];
    EXPECT_EQ(view.width, 1024);
    EXPECT_EQ(view.height, 768);
    EXPECT_EQ(view.image, "00" + std::to_string(v) + ".jpg");
    const auto corners = ReadTokens(dir / ("2D/00" + std::to_string(v + 1) + ".corners"));
    size_t tracked = 0;
    for (const auto& row : nview)
      tracked += row[v] != "*";
    EXPECT_EQ(view.points.size(), tracked);
    // Every point: id k = row k, at the corner that row names, to the digit.
    for (const ViewPoint& p : view.points) {
      ASSERT_GE(p.id, 0);
      ASSERT_LT(p.id, 717);
      const std::string& idx = nview[p.id][v];
      ASSERT_NE(idx, "*") << "id " << p.id;
      const auto& c = corners.at(std::stoul(idx));
      EXPECT_EQ(p.x, std::stod(c[0])) << "id " << p.id;
      EXPECT_EQ(p.y, std::stod(c[1])) << "id " << p.id;
    }
  }
  EXPECT_EQ(imp.scene.views[0].points.size(), 575u);
  EXPECT_EQ(imp.scene.views[1].points.size(), 626u);
  EXPECT_EQ(imp.scene.views[2].points.size(), 474u);
  // Row 0 is "0 * 0": corner 0 of views 1 and 3 (7.1879000e+02 2.6309600e+02 in 001.corners).
  const auto p0 = imp.scene.views[0].FindPoint(0);
  ASSERT_TRUE(p0);
  EXPECT_EQ(imp.scene.views[0].points[*p0].x, 718.79);
  EXPECT_EQ(imp.scene.views[0].points[*p0].y, 263.096);
  EXPECT_FALSE(imp.scene.views[1].FindPoint(0));
  EXPECT_TRUE(imp.scene.views[2].FindPoint(0));
  EXPECT_EQ(imp.scene.SharedPoints(0, 1).size() + imp.scene.SharedPoints(0, 2).size() +
                imp.scene.SharedPoints(1, 2).size(),
            476u + 3u * 241u);

  EXPECT_EQ(imp.report.snap.segments, 655u + 634u + 719u);
  EXPECT_EQ(imp.report.line_matches.rows, 295u);
  size_t edges = 0;
  for (const auto& v : imp.scene.views)
    edges += v.edges.size();
  // The snapped segments, and the chains of tracked corners that segments pass through.
  EXPECT_EQ(edges, imp.report.snap.snapped + imp.report.snap.chain_edges);
  EXPECT_GT(imp.report.snap.chain_edges, imp.report.snap.snapped);

  TempDir tmp;
  const auto write_start = std::chrono::steady_clock::now();
  WriteSceneDirAtomic(imp.scene, imp.image_sources, tmp / "merton", {});
  std::cout << "[ merton ] WriteSceneDirAtomic (copy, fsync, validate, rename): "
            << std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                         write_start)
                   .count()
            << " ms\n";
  const Scene loaded = LoadScene(tmp / "merton");
  ASSERT_EQ(loaded.views.size(), 3u);
  for (int v = 0; v < 3; ++v) {
    EXPECT_EQ(loaded.views[v].points.size(), imp.scene.views[v].points.size());
    EXPECT_EQ(loaded.views[v].pixels.cols, 1024);
    EXPECT_EQ(sv::ReadFile(tmp / "merton" / loaded.views[v].image),
              sv::ReadFile(dir / ("images/00" + std::to_string(v + 1) + ".jpg")));
  }
}

}  // namespace
}  // namespace sv::vgg
