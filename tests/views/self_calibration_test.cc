// Self-calibration against synthetic ground truth (core/synth cameras, focal 700 px, principal
// point at the centre): Bougnoux's closed form on a noise-free pair whose optical axes do not meet,
// the focal search and metric bundle adjustment with 3-5 views at 0.5 px noise (within 2%, the
// issue's bound) and without noise (exact), the metric frame against the true cameras (up to a
// similarity), and the refusal of a scene that a homography explains (no metric reconstruction).
#include "core/views/self_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/geometry/projective.h"
#include "core/synth/synth.h"
#include "core/transfer/scene_geometry.h"
#include "tests/testing/testing.h"

namespace sv::views {
namespace {

synth::SynthScene Scene3(int views, double noise, std::uint64_t seed = 1) {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.path.num_views = views;  // On the default 50-degree arc.
  o.view.noise_sigma_px = noise;
  o.view.seed = seed;
  o.render = false;
  o.default_novel_views = false;
  return synth::Synthesize(o);
}

TEST(Bougnoux, RecoversTheFocalLengthsOfAPairWhoseAxesDoNotMeet) {
  // Axes aimed at points 4 m apart in height: not coplanar, so the closed form is determined.
  const auto a = synth::LookAt({-8, -20, 6}, {0, 0, 2}, {0, 0, 1}, 700, 768, 576);
  const auto b = synth::LookAt({9, -18, 8}, {1, 0, 6}, {0, 0, 1}, 900, 768, 576);
  const Eigen::Matrix3d F = FundamentalFromCameras(a.P(), b.P());
  const Eigen::Vector2d p(383.5, 287.5);
  const BougnouxFocals f = BougnouxFocalLengths(F, p, p);
  ASSERT_TRUE(f.a.has_value());
  ASSERT_TRUE(f.b.has_value());
  EXPECT_NEAR(*f.a, 700.0, 1e-6 * 700);
  EXPECT_NEAR(*f.b, 900.0, 1e-6 * 900);
}

TEST(SelfCalibration, ExactWithoutNoise) {
  const auto synth = Scene3(3, 0.0);
  const Scene scene = synth::ToScene(synth);
  const SceneGeometry g = ComputeSceneGeometry(scene);
  const SelfCalibration c = SelfCalibrate(scene, g);
  ASSERT_TRUE(c.ok) << c.reason;
  ASSERT_EQ(c.cameras.size(), 3u);
  for (const CalibratedView& v : c.cameras)
    EXPECT_NEAR(v.camera.focal_px, 700.0, 1e-6 * 700) << "view " << v.view;
  EXPECT_LT(c.rms_px, 1e-6);
  EXPECT_EQ(c.outliers, 0);
  // The metric frame is the true one up to a similarity: ratios of centre distances agree.
  const auto C = [&](int k) { return synth.views[size_t(k)].camera.Center(); };
  const auto c_est = [&](int k) { return c.cameras[size_t(k)].camera.Center(); };
  EXPECT_NEAR((c_est(2) - c_est(0)).norm() / (c_est(1) - c_est(0)).norm(),
              (C(2) - C(0)).norm() / (C(1) - C(0)).norm(), 1e-6);
}

class SelfCalibrationNoise : public ::testing::TestWithParam<int> {};

TEST_P(SelfCalibrationNoise, FocalWithinTwoPercentAtHalfAPixel) {
  const int views = GetParam();
  SCOPED_TRACE("seed " + std::to_string(::sv::testing::TestSeed()));
  const auto synth = Scene3(views, 0.5, ::sv::testing::TestSeed());
  const Scene scene = synth::ToScene(synth);
  const SceneGeometry g = ComputeSceneGeometry(scene);
  const SelfCalibration c = SelfCalibrate(scene, g);
  ASSERT_TRUE(c.ok) << c.reason;
  for (const CalibratedView& v : c.cameras) {
    EXPECT_NEAR(v.camera.focal_px, 700.0, 0.02 * 700) << "view " << v.view;
    // The stated uncertainty covers the error (3 sigma) and is within the bound (about 1% for
    // three views on this arc, less with more).
    EXPECT_LT(std::abs(v.camera.focal_px - 700.0), 3 * v.focal_sigma_px + 1e-9);
    EXPECT_LT(v.focal_sigma_px, 0.02 * 700);
  }
  EXPECT_TRUE(c.warnings.empty()) << c.warnings[0];
  // The reprojection RMS of a correct model is the noise (2-D residual norm, 0.5 px per axis:
  // 0.71 px), a little less for the parameters fitted.
  EXPECT_GT(c.rms_px, 0.4);
  EXPECT_LT(c.rms_px, 0.8);
  std::printf("self-calibration, %d views at 0.5 px: focal", views);
  for (const CalibratedView& v : c.cameras)
    std::printf(" %.1f", v.camera.focal_px);
  std::printf(" px +- %.1f (true 700), RMS %.3f px, %s, %.0f ms\n", c.cameras[0].focal_sigma_px,
              c.rms_px, FocalModelName(c.focal_model), c.compute_ms);
}

INSTANTIATE_TEST_SUITE_P(Views, SelfCalibrationNoise, ::testing::Values(3, 4, 5));

// A scene past the observation budget calibrates on a subset of its tracks (each view's longest
// first): the focal length is as good (within 2% at 0.5 px), the subset respects the budget
// beyond the per-view minimum, and a scene within the budget uses every track.
TEST(SelfCalibration, LargeScenesCalibrateOnABoundedSubsetOfTracks) {
  synth::SynthOptions so;
  so.preset = synth::Preset::kHouse;
  so.path.num_views = 8;
  so.view.noise_sigma_px = 0.5;
  so.render = false;
  so.default_novel_views = false;
  so.surface_points = 1500;
  const Scene scene = synth::ToScene(synth::Synthesize(so));
  const SceneGeometry g = ComputeSceneGeometry(scene);
  size_t observations = 0;
  for (const SceneView& v : scene.views)
    observations += v.points.size();
  SelfCalibrationOptions o;
  o.max_observations = 800;
  o.min_tracks_per_view = 40;
  ASSERT_GT(observations, 4u * size_t(o.max_observations));
  const SelfCalibration c = SelfCalibrate(scene, g, o);
  ASSERT_TRUE(c.ok) << c.reason;
  for (const CalibratedView& v : c.cameras)
    EXPECT_NEAR(v.camera.focal_px, 700.0, 0.02 * 700) << "view " << v.view;
  EXPECT_LE(c.observations + c.outliers, o.max_observations);
  for (const CalibratedView& v : c.cameras)
    EXPECT_GE(v.observations, o.min_tracks_per_view - 5) << "view " << v.view;

  o.max_observations = -1;  // Every track.
  const SelfCalibration all = SelfCalibrate(scene, g, o);
  ASSERT_TRUE(all.ok) << all.reason;
  EXPECT_GT(all.observations, 2 * c.observations);
}

TEST(SelfCalibration, PerViewFocalLengthsWhenTheyDiffer) {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.render = false;
  o.default_novel_views = false;
  const Eigen::Vector3d target(0, 0, 3);
  for (const auto& [eye, f] : std::vector<std::pair<Eigen::Vector3d, double>>{
           {{-9, -20, 7}, 650}, {{0, -22, 8}, 800}, {{9, -20, 6}, 950}})
    o.cameras.push_back(synth::LookAt(eye, target, {0, 0, 1}, f, 768, 576));
  const auto synth = synth::Synthesize(o);
  const Scene scene = synth::ToScene(synth);
  const SelfCalibration c = SelfCalibrate(scene, ComputeSceneGeometry(scene));
  ASSERT_TRUE(c.ok) << c.reason;
  EXPECT_EQ(c.focal_model, FocalModel::kPerView);
  const double truth[] = {650, 800, 950};
  for (size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(c.cameras[k].camera.focal_px, truth[k], 1e-5 * truth[k]);
}

TEST(SelfCalibration, RefusesAScenePlaneOrRotation) {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.render = false;
  o.default_novel_views = false;
  o.cameras = synth::PanCameras(o.path, {0, 0, 3}, 30.0);  // Pure rotation: no baseline.
  const auto synth = synth::Synthesize(o);
  const Scene scene = synth::ToScene(synth);
  const SelfCalibration c = SelfCalibrate(scene, ComputeSceneGeometry(scene));
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.reason.find("homography"), std::string::npos) << c.reason;
}

TEST(SelfCalibration, SubsetOfViewsAndCache) {
  const auto synth = Scene3(4, 0.0);
  const Scene scene = synth::ToScene(synth);
  const SceneGeometry g = ComputeSceneGeometry(scene);
  CalibrationCache cache;
  const auto a = cache.Get(scene, g, {3, 1, 0});
  const auto b = cache.Get(scene, g, {0, 1, 3});
  EXPECT_EQ(a.get(), b.get());
  ASSERT_TRUE(a->ok) << a->reason;
  EXPECT_EQ(a->views, (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(a->Find(2), nullptr);
  ASSERT_NE(a->Find(3), nullptr);
  EXPECT_NEAR(a->Find(3)->camera.focal_px, 700.0, 1e-6 * 700);
}

TEST(SelfCalibration, TwoViewsAimedAtOnePointFromEqualDistancesAreDegenerate) {
  // Sturm 2001: with one focal length, two views are degenerate when their optical axes meet at
  // a point equidistant from both centres - an arc of photos around an object. The calibration
  // says so instead of passing off an arbitrary focal length.
  const auto synth = Scene3(4, 0.0);
  const Scene scene = synth::ToScene(synth);
  const SceneGeometry g = ComputeSceneGeometry(scene);
  SelfCalibrationOptions o;
  o.views = {1, 3};
  const SelfCalibration c = SelfCalibrate(scene, g, o);
  if (c.ok) {
    bool warned = false;
    for (const auto& w : c.warnings)
      warned = warned || w.find("focal length is not determined") != std::string::npos;
    EXPECT_TRUE(warned) << c.cameras[0].camera.focal_px << " +- " << c.cameras[0].focal_sigma_px;
  }
}

}  // namespace
}  // namespace sv::views
