// The one scene loader: valid scenes round-trip, every class of bad input is refused with a
// message naming the file, the field and the value, through the library and the command line.
#include "core/scene/scene_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/util/error.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

cv::Mat TestImage(int w, int h) {
  cv::Mat img(h, w, CV_8UC3);
  cv::randu(img, 0, 255);
  return img;
}

// A valid two-view scene with images on disk; tests break one thing at a time.
json ValidDoc() {
  json doc = {{"format", "sparseview-scene"}, {"version", 1}, {"name", "t"}};
  for (int i = 0; i < 2; ++i) {
    json pts = json::array();
    for (int k = 0; k < 5; ++k)
      pts.push_back({{"id", k}, {"x", 3.0 + 7 * k}, {"y", 2.5 + 4 * k}});
    doc["views"].push_back({{"image", "v" + std::to_string(i) + ".png"},
                            {"width", 40},
                            {"height", 30},
                            {"points", pts},
                            {"edges", {{0, 1}, {1, 2}}}});
  }
  return doc;
}

void WriteDoc(const fs::path& dir, const json& doc) {
  std::ofstream(dir / "scene.json") << doc.dump();
}

class SceneIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 2; ++i)
      cv::imwrite((dir_ / ("v" + std::to_string(i) + ".png")).string(), TestImage(40, 30));
  }
  // Loads `doc` and returns the error message ("" when it loads). Every refusal is checked
  // through the command line too: exit code 2 and the same message on stderr.
  std::string LoadError(const json& doc) {
    WriteDoc(dir_.path(), doc);
    return LoadErrorOfDir(dir_.path());
  }
  static std::string LoadErrorOfDir(const fs::path& dir) {
    std::string message;
    try {
      LoadScene(dir);
    } catch (const InputError& e) {
      message = e.what();
    }
    const auto cli = testing::RunCli({"info", dir.string()});
    if (message.empty()) {
      EXPECT_EQ(cli.exit_code, 0) << cli.err;
    } else {
      EXPECT_EQ(cli.exit_code, 2) << cli.err;
      EXPECT_THAT(cli.err, HasSubstr("sparseview: error: " + message));
    }
    return message;
  }
  testing::TempDir dir_;
};

TEST_F(SceneIoTest, ValidSceneLoadsAndRoundTrips) {
  WriteDoc(dir_.path(), ValidDoc());
  const Scene s = LoadScene(dir_.path());
  ASSERT_EQ(s.views.size(), 2u);
  EXPECT_EQ(s.views[1].points[4].id, 4);
  EXPECT_DOUBLE_EQ(s.views[1].points[4].x, 31.0);
  EXPECT_EQ(s.views[0].pixels.cols, 40);
  EXPECT_EQ(s.views[0].pixels.channels(), 3);
  EXPECT_EQ(s.NumScenePoints(), 5u);
  EXPECT_EQ(s.SharedPoints(0, 1).size(), 5u);

  testing::TempDir out;
  WriteScene(s, out.path());
  const Scene t = LoadScene(out.path());
  EXPECT_EQ(SceneToJson(t), SceneToJson(s));
  EXPECT_EQ(cv::norm(t.views[0].pixels, s.views[0].pixels, cv::NORM_INF), 0.0);  // PNG: lossless
}

TEST_F(SceneIoTest, UnknownFieldsArePreservedForExtensions) {
  json doc = ValidDoc();
  doc["regions"] = {{"note", "future extension"}};
  doc["views"][0]["tjunctions"] = json::array({1, 2});
  WriteDoc(dir_.path(), doc);
  const Scene s = LoadScene(dir_.path());
  EXPECT_EQ(s.extra["regions"]["note"], "future extension");
  EXPECT_EQ(SceneToJson(s)["views"][0]["tjunctions"], json::array({1, 2}));
}

