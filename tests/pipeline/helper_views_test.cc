// Points only one used source shows, placed by the views a request neither uses nor withholds
// (PrecomputeOptions::helper_views, novel_view.cc HelperPoints): on the 5-view occlusion house
// with 0.5 px noise, view 0's mesh for the sources {0, 2} against the true cameras.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/geometry/projective.h"
#include "core/pipeline/novel_view.h"
#include "core/synth/synth.h"

namespace sv {
namespace {

constexpr double kNoisePx = 0.5;

synth::SynthScene House() {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouseOccluded;
  o.path.num_views = 5;
  o.view.noise_sigma_px = kNoisePx;
  o.render = false;  // Points and edges: the placement needs no pixels.
  return synth::Synthesize(o);
}

// Ids view 0 shows, view 2 does not, and view 1, 3 or 4 does.
std::set<PointId> HelperSeen(const Scene& scene) {
  const auto shows = [&](int v, PointId id) {
    const auto& p = scene.views[size_t(v)].points;
    return std::any_of(p.begin(), p.end(), [&](const ViewPoint& q) { return q.id == id; });
  };
  std::set<PointId> out;
  for (const ViewPoint& p : scene.views[0].points)
    if (!shows(2, p.id) && (shows(1, p.id) || shows(3, p.id) || shows(4, p.id))) out.insert(p.id);
  return out;
}

std::set<PointId> Placed(const SourceMesh& m) {
  std::set<PointId> out;
  for (const SourceMesh::VirtualMatch& vm : m.virtual_matches)
    out.insert(m.tess.vertices[size_t(vm.vertex)].id);
  return out;
}

TEST(HelperViews, PlaceTheHiddenPointsWhereThePartnerWouldSeeThem) {
  const synth::SynthScene synth = House();
  const Scene scene = synth::ToScene(synth);
  const ScenePrecomputation pre = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  const std::set<PointId> candidates = HelperSeen(scene);
  ASSERT_GE(candidates.size(), 4u) << "the scene no longer has points for the helpers to place";
  const auto m = pre.meshes->Get(scene, pre.geometry, 0, {0, 2});
  EXPECT_FALSE(m->helpers.empty());
  // The partner position of each placed point against its true projection into view 2. Its
  // error: the noise of its two or more observations (kNoisePx each) through the triangulation,
  // amplified at most kMaxGain = 3 times along the epipolar line, plus the reconstruction's own
  // noise: a 4-sigma bound of 3 x 4 x 0.5 px = 6 px for any point, and the median within 2 sigma
  // of the amplified noise (3 px).
  std::vector<double> errors;
  for (const SourceMesh::VirtualMatch& vm : m->virtual_matches) {
    const PointId id = m->tess.vertices[size_t(vm.vertex)].id;
    if (!candidates.count(id)) continue;
    EXPECT_EQ(vm.other_view, 2);
    const Eigen::Vector2d truth = synth.views[2].camera.Project(synth.world.points[size_t(id)]);
    errors.push_back((vm.x_in_other - truth).norm());
    EXPECT_LE(errors.back(), 3 * 4 * kNoisePx) << "point " << id;
  }
  // Most of them are placed (a point is refused only for a helper too near view 0 or a fit that
  // fails, which this scene does not have).
  EXPECT_GE(errors.size(), candidates.size() * 3 / 4)
      << errors.size() << " of " << candidates.size() << " placed";
  ASSERT_FALSE(errors.empty());
  std::nth_element(errors.begin(), errors.begin() + long(errors.size() / 2), errors.end());
  std::printf("%zu of %zu candidates placed; median error %.2f px, worst %.2f px\n", errors.size(),
              candidates.size(), errors[errors.size() / 2],
              *std::max_element(errors.begin(), errors.end()));
  EXPECT_LE(errors[errors.size() / 2], 3 * 2 * kNoisePx);
}

TEST(HelperViews, WithheldViewsPlaceNothingAndOffLeavesThemOut) {
  const synth::SynthScene synth = House();
  const Scene scene = synth::ToScene(synth);
  const std::set<PointId> candidates = HelperSeen(scene);
  const ScenePrecomputation pre = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  // Every other view withheld: what stays is what the sources alone place (decals need pixels).
  const auto withheld = pre.meshes->Get(scene, pre.geometry, 0, {0, 2}, {1, 3, 4});
  EXPECT_TRUE(withheld->helpers.empty());
  for (const PointId id : Placed(*withheld))
    EXPECT_FALSE(candidates.count(id)) << "point " << id << " placed by a withheld view";
  // Withholding one view leaves the others: a different mesh, still with helpers.
  const auto one = pre.meshes->Get(scene, pre.geometry, 0, {0, 2}, {1});
  EXPECT_FALSE(one->helpers.empty());
  EXPECT_EQ(std::count(one->helpers.begin(), one->helpers.end(), 1), 0);
  PrecomputeOptions off = PrecomputeOptions::OnDemand();
  off.helper_views = false;
  const ScenePrecomputation pre_off = PrecomputeScene(scene, off);
  const auto m = pre_off.meshes->Get(scene, pre_off.geometry, 0, {0, 2});
  EXPECT_TRUE(m->helpers.empty());
  EXPECT_TRUE(Placed(*m).empty());
}

TEST(HelperViews, AMismatchedHelperObservationIsRefused) {
  const synth::SynthScene synth = House();
  Scene scene = synth::ToScene(synth);
  const std::set<PointId> candidates = HelperSeen(scene);
  // A point view 0 shows that only helper view 4 also shows (besides the withheld 1 and 3):
  // its observation there moved 12 px across its epipolar line, as a mismatch would.
  const ScenePrecomputation pre0 = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  const auto before = pre0.meshes->Get(scene, pre0.geometry, 0, {0, 2}, {1, 3});
  const std::set<PointId> placed = Placed(*before);
  PointId moved = -1;
  for (const PointId id : candidates)
    if (placed.count(id)) moved = id;
  ASSERT_GE(moved, 0) << "no point that view 4 alone places";
  const Eigen::Matrix3d F =  // x_4^T F x_0 = 0, from the true cameras.
      FundamentalFromCameras(synth.views[0].camera.P(), synth.views[4].camera.P());
  const auto& p0 = scene.views[0].points;
  const auto it0 =
      std::find_if(p0.begin(), p0.end(), [&](const ViewPoint& p) { return p.id == moved; });
  const Eigen::Vector3d l = F * Eigen::Vector3d(it0->x, it0->y, 1.0);
  const Eigen::Vector2d across = l.head<2>().normalized();
  for (ViewPoint& p : scene.views[4].points)
    if (p.id == moved) {
      p.x += 12.0 * across.x();
      p.y += 12.0 * across.y();
    }
  const ScenePrecomputation pre = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  const auto after = pre.meshes->Get(scene, pre.geometry, 0, {0, 2}, {1, 3});
  EXPECT_FALSE(Placed(*after).count(moved)) << "point " << moved;
  EXPECT_EQ(Placed(*after).size() + 1, placed.size());
}

}  // namespace
}  // namespace sv
