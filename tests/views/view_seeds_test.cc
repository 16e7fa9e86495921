// View specifications turned into seeds, against synthetic ground truth (core/synth): t = 0 and
// t = 1 reproduce the two views' points for every method; rectified seeds on a convergent pair are
// one camera's view (residual <= 1e-6 px without noise, fitted to the TRUE scene points) whose
// centre is on the baseline at t; direct seeds are not, except for parallel cameras; an epipole
// inside an image refuses; blends, cameras and orbits; the strict parser.
#include "core/views/view_seeds.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/geometry/projective.h"
#include "core/synth/synth.h"
#include "core/util/error.h"
#include "core/views/camera_path.h"
#include "tests/testing/testing.h"

namespace sv::views {
namespace {

struct Fixture {
  synth::SynthScene synth;
  Scene scene;
  SceneGeometry geometry;
  CalibrationCache calibrations;
  ViewContext context() const { return {scene, geometry, calibrations}; }
};

std::unique_ptr<Fixture> Make(std::vector<synth::PinholeCamera> cameras, double noise = 0.0) {
  auto f = std::make_unique<Fixture>();
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.render = false;
  o.default_novel_views = false;
  o.view.noise_sigma_px = noise;
  if (cameras.empty()) {
    o.path.num_views = 3;
  } else {
    o.cameras = std::move(cameras);
  }
  f->synth = synth::Synthesize(o);
  f->scene = synth::ToScene(f->synth);
  f->geometry = ComputeSceneGeometry(f->scene);
  return f;
}

ViewRequest Between(int i, int j, double t, InterpolationMethod m) {
  ViewRequest r;
  r.view = BetweenSpec{i, j, t, m};
  return r;
}

std::map<PointId, Eigen::Vector2d> SeedMap(const nlohmann::json& doc) {
  std::map<PointId, Eigen::Vector2d> out;
  for (const auto& s : doc["seeds"])
    out[s["id"].get<PointId>()] = {s["x"].get<double>(), s["y"].get<double>()};
  return out;
}

// One camera fitted to the seeds and the TRUE world points.
OneCameraFit TrueFit(const Fixture& f, const nlohmann::json& doc) {
  std::vector<Eigen::Vector4d> X;
  std::vector<Eigen::Vector2d> x;
  for (const auto& [id, p] : SeedMap(doc)) {
    X.push_back(f.synth.world.points.at(size_t(id)).homogeneous());
    x.push_back(p);
  }
  return FitOneCamera(X, x);
}

TEST(ViewSeeds, EndpointsReproduceTheViewsForEveryMethod) {
  const auto f = Make({});
  for (InterpolationMethod m : {InterpolationMethod::kDirect, InterpolationMethod::kRectified})
    for (int end = 0; end < 2; ++end) {
      SCOPED_TRACE(std::string(InterpolationMethodName(m)) + " t=" + std::to_string(end));
      const ViewSeeds s = SeedsForView(f->context(), Between(0, 1, end, m));
      const SceneView& v = f->scene.views[size_t(end)];
      const auto seeds = SeedMap(s.document);
      ASSERT_GE(seeds.size(), 20u);
      double worst = 0.0;
      for (const auto& [id, x] : seeds) {
        const auto k = v.FindPoint(id);
        ASSERT_TRUE(k.has_value());
        worst = std::max(worst, (x - Eigen::Vector2d(v.points[*k].x, v.points[*k].y)).norm());
      }
      EXPECT_LT(worst, 1e-9);
      EXPECT_EQ(s.document["width"], v.width);
    }
}

TEST(ViewSeeds, RectifiedIsOneCameraOnTheBaselineAtT) {
  const auto f = Make({});  // Arc of three views aimed at the house: convergent.
  const Eigen::Vector3d C0 = f->synth.views[0].camera.Center();
  const Eigen::Vector3d C1 = f->synth.views[1].camera.Center();
  for (double t : {0.3, 0.5, 0.8, -0.25, 1.4}) {
    SCOPED_TRACE("t = " + std::to_string(t));
    const ViewSeeds s =
        SeedsForView(f->context(), Between(0, 1, t, InterpolationMethod::kRectified));
    const OneCameraFit fit = TrueFit(*f, s.document);
    ASSERT_TRUE(fit.ok);
    EXPECT_GE(fit.points, 20);
    EXPECT_LE(fit.rms_px, 1e-6);
    const Eigen::Vector4d C = CameraCentre(fit.P);
    const Eigen::Vector3d c = C.head<3>() / C(3);
    EXPECT_LT((c - ((1 - t) * C0 + t * C1)).norm(), 1e-6 * (C1 - C0).norm());
    EXPECT_TRUE(s.report["physically_valid"].get<bool>()) << s.report.dump();
    EXPECT_LT(s.report["one_camera"]["rms_px"].get<double>(), 1e-6);
  }
}

TEST(ViewSeeds, DirectIsNotOneCameraForConvergentViews) {
  const auto f = Make({});
  const ViewSeeds s = SeedsForView(f->context(), Between(0, 1, 0.5, InterpolationMethod::kDirect));
  const OneCameraFit fit = TrueFit(*f, s.document);
  ASSERT_TRUE(fit.ok);
  // Noise-free data: anything above numerical precision is the interpolation's own bending.
  EXPECT_GT(fit.rms_px, 0.05) << "direct interpolation of convergent views is one camera?";
  EXPECT_FALSE(s.report["physically_valid"].get<bool>()) << s.report.dump();
  std::printf("direct, convergent pair (25 deg), t = 0.5: one-camera residual %.3f px RMS\n",
              fit.rms_px);
}

TEST(ViewSeeds, DirectIsOneCameraForParallelViews) {
  // Same rotation and intrinsics, baseline in the image plane: direct interpolation is exact.
  synth::ArcPath path;
  const auto a = synth::ArcCamera(path, {0, 0, 3}, 0.0);
  const auto f = Make({a, synth::MoveCamera(a, {5.0, 0.8, 0.0}), synth::MoveCamera(a, {-4, 0, 0})});
  const ViewSeeds s = SeedsForView(f->context(), Between(0, 1, 0.4, InterpolationMethod::kDirect));
  const OneCameraFit fit = TrueFit(*f, s.document);
  ASSERT_TRUE(fit.ok);
  EXPECT_LE(fit.rms_px, 1e-6);
}

TEST(ViewSeeds, EpipoleInsideAnImageRefusesRectification) {
  synth::ArcPath path;
  const auto a = synth::ArcCamera(path, {0, 0, 3}, -12.0);
  const auto b = synth::ArcCamera(path, {0, 0, 3}, 12.0);
  const auto forward = synth::MoveCamera(a, {0.0, 0.0, 6.0});  // Epipole at the principal point.
  const auto f = Make({a, b, forward});
  try {
    SeedsForView(f->context(), Between(0, 2, 0.5, InterpolationMethod::kRectified));
    FAIL() << "rectified interpolation with the epipole inside the image was accepted";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("epipole"), std::string::npos) << e.what();
    EXPECT_EQ(e.field(), "view.method");
  }
  // Direct interpolation of the same pair works.
  EXPECT_NO_THROW(SeedsForView(f->context(), Between(0, 2, 0.5, InterpolationMethod::kDirect)));
}

TEST(ViewSeeds, BlendWeightsAndSources) {
  const auto f = Make({});
  ViewRequest r;
  r.view = BlendSpec{{0.25, 0.5, 0.25}};
  const ViewSeeds s = SeedsForView(f->context(), r);
  EXPECT_EQ(s.sources.front(), 1);  // Largest weight first.
  for (const auto& [id, x] : SeedMap(s.document)) {
    Eigen::Vector2d want = Eigen::Vector2d::Zero();
    for (int v = 0; v < 3; ++v) {
      const auto& view = f->scene.views[size_t(v)];
      const auto k = view.FindPoint(id);
      ASSERT_TRUE(k.has_value());
      want += std::get<BlendSpec>(r.view).weights[size_t(v)] *
              Eigen::Vector2d(view.points[*k].x, view.points[*k].y);
    }
    EXPECT_LT((x - want).norm(), 1e-9);
  }
  // Negative weights extrapolate: [1.5, -0.5, 0] is between [0, 1] at t = -0.5 (beyond view 0).
  r.view = BlendSpec{{1.5, -0.5, 0.0}};
  const auto blend = SeedMap(SeedsForView(f->context(), r).document);
  const auto between = SeedMap(
      SeedsForView(f->context(), Between(0, 1, -0.5, InterpolationMethod::kDirect)).document);
  ASSERT_EQ(blend.size(), between.size());
  for (const auto& [id, x] : blend)
    EXPECT_LT((x - between.at(id)).norm(), 1e-9);
}

TEST(ViewSeeds, CameraAtAViewsTruePoseGivesItsPoints) {
  const auto f = Make({});
  // View 2's true pose relative to view 0, t in units of |C_0 - C_1|.
  const auto& c0 = f->synth.views[0].camera;
  const auto& c1 = f->synth.views[1].camera;
  const auto& c2 = f->synth.views[2].camera;
  CameraSpec cam;
  cam.relative_to = 0;
  cam.unit_view = 1;
  cam.rotation = c2.R * c0.R.transpose();
  cam.translation = (c2.t - cam.rotation * c0.t) / (c0.Center() - c1.Center()).norm();
  ViewRequest r;
  r.view = cam;
  const ViewSeeds s = SeedsForView(f->context(), r);
  const SceneView& v2 = f->scene.views[2];
  int n = 0;
  double worst = 0.0;
  for (const auto& [id, x] : SeedMap(s.document)) {
    const auto k = v2.FindPoint(id);
    if (!k) continue;  // A point view 2 does not see (occluded there): a valid seed still.
    worst = std::max(worst, (x - Eigen::Vector2d(v2.points[*k].x, v2.points[*k].y)).norm());
    ++n;
  }
  EXPECT_GE(n, 20);
  EXPECT_LT(worst, 1e-5);
  EXPECT_TRUE(s.report["physically_valid"].get<bool>());
  EXPECT_EQ(s.sources.front(), 2);  // The nearest view is view 2 itself.
}

TEST(ViewSeeds, OrbitAtZeroIsTheViewAndMovesItsCentreAboutTheTarget) {
  const auto f = Make({});
  ViewRequest r;
  r.view = OrbitSpec{1, 0.0, 0.0, 0.0, {0, 0}, std::nullopt};
  const ViewSeeds s = SeedsForView(f->context(), r);
  const SceneView& v1 = f->scene.views[1];
  for (const auto& [id, x] : SeedMap(s.document)) {
    if (const auto k = v1.FindPoint(id)) {
      EXPECT_LT((x - Eigen::Vector2d(v1.points[*k].x, v1.points[*k].y)).norm(), 1e-5);
    }
  }
  EXPECT_EQ(s.sources.front(), 1);  // The nearest view is the view itself.
  // Turned by 20 degrees: same distance to the target, a fifth of the way to view 0 or 2.
  r.view = OrbitSpec{1, 20.0, 10.0, 0.0, {0, 0}, std::nullopt};
  const ViewSeeds t = SeedsForView(f->context(), r);
  ASSERT_TRUE(t.camera.has_value());
  const auto& calib = *t.calibration;
  EXPECT_NEAR((t.camera->Center() - calib.target).norm(),
              (calib.Find(1)->camera.Center() - calib.target).norm(), 1e-9);
  EXPECT_TRUE(t.report["physically_valid"].get<bool>());
}

TEST(ViewSpec, StrictParsingNamesTheField) {
  const auto parse = [](const char* text) {
    return ParseViewRequest(nlohmann::json::parse(text), "body", 3);
  };
  const auto field_of = [&](const char* text) {
    try {
      parse(text);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 1], "t": 0.5, "methd": "direct"}})"),
            "view.methd");
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 1], "t": 0.5}, "colour": 1})"), "colour");
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 1]}})"), "view.t");
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 1], "t": "x"}})"), "view.t");
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 3], "t": 0.5}})"), "view.between[1]");
  EXPECT_EQ(field_of(R"({"view": {"blend": [0.5, 0.6, 0]}})"), "view.blend");
  EXPECT_EQ(
      field_of(
          R"({"view": {"camera": {"relative_to": 0, "rotation": [[1,0,0],[0,1,0],[0,0,2]]}}})"),
      "view.camera.rotation");
  EXPECT_EQ(field_of(R"({"view": {"camera": {"relative_to": 0, "focal": 700}}})"),
            "view.camera.focal");
  EXPECT_EQ(field_of(R"({"view": {"orbit": {"from": 0, "elevation_deg": 95}}})"),
            "view.orbit.elevation_deg");
  EXPECT_EQ(field_of(R"({"view": {"between": [0, 1], "t": 0.5, "blend": [1, 0, 0]}})"), "view");
  EXPECT_EQ(field_of(R"({"width": 10, "view": {"blend": [1, 0, 0]}})"), "height");
  EXPECT_EQ(field_of(R"({"view": {"blend": [1, 0, 0]}, "sources": [0, 0]})"), "sources[1]");
  const ViewRequest ok = parse(
      R"({"width": 64, "height": 48, "view": {"between": [2, 0], "t": -0.5, "method": "rectified"}, "sources": [0, 2]})");
  const auto& b = std::get<BetweenSpec>(ok.view);
  EXPECT_EQ(b.i, 2);
  EXPECT_EQ(b.t, -0.5);
  EXPECT_EQ(b.method, InterpolationMethod::kRectified);
  EXPECT_EQ(*ok.width, 64);
  // Round trip.
  EXPECT_EQ(ViewSpecToJson(ParseViewSpec(ViewSpecToJson(ok.view), "view", 3)),
            ViewSpecToJson(ok.view));
}

