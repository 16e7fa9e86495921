// Guided matching (core/matching) against ground truth: on a synthetic scene with a box occluding
// a house, observations taken out of a view are found again where the true camera projects them,
// and corners hidden in the other view are counted when "found" (the known limit); on Merton
// College the matches land where the true cameras put them; the epipolar geometry does not move
// when the matches are added.
#include "core/matching/guided_matching.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <set>

#include "core/synth/synth.h"
#include "core/transfer/eval/evaluation.h"
#include "core/transfer/scene_geometry.h"
#include "core/vgg/vgg_import.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

TEST(GuidedMatching, FindsRemovedObservationsAccurately) {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouseOccluded;
  const synth::SynthScene synth = synth::Synthesize(o);
  Scene scene = synth::ToScene(synth);
  ASSERT_GE(scene.views.size(), 2u);
  // Take a random half of the inner corners (doors, windows, the patio: corners of a polygon drawn
  // on a facet, labelled "facet/polygon[k]") that views 0 and 1 share out of view 1. Their window
  // lies on one plane; corners of the solids themselves straddle facets or the sky, where a
  // window moves with no single homography (those are matched too, less exactly: see the
  // Merton test for real corners).
  auto rng = testing::TestRng();
  std::vector<ViewPoint>& pts1 = scene.views[1].points;
  std::shuffle(pts1.begin(), pts1.end(), rng);
  std::set<PointId> removed;
  auto inner = [&](PointId id) {
    return synth.world.point_labels[size_t(id)].find('/') != std::string::npos;
  };
  size_t shared_inner = 0;
  for (PointId id : scene.SharedPoints(0, 1))
    shared_inner += inner(id) ? 1 : 0;
  std::erase_if(pts1, [&](const ViewPoint& p) {
    if (removed.size() >= shared_inner / 2 || !inner(p.id) || !scene.views[0].FindPoint(p.id))
      return false;
    removed.insert(p.id);
    return true;
  });
  const SceneGeometry before = ComputeSceneGeometry(scene);
  matching::GuidedMatchingOptions options;
  options.views = {0, 1};
  const matching::DensifyReport report = matching::DensifyScene(&scene, {}, options);

  std::printf("[guided] %s\n", report.ToJson().dump().c_str());
  // Every guided observation, in either view, against the truth of that view.
  std::vector<double> errors;
  int hidden_matched = 0;
  for (int v : {0, 1}) {
    const synth::GroundTruthView& truth = synth.views[size_t(v)];
    std::map<PointId, Eigen::Vector2d> exact;
    for (const ViewPoint& p : truth.points_exact)
      exact[p.id] = Eigen::Vector2d(p.x, p.y);
    for (const ViewPoint& p : scene.views[size_t(v)].points) {
      if (!p.guided) continue;
      auto it = exact.find(p.id);
      if (it == exact.end()) {
        ++hidden_matched;  // Not visible in view v (occluded or outside): nothing to find there.
        const Eigen::Vector2d at = truth.camera.Project(synth.world.points[size_t(p.id)]);
        std::printf(
            "[guided] point %lld (%s) matched in view %d but hidden there, %.2f px from where it "
            "projects\n",
            (long long)p.id, synth.world.point_labels[size_t(p.id)].c_str(), v,
            (at - Eigen::Vector2d(p.x, p.y)).norm());
        continue;
      }
      ASSERT_EQ(v, 1);  // Only view 1 lost observations of points it sees.
      ASSERT_TRUE(removed.count(p.id));
      errors.push_back((Eigen::Vector2d(p.x, p.y) - it->second).norm());
      std::printf("[guided] point %lld (%s): %.3f px\n", (long long)p.id,
                  synth.world.point_labels[size_t(p.id)].c_str(), errors.back());
    }
  }
  const eval::ErrorStats e = eval::Stats(errors);
  std::printf(
      "[guided] synthetic, %zu observations removed from view 1: %zu found again, error median "
      "%.3f px, p90 %.3f, max %.3f; %d hidden corners matched\n",
      removed.size(), errors.size(), e.median, e.p90, e.max, hidden_matched);
  EXPECT_EQ(report.observations_added, int(errors.size()) + hidden_matched);
  // Noise-free corners whose window lies on one plane: what is left is the matcher's own error,
  // within half the 0.5 px step of the line search (the parabola refines the peak). A third at
  // least must be found (the rest fail the score or the return check where procedural textures
  // repeat along the line or the prediction triangle spans two surfaces).
  EXPECT_GE(errors.size() * 3, removed.size());
  EXPECT_LT(e.median, 0.25);
  EXPECT_LT(e.max, 0.25);
  // The known limit (guided_matching.h): a silhouette corner hidden in the other view by its own
  // building can match a visible silhouette along its line in both directions. Of this scene's
  // 18 hidden candidates (9 each way) two do; a third would be a regression.
  EXPECT_LE(hidden_matched, 2);

  // The geometry is estimated on detected points only: adding the matches leaves F and the noise
  // estimate where they were.
  const SceneGeometry after = ComputeSceneGeometry(scene);
  const PairGeometry* p0 = before.FindPair(0, 1);
  const PairGeometry* p1 = after.FindPair(0, 1);
  ASSERT_TRUE(p0 && p1 && p0->has_fundamental && p1->has_fundamental);
  EXPECT_EQ(p0->num_inliers, p1->num_inliers);
  EXPECT_NEAR(p0->sigma_px, p1->sigma_px, 1e-9 + 1e-6 * p0->sigma_px);
  const double sign = p0->F_b_from_a.cwiseProduct(p1->F_b_from_a).sum() < 0 ? -1.0 : 1.0;
  EXPECT_LT((p0->F_b_from_a - sign * p1->F_b_from_a).norm(), 1e-3);
  // Every added observation is reconstructed (it joins the pair's projective reconstruction).
  for (const PairPoint& pp : p1->points) {
    if (scene.views[1].points[size_t(pp.index_b)].guided) {
      EXPECT_TRUE(pp.inlier) << pp.id;
    }
  }
}