TEST_F(SceneIoTest, GuidedObservationsRoundTripAndAreChecked) {
  json doc = ValidDoc();
  doc["views"][1]["points"][2]["guided"] = true;
  WriteDoc(dir_.path(), doc);
  const Scene s = LoadScene(dir_.path());
  EXPECT_TRUE(s.views[1].points[2].guided);
  EXPECT_FALSE(s.views[1].points[1].guided);
  const json back = SceneToJson(s);
  EXPECT_EQ(back["views"][1]["points"][2]["guided"], true);
  EXPECT_FALSE(back["views"][1]["points"][1].contains("guided"));  // Detected: field omitted.
  doc["views"][1]["points"][2]["guided"] = "yes";
  EXPECT_THAT(LoadError(doc),
              HasSubstr("views[1].points[2].guided: expected true or false, got the string"));
}

TEST_F(SceneIoTest, PointsOnTheImageBorderWithinToleranceAreAccepted) {
  json doc = ValidDoc();
  doc["views"][0]["points"][0]["x"] = -0.5 - 0.9;
  doc["views"][0]["points"][1]["y"] = 29.5 + 0.9;
  EXPECT_EQ(LoadError(doc), "");
}

TEST_F(SceneIoTest, MissingDirectoryOrSceneJson) {
  EXPECT_THAT(LoadErrorOfDir(dir_ / "nope"), HasSubstr("not a scene directory"));
  EXPECT_THAT(LoadErrorOfDir(dir_.path()), HasSubstr("scene.json: missing"));
  fs::create_directory(dir_ / "scene.json");
  EXPECT_THAT(LoadErrorOfDir(dir_.path()), HasSubstr("scene.json: not a regular file"));
}

TEST_F(SceneIoTest, InvalidJson) {
  std::ofstream(dir_ / "scene.json") << "{\"version\": 1, \"views\": [";
  EXPECT_THAT(LoadErrorOfDir(dir_.path()), HasSubstr("scene.json: not valid JSON"));
}

TEST_F(SceneIoTest, WrongTypes) {
  json doc = ValidDoc();
  doc["views"][1]["points"][3]["x"] = "12";
  EXPECT_THAT(LoadError(doc),
              HasSubstr("views[1].points[3].x: expected a finite number, got the string \"12\""));
  doc = ValidDoc();
  doc["views"] = {{"a", 1}};
  EXPECT_THAT(LoadError(doc), HasSubstr("views: expected an array of views"));
  doc = ValidDoc();
  doc["views"][0]["points"][2]["id"] = 1.5;
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].points[2].id: expected an integer"));
  doc = ValidDoc();
  doc["views"][0]["points"][2]["id"] = -3;
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].points[2].id: expected an integer in [0, "));
  doc = ValidDoc();
  doc["views"][0]["width"] = "40";
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].width: expected an integer"));
  doc = ValidDoc();
  doc["views"][0].erase("height");
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].height: missing (required)"));
  doc = ValidDoc();
  doc["version"] = 2;
  EXPECT_THAT(LoadError(doc), HasSubstr("unsupported scene format version 2"));
  doc = ValidDoc();
  doc["views"][0]["edges"][0] = {1, 2, 3};
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].edges[0]: expected a pair [id, id]"));
}

TEST_F(SceneIoTest, NonFiniteCoordinates) {
  // JSON has no NaN or infinity literals; an overflowing number is how a writer produces one.
  WriteDoc(dir_.path(), ValidDoc());
  std::string text = ValidDoc().dump();
  const std::string needle = "\"x\":10.0";
  ASSERT_NE(text.find(needle), std::string::npos);
  text.replace(text.find(needle), needle.size(), "\"x\":1e999");
  std::ofstream(dir_ / "scene.json") << text;
  const std::string message = LoadErrorOfDir(dir_.path());
  EXPECT_THAT(message, HasSubstr("scene.json: not valid JSON"));
  EXPECT_THAT(message, HasSubstr("number overflow parsing '1e999'"));
  json doc = ValidDoc();
  doc["views"][0]["points"][1]["y"] = nullptr;  // How NaN is written by nlohmann-json.
  EXPECT_THAT(LoadError(doc),
              HasSubstr("views[0].points[1].y: expected a finite number, got null"));
}