TEST(CameraPath, FramesAndInterpolation) {
  const auto f = Make({});
  const nlohmann::json doc = nlohmann::json::parse(R"({
    "width": 384, "height": 288, "fps": 10,
    "keyframes": [
      {"time": 0, "view": {"between": [0, 1], "t": 0, "method": "rectified"}},
      {"time": 1, "view": {"between": [0, 1], "t": 1, "method": "rectified"}},
      {"time": 1.5, "view": {"orbit": {"from": 1, "azimuth_deg": 10}}}
    ]})");
  const CameraPath path = ParseCameraPath(doc, "path", 3);
  EXPECT_EQ(FrameCount(path), 16);
  const auto sources = PathSources(f->context(), path);
  EXPECT_GE(sources.size(), 2u);
  // Frame 5 is t = 0.5 of the rectified morph: one camera.
  const ViewSeeds mid = SeedsForFrame(f->context(), path, 5, sources);
  EXPECT_LE(TrueFit(*f, mid.document).rms_px, 1e-6);
  EXPECT_EQ(mid.document["width"], 384);
  // Frame 12 lies between a rectified view and an orbit: seed positions interpolated.
  const ViewSeeds mixed = SeedsForFrame(f->context(), path, 12, sources);
  EXPECT_GE(mixed.document["seeds"].size(), 6u);
  // Keyframe times must increase; unknown fields are refused.
  nlohmann::json bad = doc;
  bad["keyframes"][1]["time"] = 0;
  EXPECT_THROW(ParseCameraPath(bad, "path", 3), InputError);
  bad = doc;
  bad["keyframes"][0]["when"] = 0;
  try {
    ParseCameraPath(bad, "path", 3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "keyframes[0].when");
  }
}

}  // namespace
}  // namespace sv::views
