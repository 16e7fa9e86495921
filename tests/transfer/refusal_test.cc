// Every refusal of the transfer engine, with its exception type, field and message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/util/error.h"
#include "core/util/fs.h"
#include "tests/testing/testing.h"
#include "tests/transfer/fixture.h"

namespace sv {
namespace {

using namespace testing_transfer;
using ::testing::HasSubstr;

nlohmann::json SeedsJson(const SeedsDocument& d) {
  nlohmann::json j = {{"width", d.width}, {"height", d.height}, {"seeds", nlohmann::json::array()}};
  for (const auto& s : d.seeds)
    j["seeds"].push_back({{"id", s.id}, {"x", s.x}, {"y", s.y}});
  return j;
}

template <class E>
std::string Message(const std::function<void()>& f, std::string* field = nullptr) {
  try {
    f();
  } catch (const E& e) {
    if (field) *field = e.field();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

class Refusal : public ::testing::Test {
 protected:
  void SetUp() override {
    auto rng = sv::testing::TestRng();
    X_ = RandomScene(rng, 200);
    in_ =
        MakeInstance(X_, {ArcCam(-0.35), ArcCam(0.35), ArcCam(0.8)}, ArcCam(0.1, 35), 0.0, 30, rng);
  }
  std::string Geometry(const nlohmann::json& body, TransferOptions opt = {}) {
    return Message<GeometryError>([&] { RunTransferRequest(in_.scene, in_.geometry, body, opt); },
                                  &field_);
  }
  std::string Input(const nlohmann::json& body) {
    return Message<InputError>([&] { RunTransferRequest(in_.scene, in_.geometry, body); }, &field_);
  }
  std::vector<Eigen::Vector3d> X_;
  Instance in_;
  std::string field_;
};

TEST_F(Refusal, MalformedDocuments) {
  EXPECT_THAT(Input(nlohmann::json::array()), HasSubstr("must be a JSON object"));
  nlohmann::json j = SeedsJson(in_.doc);
  j.erase("width");
  EXPECT_THAT(Input(j), HasSubstr("width: missing"));
  j = SeedsJson(in_.doc);
  j["height"] = 0;
  EXPECT_THAT(Input(j), HasSubstr("height: must be in [1, 65536], got 0"));
  j = SeedsJson(in_.doc);
  j["width"] = 12.5;
  EXPECT_THAT(Input(j), HasSubstr("width: must be an integer"));
  j = SeedsJson(in_.doc);
  j["seeds"] = "x";
  EXPECT_THAT(Input(j), HasSubstr("seeds: must be an array"));
  j = SeedsJson(in_.doc);
  j["seeds"][3].erase("y");
  EXPECT_THAT(Input(j), HasSubstr("seeds[3].y: missing"));
  EXPECT_EQ(field_, "seeds[3].y");
  j = SeedsJson(in_.doc);
  j["seeds"][2]["id"] = "7";
  EXPECT_THAT(Input(j), HasSubstr("seeds[2].id: must be an integer point id"));
  j = SeedsJson(in_.doc);
  j["sources"] = {0, 0};
  EXPECT_THAT(Input(j), HasSubstr("duplicate view index 0"));
  j = SeedsJson(in_.doc);
  j["method"] = "magic";
  EXPECT_THAT(Input(j),
              HasSubstr("unknown transfer method 'magic' (accepted: all-seeds, paper, epipolar)"));
}

// "withhold": views that take no part. Malformed lists, a withheld source and a view that does
// not exist are refused; without "sources" the automatic choice passes over them.
TEST_F(Refusal, WithheldViews) {
  nlohmann::json j = SeedsJson(in_.doc);
  j["withhold"] = "2";
  EXPECT_THAT(Input(j), HasSubstr("withhold: must be an array of view indices"));
  j["withhold"] = {2, 2};
  EXPECT_THAT(Input(j), HasSubstr("withhold[1]: duplicate view index 2"));
  j["withhold"] = {-1};
  EXPECT_THAT(Input(j), HasSubstr("withhold[0]: must be a non-negative view index"));
  j["sources"] = {0, 1};
  j["withhold"] = {1};
  EXPECT_THAT(Input(j), HasSubstr("withhold[0]: view 1 is also a source"));
  EXPECT_EQ(field_, "withhold[0]");
  j.erase("sources");
  j["withhold"] = {7};
  EXPECT_THAT(Geometry(j), HasSubstr("withhold[0]: view 7 does not exist"));
  // Sources from the options (as `--sources` gives them) against the document's withheld view.
  j["withhold"] = {1};
  TransferOptions opt;
  opt.sources = {0, 1};
  EXPECT_THAT(Message<InputError>([&] { RunTransferRequest(in_.scene, in_.geometry, j, opt); }),
              HasSubstr("sources: view 1 is withheld"));
  // The automatic choice: all three views share the seeds; view 1 withheld leaves 0 and 2.
  const nlohmann::json all = RunTransferRequest(in_.scene, in_.geometry, SeedsJson(in_.doc));
  ASSERT_EQ(all["sources"].size(), 3u);
  const nlohmann::json r = RunTransferRequest(in_.scene, in_.geometry, j);
  ASSERT_EQ(r["sources"].size(), 2u);
  EXPECT_EQ(r["sources"][0]["view"], 0);
  EXPECT_EQ(r["sources"][1]["view"], 2);
}

TEST_F(Refusal, NonFiniteAndAbsurdCoordinates) {
  nlohmann::json j = SeedsJson(in_.doc);
  j["seeds"][4]["x"] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Input(j), HasSubstr("seeds[4].x: must be finite, got nan"));
  j = SeedsJson(in_.doc);
  j["seeds"][5]["y"] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(Input(j), HasSubstr("seeds[5].y: must be finite, got inf"));
  j = SeedsJson(in_.doc);
  j["seeds"][1]["x"] = 1e7;
  EXPECT_THAT(Input(j), HasSubstr("seeds[1].x: 10000000 is absurd for a 1024x768 image"));
  EXPECT_EQ(field_, "seeds[1].x");
}

TEST_F(Refusal, DuplicateAndUnknownIds) {
  nlohmann::json j = SeedsJson(in_.doc);
  j["seeds"][6]["id"] = j["seeds"][2]["id"];
  EXPECT_THAT(Input(j), HasSubstr("seeds[6].id: duplicate id"));
  j = SeedsJson(in_.doc);
  j["seeds"][3]["id"] = 99999;
  const std::string m = Geometry(j);
  EXPECT_THAT(m, HasSubstr("1 seed id(s) are not points of the scene: 99999 (seeds[3])"));
  EXPECT_EQ(field_, "seeds[3].id");
}

TEST_F(Refusal, TooFewSeedsSaysHowManyAndWhy) {
  nlohmann::json j = SeedsJson(in_.doc);
  j["seeds"] =
      nlohmann::json(std::vector<nlohmann::json>(j["seeds"].begin(), j["seeds"].begin() + 5));
  EXPECT_THAT(
      Geometry(j),
      HasSubstr("5 seeds given, too few: the all-seeds method fits the novel view's 3x4 "
                "projective camera (11 degrees of freedom, 2 equations per seed): at least 6"));
  j = SeedsJson(in_.doc);
  j["seeds"] =
      nlohmann::json(std::vector<nlohmann::json>(j["seeds"].begin(), j["seeds"].begin() + 7));
  j["method"] = "paper";
  EXPECT_THAT(
      Geometry(j),
      HasSubstr("7 seeds given, too few: the paper method estimates the fundamental matrix"));
  EXPECT_THAT(Geometry(j), HasSubstr("at least 8 seeds per source view, 4 of them non-coplanar"));
}

TEST_F(Refusal, SourceSharingTooFewSeeds) {
  // View 2 keeps only 4 of the seeded points (its other points stay).
  Instance in = in_;
  int kept = 0;
  auto& pts = in.scene.views[2].points;
  pts.erase(std::remove_if(pts.begin(), pts.end(),
                           [&](const ViewPoint& p) {
                             const bool seed =
                                 std::any_of(in.doc.seeds.begin(), in.doc.seeds.end(),
                                             [&](const Seed& s) { return s.id == p.id; });
                             return seed && kept++ >= 4;
                           }),
            pts.end());
  in.geometry = ComputeSceneGeometry(in.scene);
  nlohmann::json j = SeedsJson(in.doc);
  j["sources"] = {0, 2};
  const auto run = [&](const nlohmann::json& body) {
    RunTransferRequest(in.scene, in.geometry, body);
  };
  EXPECT_THAT(Message<GeometryError>([&] { run(j); }, &field_),
              HasSubstr("source view 2 shares 4 seeds with the novel view, too few"));
  EXPECT_EQ(field_, "sources");
  j["sources"] = {0, 7};
  EXPECT_THAT(Message<InputError>([&] { run(j); }),
              HasSubstr("view 7 does not exist (the scene has views 0..2)"));
  j["sources"] = {0};
  EXPECT_THAT(Message<GeometryError>([&] { run(j); }),
              HasSubstr("transfer needs at least 2 source views"));
}

TEST_F(Refusal, CollinearSeeds) {
  // Seeds on one line of the novel image (points on a plane through the novel centre).
  auto rng = sv::testing::TestRng();
  const PinholeCamera nov = ArcCam(0.1, 35);
  std::vector<Eigen::Vector3d> X = X_;
  const Eigen::Vector3d C = nov.Center();
  SeedsDocument d;
  d.width = nov.width;
  d.height = nov.height;
  const Eigen::Vector3d dir1(1, 0, 0), dir2 = (Eigen::Vector3d(0, 0, 5) - C).normalized();
  for (int i = 0; i < 20; ++i) {
    // Points on the plane through C spanned by dir1 and dir2.
    X.push_back(C + (30.0 + i) * dir2 + (-6.0 + 0.6 * i) * dir1);
  }
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, nov, 0.0, 0, rng);
  for (int i = 0; i < 20; ++i) {
    const PointId id = static_cast<PointId>(X_.size() + i);
    d.seeds.push_back({id, in.truth.at(id).x(), in.truth.at(id).y()});
  }
  const std::string m = Message<GeometryError>([&] { Transfer(in.scene, in.geometry, d); });
  EXPECT_THAT(m, HasSubstr("(nearly) collinear in the novel view"));
}

TEST_F(Refusal, CoplanarSeedsInANonPlanarScene) {
  auto rng = sv::testing::TestRng();
  std::vector<Eigen::Vector3d> X = X_;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 30; ++i)
    X.push_back({9 * u(rng), 0.0, 5 + 4.5 * u(rng)});  // the plane y = 0
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 0, rng);
  SeedsDocument d;
  d.width = 1024;
  d.height = 768;
  for (int i = 0; i < 30; ++i) {
    const PointId id = static_cast<PointId>(X_.size() + i);
    if (Visible(in.novel, X[id])) d.seeds.push_back({id, in.truth.at(id).x(), in.truth.at(id).y()});
  }
  ASSERT_GE(d.seeds.size(), 10u);
  EXPECT_THAT(
      Message<GeometryError>([&] { Transfer(in.scene, in.geometry, d); }),
      HasSubstr("seeds are (nearly) coplanar: one homography maps them between the source views"));
  TransferOptions paper;
  paper.method = TransferMethod::kPaper;
  EXPECT_THAT(Message<GeometryError>([&] { Transfer(in.scene, in.geometry, d, paper); }),
              ::testing::AnyOf(HasSubstr("no valid projection basis"),
                               HasSubstr("do not determine the fundamental")));
}