TEST_F(SceneIoTest, PointOutsideTheImage) {
  json doc = ValidDoc();
  doc["views"][1]["points"][2]["x"] = 41.0;
  EXPECT_THAT(LoadError(doc), HasSubstr("views[1].points[2]: point id 2 at (41, 10.5) is outside "
                                        "the 40x30 image"));
  doc = ValidDoc();
  doc["views"][0]["points"][0]["y"] = -2.0;
  EXPECT_THAT(LoadError(doc), HasSubstr("is outside the 40x30 image"));
}

TEST_F(SceneIoTest, DuplicateIdsInAView) {
  json doc = ValidDoc();
  doc["views"][0]["points"][3]["id"] = 1;
  EXPECT_THAT(LoadError(doc),
              HasSubstr("views[0].points[3].id: duplicate point id 1 in this view"));
}

TEST_F(SceneIoTest, BadEdges) {
  json doc = ValidDoc();
  doc["views"][0]["edges"].push_back({2, 99});
  EXPECT_THAT(LoadError(doc), HasSubstr("views[0].edges[2]: edge names point id 99, which this "
                                        "view does not have"));
  doc = ValidDoc();
  doc["views"][1]["edges"].push_back({3, 3});
  EXPECT_THAT(LoadError(doc), HasSubstr("views[1].edges[2]: edge connects point id 3 to itself"));
}

TEST_F(SceneIoTest, ImageMissingUndecodableOrWrongSize) {
  json doc = ValidDoc();
  doc["views"][1]["image"] = "absent.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("views[1].image: image file \"absent.png\" is missing"));

  std::ofstream(dir_ / "text.png") << "this is not an image";
  doc = ValidDoc();
  doc["views"][0]["image"] = "text.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("\"text.png\" is not a PNG, JPEG or PGM/PPM image"));

  // A PNG whose header is intact but whose data is truncated.
  std::vector<unsigned char> png;
  cv::imencode(".png", TestImage(40, 30), png);
  std::ofstream(dir_ / "cut.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), 60);
  doc["views"][0]["image"] = "cut.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("\"cut.png\" cannot be decoded"));

  cv::imwrite((dir_ / "big.png").string(), TestImage(41, 30));
  doc["views"][0]["image"] = "big.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("\"big.png\" is 41x30 but the view declares 40x30"));
}

TEST_F(SceneIoTest, PixelBombsAreRefusedBeforeDecoding) {
  json doc = ValidDoc();
  WriteDoc(dir_.path(), doc);
  LoadSceneOptions opt;
  opt.max_image_pixels = 1000;
  try {
    LoadScene(dir_.path(), opt);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("has 1200 pixels, more than the limit of 1000"));
  }
}

TEST_F(SceneIoTest, PathsEscapingTheSceneDirectory) {
  json doc = ValidDoc();
  doc["views"][0]["image"] = "../v0.png";
  EXPECT_THAT(LoadError(doc),
              HasSubstr("views[0].image: \"../v0.png\" escapes the scene directory"));
  doc["views"][0]["image"] = "/etc/passwd";
  EXPECT_THAT(LoadError(doc), HasSubstr("\"/etc/passwd\" escapes the scene directory"));
  doc["views"][0]["image"] = "sub/../../x.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("escapes the scene directory"));

  testing::TempDir outside;
  cv::imwrite((outside / "o.png").string(), TestImage(40, 30));
  fs::create_symlink(outside / "o.png", dir_ / "link.png");
  doc["views"][0]["image"] = "link.png";
  EXPECT_THAT(LoadError(doc), HasSubstr("\"link.png\" resolves outside the scene directory"));
}

TEST_F(SceneIoTest, FewerThanTwoViews) {
  json doc = ValidDoc();
  doc["views"].erase(1);
  EXPECT_THAT(LoadError(doc), HasSubstr("views: a scene needs at least two views, got 1"));
}

TEST_F(SceneIoTest, WriteSceneRefusesEscapingPaths) {
  WriteDoc(dir_.path(), ValidDoc());
  Scene s = LoadScene(dir_.path());
  s.views[0].image = "../evil.png";
  testing::TempDir out;
  EXPECT_THROW(WriteScene(s, out / "scene"), InputError);
  EXPECT_FALSE(fs::exists(out / "evil.png"));
  EXPECT_FALSE(fs::exists(out / "scene" / "scene.json"));
}