TEST(GuidedMatching, MertonMatchesLandWhereTheTrueCamerasProjectThem) {
  SV_REQUIRE_REAL_DATA(dir, "merton_college");
  vgg::ImportOptions import_options;
  import_options.keep_pixels = true;
  vgg::ImportedScene imported = vgg::ReadVggDirectory(dir, import_options);
  Scene& scene = imported.scene;
  const Scene original = scene;
  matching::GuidedMatchingOptions options;
  options.views = {0, 2};
  const matching::DensifyReport report =
      matching::DensifyScene(&scene, imported.unmatched_corners, options);
  const eval::VggEvaluationSet truth = eval::LoadVggEvaluationSet(dir);

  // Observations of existing points: the point triangulated with the TRUE cameras from where it
  // was detected, projected into the view it was matched in.
  std::vector<double> errors;
  std::vector<double> epipolar;  // New points: distance to the true epipolar line.
  for (int v : {0, 2}) {
    for (const ViewPoint& p : scene.views[size_t(v)].points) {
      if (!p.guided) continue;
      std::vector<Matrix34d> P;
      std::vector<Eigen::Vector2d> x;
      for (size_t w = 0; w < original.views.size(); ++w)
        if (const auto i = original.views[w].FindPoint(p.id)) {
          P.push_back(truth.P_true[w]);
          x.emplace_back(original.views[w].points[*i].x, original.views[w].points[*i].y);
        }
      if (P.size() >= 2) {
        const Eigen::Vector2d at = eval::OracleTransfer(P, x, truth.P_true[size_t(v)]);
        errors.push_back((at - Eigen::Vector2d(p.x, p.y)).norm());
      } else {
        const int other = 2 - v;
        const auto i = scene.views[size_t(other)].FindPoint(p.id);
        ASSERT_TRUE(i.has_value());
        const ViewPoint& q = scene.views[size_t(other)].points[*i];
        const Matrix34d Pv = truth.P_true[size_t(v)], Po = truth.P_true[size_t(other)];
        const Eigen::Vector4d X = eval::TriangulateKnown(
            std::vector<Matrix34d>{Po, Pv}, std::vector<Eigen::Vector2d>{{q.x, q.y}, {p.x, p.y}});
        const Eigen::Vector2d back = (Pv * X).hnormalized();
        epipolar.push_back((back - Eigen::Vector2d(p.x, p.y)).norm());
      }
    }
  }
  const eval::ErrorStats e = eval::Stats(errors);
  const eval::ErrorStats n = eval::Stats(epipolar);
  std::printf(
      "[guided] Merton views 0 and 2: %d observations added (%d new points); existing points vs "
      "true cameras: median %.3f px, p90 %.3f, max %.2f (n = %zu); new points' reprojection with "
      "the true cameras: median %.3f px, p90 %.3f (n = %zu); %.0f ms\n",
      report.observations_added, report.points_added, e.median, e.p90, e.max, e.n, n.median, n.p90,
      n.n, report.ms);
  ASSERT_GE(e.n, 150u);
  // The data's own corners agree with the true cameras to 0.13-0.15 px and transfer with them to
  // 0.43 / 0.82 px (median / p90, README); a match is one more localisation of the same corner.
  EXPECT_LT(e.median, 0.8);
  EXPECT_LT(e.p90, 2.0);
  EXPECT_LT(n.median, 0.8);
}

}  // namespace
}  // namespace sv