TEST_F(Refusal, NoValidBasis) {
  // Eight seeds: four on one plane, the other four on a second line: every quadruple is coplanar or
  // has three collinear points, but F is determined (the 8 are not coplanar).
  auto rng = sv::testing::TestRng();
  std::vector<Eigen::Vector3d> X = X_;
  const size_t base = X.size();
  X.push_back({-8, 0, 1});
  X.push_back({8, 0, 1});
  X.push_back({-8, 0, 9});
  X.push_back({8, 0, 9});
  for (int i = 0; i < 4; ++i)
    X.push_back({-6.0 + 4 * i, 5.0, 5.0});  // collinear, off the plane
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 0, rng);
  SeedsDocument d;
  d.width = 1024;
  d.height = 768;
  for (size_t i = base; i < X.size(); ++i)
    d.seeds.push_back({static_cast<PointId>(i), in.truth.at(i).x(), in.truth.at(i).y()});
  TransferOptions paper;
  paper.method = TransferMethod::kPaper;
  const std::string m = Message<GeometryError>([&] { Transfer(in.scene, in.geometry, d, paper); });
  EXPECT_THAT(m, ::testing::AnyOf(HasSubstr("no valid projection basis"),
                                  HasSubstr("do not determine the fundamental")));
}

}  // namespace
}  // namespace sv

