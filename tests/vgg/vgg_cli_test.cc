// `sparseview import vgg` run as a user would: exit codes, messages, what is (not) left at --out,
// and the written scene read back by `sparseview info`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/util/fs.h"
#include "tests/testing/testing.h"
#include "tests/vgg/vgg_fixture.h"

namespace sv {
namespace {

namespace fs = std::filesystem;
using ::sv::testing::CliResult;
using ::sv::testing::FileSet;
using ::sv::testing::GoodVggFiles;
using ::sv::testing::RunCli;
using ::sv::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string ReplaceLine(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::string out, row;
  for (int i = 1; std::getline(in, row); ++i)
    out += (i == line ? with : row) + "\n";
  return out;
}

TEST(VggCli, MertonImportThenInfo) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  TempDir tmp;
  const fs::path out = tmp / "m";
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = RunCli({"import", "vgg", dir.string(), "--out", out.string()});
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "[ merton ] sparseview import vgg: " << s << " s wall (process)\n" << r.out;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("view 0: images/001.jpg 1024x768, 575 points (of 643 corners"));
  EXPECT_THAT(r.out,
              HasSubstr("717 ids (rows of 2D/nview-corners): 476 seen in 2 views, 241 in 3+"));
  EXPECT_THAT(r.out, HasSubstr("edges: "));
  EXPECT_EQ(Entries(out),
            (std::vector<std::string>{"000.jpg", "001.jpg", "002.jpg", "scene.json"}));
  EXPECT_EQ(Entries(tmp.path()), (std::vector<std::string>{"m"}));  // No temporaries left.