// The command line maps the loader's refusals to exit code 2 with the message on stderr.
TEST_F(SceneIoTest, InfoCommandExitCodes) {
  WriteDoc(dir_.path(), ValidDoc());
  auto ok = testing::RunCli({"info", dir_.path().string()});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_THAT(ok.out, HasSubstr("2 views"));
  EXPECT_THAT(ok.out, HasSubstr("0-1: 5"));

  json doc = ValidDoc();
  doc["views"][0]["points"][0]["id"] = 1;
  WriteDoc(dir_.path(), doc);
  auto bad = testing::RunCli({"info", dir_.path().string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("sparseview: error: "));
  EXPECT_THAT(bad.err, HasSubstr("views[0].points[1].id: duplicate point id 1"));

  auto usage = testing::RunCli({"info"});
  EXPECT_EQ(usage.exit_code, 2);
  auto missing = testing::RunCli({"info", (dir_ / "nope").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("not a scene directory"));
}

// Shared ids counted for every pair in one pass: the same as SharedPoints pair by pair.
TEST(Scene, SharedPointCountsMatchSharedPoints) {
  Scene s;
  const std::vector<std::vector<PointId>> ids = {{0, 1, 2, 3, 9}, {2, 3, 4, 9}, {7}, {9, 0, 4, 3}};
  for (const auto& list : ids) {
    SceneView v;
    for (PointId id : list)
      v.points.push_back({id, 1.0, 2.0});
    s.views.push_back(v);
  }
  const std::vector<int> counts = s.SharedPointCounts();
  ASSERT_EQ(counts.size(), 16u);
  for (size_t i = 0; i < 4; ++i)
    for (size_t j = i + 1; j < 4; ++j)
      EXPECT_EQ(counts[i * 4 + j], int(s.SharedPoints(i, j).size())) << i << " " << j;
  EXPECT_EQ(counts[0 * 4 + 3], 3);
  EXPECT_EQ(counts[1 * 4 + 2], 0);
  EXPECT_EQ(s.NumScenePoints(), 7u);
}

// ParseSceneText parses the views of a scene apart (on a few threads): the scene it gives is the
// one the whole-document parse gives, in order, with every view's extra fields; refusals carry
// the same message (the fuzz target scene_json checks the same on arbitrary bytes).
TEST(Scene, ParseSceneTextEqualsTheWholeDocumentParse) {
  json doc = ValidDoc();
  for (int i = 2; i < 9; ++i) {
    json v = doc["views"][0];
    v["image"] = "v" + std::to_string(i) + ".png";
    v["note"] = {{"i", i}, {"s", "[{\"views\": ]"}};
    doc["views"].push_back(v);
  }
  doc["extra_top"] = {1, 2, {{"views", json::array()}}};
  const std::string text = doc.dump(2);
  const Scene split = ParseSceneText(text, "scene.json");
  const Scene whole = ParseSceneJson(json::parse(text), "scene.json");
  EXPECT_EQ(SceneToJson(split), SceneToJson(whole));
  ASSERT_EQ(split.views.size(), 9u);
  EXPECT_EQ(split.views[8].image, "v8.png");
  EXPECT_EQ(split.views[5].extra["note"]["i"], 5);

  json bad = doc;
  bad["views"][6]["width"] = -3;
  bad["views"][3]["points"][1]["x"] = "left";
  std::string message;
  try {
    (void)ParseSceneText(bad.dump(), "scene.json");
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_THAT(message, ::testing::HasSubstr("views[3].points[1].x"));  // The first bad view.
  std::string syntax;
  try {
    (void)ParseSceneText(text.substr(0, text.size() / 2), "scene.json");
  } catch (const InputError& e) {
    syntax = e.what();
  }
  EXPECT_THAT(syntax, ::testing::HasSubstr("scene.json: not valid JSON"));
  EXPECT_THAT(syntax, ::testing::HasSubstr("line "));
}

}  // namespace
}  // namespace sv