namespace sv {
namespace {

// `sparseview info --residuals`: the operator aid of section 4, stage 1, on a synthetic scene
// with one corrupted correspondence, which must top its pairs' lists as an outlier.
TEST(InfoResiduals, ListsTheWorstPointsPerPair) {
  testing::TempDir dir;
  const auto scene = dir.path() / "s";
  ASSERT_EQ(testing::RunCli({"synth", "--preset", "house", "--out", scene.string()}).exit_code, 0);
  // Move point 5 of view 0 by 25 px across the (nearly horizontal) epipolar lines of the arc.
  nlohmann::json doc = nlohmann::json::parse(ReadFile(scene / "scene.json"));
  auto& p = doc["views"][0]["points"][5];
  const long long moved = p["id"].get<long long>();
  p["y"] = p["y"].get<double>() + 25.0;
  WriteFileAtomic(scene / "scene.json", doc.dump());
  const auto r = testing::RunCli({"info", scene.string(), "--residuals", "2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  int pairs_with_it = 0;
  for (const auto& pair : j["epipolar"]["pairs"]) {
    ASSERT_TRUE(pair["has_fundamental"].get<bool>());
    EXPECT_LE(pair["worst_points"].size(), 2u);
    if (pair["views"][0] != 0) continue;
    ++pairs_with_it;
    EXPECT_EQ(pair["worst_points"][0]["id"].get<long long>(), moved) << pair.dump();
    EXPECT_FALSE(pair["worst_points"][0]["inlier"].get<bool>());
    EXPECT_GT(pair["worst_points"][0]["in_a_px"].get<double>(), 5.0);
  }
  EXPECT_EQ(pairs_with_it, 2);
  const auto text = testing::RunCli({"info", scene.string(), "--residuals"});
  EXPECT_NE(text.out.find("RMS distance to the epipolar lines"), std::string::npos) << text.out;
}

}  // namespace
}  // namespace sv