  const CliResult info = RunCli({"info", out.string(), "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  ASSERT_EQ(j["views"].size(), 3u);
  EXPECT_EQ(j["views"][0]["points"], 575);
  EXPECT_EQ(j["views"][1]["points"], 626);
  EXPECT_EQ(j["views"][2]["points"], 474);
  EXPECT_EQ(j["views"][1]["width"], 1024);
  EXPECT_EQ(j["points"]["total"], 717);
  EXPECT_EQ(j["points"]["by_views_seen"]["2"], 476);
  EXPECT_EQ(j["points"]["by_views_seen"]["3"], 241);
  const CliResult text = RunCli({"info", out.string()});
  EXPECT_EQ(text.exit_code, 0) << text.err;
  std::cout << text.out;

  // Again into the same place: refused, then replaced with --force.
  const CliResult again = RunCli({"import", "vgg", dir.string(), "--out", out.string()});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_THAT(again.err, HasSubstr("already exists and is not empty; pass --force"));
  const CliResult forced =
      RunCli({"import", "vgg", dir.string(), "--out", out.string(), "--force", "--name", "merton"});
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_THAT(forced.out, HasSubstr("wrote scene \"merton\""));
  EXPECT_EQ(Entries(tmp.path()), (std::vector<std::string>{"m"}));
}

// `--densify-views`: guided matching among the named views (core/matching), reported per
// direction, recorded in scene.json, matches marked "guided"; a view that does not exist is an
// error that writes nothing.
TEST(VggCli, MertonImportDensified) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  TempDir tmp;
  const fs::path out = tmp / "m";
  const CliResult r =
      RunCli({"import", "vgg", dir.string(), "--out", out.string(), "--densify-views", "0,2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::cout << r.out;
  EXPECT_THAT(r.out, HasSubstr("observations added by guided matching along epipolar lines"));
  EXPECT_THAT(r.out, HasSubstr("view 0 -> 2: "));
  EXPECT_THAT(r.out, HasSubstr("view 2 -> 0: "));
  EXPECT_THAT(r.out, Not(HasSubstr("view 0 -> 1")));
  const auto j = nlohmann::json::parse(sv::ReadFile(out / "scene.json"));
  const auto& d = j["densified"];
  ASSERT_TRUE(d.is_object());
  EXPECT_EQ(d["directions"].size(), 2u);
  int guided = 0;
  for (const auto& v : j["views"])
    for (const auto& p : v["points"])
      guided += p.value("guided", false) ? 1 : 0;
  EXPECT_EQ(guided, d["observations_added"].get<int>());
  EXPECT_GT(guided, 150);
  for (const auto& p : j["views"][1]["points"])
    EXPECT_FALSE(p.value("guided", false));  // View 1 took no part.

  const CliResult bad = RunCli(
      {"import", "vgg", dir.string(), "--out", (tmp / "b").string(), "--densify-views", "0,7"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--densify-views: view 7 does not exist (accepted: 0..2)"));
  EXPECT_FALSE(fs::exists(tmp / "b"));
}

TEST(VggCli, VariationsImportAndPassInfo) {
  // Dataset prefix, greyscale PGM, extra line columns, a README with wrong counts.
  FileSet files;
  for (auto& [path, bytes] : GoodVggFiles()) {
    if (path.rfind("images/", 0) == 0) continue;
    std::string p = path;
    p.replace(3, 0, "house.");
    files[p] = bytes;
  }
  for (int v = 1; v <= 3; ++v) {
    files["images/house.00" + std::to_string(v) + ".pgm"] =
        sv::testing::EncodeImage(".pgm", 64, 48, true);
    std::string& lines = files["2D/house.00" + std::to_string(v) + ".lines"];
    std::istringstream in(lines);
    std::string out, row;
    while (std::getline(in, row))
      out += row + "   17   0.0\n";  // Two extra columns.
    lines = out;
  }
  files["2D/README-2D"] = "house.nview-corners: 10 columns\n";
  TempDir src, dst;
  sv::testing::WriteFileSet(files, src.path());
  const CliResult r = RunCli({"import", "vgg", src.path().string(), "--out", (dst / "s").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("view 1: images/house.002.pgm 64x48, 4 points (of 5 corners in "
                               "2D/house.002.corners), 2 edges from 2 segments"));
  EXPECT_THAT(r.out, HasSubstr("edges: 6 snapped, 6 dropped of 12 segments"));
  const CliResult info = RunCli({"info", (dst / "s").string(), "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["views"][1]["image"], "001.pgm");
}

struct BadCase {
  std::string name;
  std::function<void(FileSet&)> mutate;
  std::vector<std::string> message;  // Substrings of stderr.
};

// Names the case in test listings (CTest discovers the tests from them).
void PrintTo(const BadCase& c, std::ostream* os) {
  *os << c.name;
}

class VggCliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(VggCliBadInput, ExitsTwoWithTheMessageAndLeavesNothing) {
  const BadCase& c = GetParam();
  FileSet files = GoodVggFiles();
  c.mutate(files);
  TempDir src, dst;
  sv::testing::WriteFileSet(files, src.path());
  const fs::path out = dst / "scene";
  const CliResult r = RunCli({"import", "vgg", src.path().string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("sparseview: error: "));
  for (const std::string& m : c.message)
    EXPECT_THAT(r.err, HasSubstr(m));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(Entries(dst.path()).empty());  // Not even a temporary directory.
  EXPECT_EQ(r.out, "");
}

std::string Truncated(const std::string& bytes, double keep) {
  return bytes.substr(0, static_cast<size_t>(bytes.size() * keep));
}

INSTANTIATE_TEST_SUITE_P(
    Classes, VggCliBadInput,
    ::testing::Values(
        BadCase{
            "NonFiniteCoordinate",
            [](FileSet& f) { f["2D/002.corners"] = ReplaceLine(f["2D/002.corners"], 2, "1 inf"); },
            {"2D/002.corners:2: column 2: \"inf\" is not finite", "accepted: finite decimal"}},
        BadCase{
            "NotANumber",
            [](FileSet& f) { f["2D/001.lines"] = ReplaceLine(f["2D/001.lines"], 3, "1 2 x3 4"); },
            {"2D/001.lines:3: column 3: \"x3\" is not a number"}},
        BadCase{
            "RaggedRow",
            [](FileSet& f) { f["2D/003.corners"] = ReplaceLine(f["2D/003.corners"], 2, "1 2 3"); },
            {"2D/003.corners:2: 3 columns, but line 1 has 2"}},
        BadCase{"IndexOutOfRange",
                [](FileSet& f) {
                  f["2D/nview-corners"] = ReplaceLine(f["2D/nview-corners"], 2, "1 9 *");
                },
                {"nview-corners:2: column 2 (view 1, 002.corners): corner index 9 is out of range",
                 "has 5 corners (accepted: 0..4, or *)"}},
        BadCase{"DuplicateCornerInAView",
                [](FileSet& f) {
                  f["2D/nview-corners"] = ReplaceLine(f["2D/nview-corners"], 5, "* 0 3");
                },
                {"nview-corners:5: column 2 (view 1, 002.corners): corner 0 is already scene "
                 "point 1 (line 2)"}},
        BadCase{"ColumnCountMismatch",
                [](FileSet& f) {
                  f["2D/nview-corners"] = sv::testing::Table({{"0", "*", "1", "*"}});
                },
                {"nview-corners:1: 4 columns, but 3 views were found",
                 "accepted: one column per view"}},
        BadCase{
            "LineIndexOutOfRange",
            [](FileSet& f) { f["2D/nview-lines"] = ReplaceLine(f["2D/nview-lines"], 3, "7 1 *"); },
            {"nview-lines:3: column 1 (view 0): line index 7 is out of range", "has 7 segments"}},
        BadCase{"MissingImage",
                [](FileSet& f) { f.erase("images/003.png"); },
                {"no image for view 2", "looked for 003.{pgm,ppm,pnm,jpg,jpeg,png}"}},
        BadCase{"UndecodableImage",
                [](FileSet& f) { f["images/001.png"] = "GIF89a..."; },
                {"001.png (image of view 0): not a PNG, JPEG or PGM/PPM image"}},
        BadCase{"TruncatedPng",
                [](FileSet& f) { f["images/001.png"] = Truncated(f["images/001.png"], 0.6); },
                {"001.png (image of view 0): cannot be decoded"}},
        BadCase{"TruncatedJpeg",
                [](FileSet& f) {
                  f.erase("images/002.png");
                  f["images/002.jpg"] =
                      Truncated(sv::testing::EncodeImage(".jpg", 64, 48, false), 0.7);
                },
                {"002.jpg (image of view 1): truncated or corrupt JPEG"}},
        BadCase{"ImageTooSmallForItsCorners",
                [](FileSet& f) {
                  f["images/002.png"] = sv::testing::EncodeImage(".png", 20, 16, false);
                },
                {"2D/002.corners:3: corner 2 at (24, 22) is outside", "which is 20x16",
                 "is it the right image?"}},
        BadCase{"FewerThanTwoViews",
                [](FileSet& f) {
                  f.erase("2D/002.corners");
                  f.erase("2D/003.corners");
                },
                {"found 1 per-view corner file (*.corners); a scene needs at least two views"}},
        BadCase{"NoMatches",
                [](FileSet& f) { f.erase("2D/nview-corners"); },
                {"no nview-corners file"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(VggCli, BadArgumentsExitTwo) {
  TempDir src, dst;
  sv::testing::WriteFileSet(GoodVggFiles(), src.path());
  const std::string out = (dst / "s").string();
  for (const std::string tol : {"-1", "nan", "inf"}) {
    const CliResult r =
        RunCli({"import", "vgg", src.path().string(), "--out", out, "--snap-tolerance", tol});
    EXPECT_EQ(r.exit_code, 2) << tol;
    EXPECT_THAT(r.err, HasSubstr("snap tolerance")) << tol;
  }
  CliResult r =
      RunCli({"import", "vgg", src.path().string(), "--out", out, "--snap-tolerance", "abc"});
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({"import", "vgg", src.path().string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--out"));
  r = RunCli({"import", "vgg", (src / "nope").string(), "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not a directory"));
  r = RunCli({"import", "tiff", src.path().string(), "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Entries(dst.path()).empty());

  // An --out whose parent cannot be created (a file stands in the way) is bad input too.
  std::ofstream(dst / "file") << "x";
  r = RunCli({"import", "vgg", src.path().string(), "--out", (dst / "file" / "s").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("cannot create the parent directory"));
  fs::remove(dst / "file");

  // A non-empty directory that is not a scene is refused even with --force, and kept.
  fs::create_directories(dst / "keep");
  std::ofstream(dst / "keep" / "notes.txt") << "mine";
  r = RunCli({"import", "vgg", src.path().string(), "--out", (dst / "keep").string(), "--force"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("without scene.json; refusing to replace it even with --force"));
  EXPECT_TRUE(fs::exists(dst / "keep" / "notes.txt"));
}

}  // namespace
}  // namespace sv
