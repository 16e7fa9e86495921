// Photo-consistency and plane selection (core/mesh/photo_consistency.h) against the synthetic
// ground truth: a source view of the occluded house, scored against the other two source views
// with their true fundamental matrices and the exported (optionally noisy) points. Which facet a
// triangle shows and whether its plane is that facet's come from the true facet-id buffer and
// the world's points (tests/mesh/mesh_fixture.h), not from the images.
#include "core/mesh/photo_consistency.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/mesh/tessellation.h"
#include "tests/mesh/mesh_fixture.h"

namespace sv::mesh {
namespace {

struct Fixture {
  synth::SynthScene synth;
  Scene scene;
  ViewTessellation tess;
  std::vector<ConsistencyPartner> partners;
  cv::Mat grey;
  testing::SourceTruth truth;
};

cv::Mat Grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

Fixture Make(int src, double noise_px) {
  Fixture f;
  f.synth = synth::Synthesize(testing::OcclusionSceneOptions(synth::Preset::kHouseOccluded,
                                                             testing::BetweenCamera, noise_px));
  f.scene = synth::ToScene(f.synth);
  const ViewTessellation first = TessellateView(f.scene.views[size_t(src)], src);
  testing::ExcludeBackground(
      first, testing::TriangleFacets(first, f.synth.views[size_t(src)].render.facet_id),
      &f.scene.views[size_t(src)]);
  f.tess = TessellateView(f.scene.views[size_t(src)], src);
  f.grey = Grey(f.scene.views[size_t(src)].pixels);
  for (int w = 0; w < int(f.scene.views.size()); ++w) {
    if (w == src) continue;
    ConsistencyPartner p;
    p.grey = Grey(f.scene.views[size_t(w)].pixels);
    p.F_w_from_v = testing::TrueFundamental(f.synth.views[size_t(src)].camera,
                                            f.synth.views[size_t(w)].camera);
    p.sigma_px = noise_px;
    std::map<PointId, Eigen::Vector2d> in_w;
    for (const auto& q : f.scene.views[size_t(w)].points)
      in_w[q.id] = {q.x, q.y};
    p.x_in_w.resize(f.tess.vertices.size());
    for (size_t k = 0; k < f.tess.vertices.size(); ++k)
      if (const auto it = in_w.find(f.tess.vertices[k].id);
          f.tess.vertices[k].is_scene_point && it != in_w.end())
        p.x_in_w[k] = it->second;
    f.partners.push_back(std::move(p));
  }
  f.truth = testing::TriangleFacets(f.tess, f.synth.views[size_t(src)].render.facet_id);
  testing::MarkPlanarTriangles(f.tess, f.synth.world, {}, &f.truth);
  return f;
}

// Some partner sees the vertex (the transfer can place it).
bool Placeable(const Fixture& f, int v) {
  for (const auto& p : f.partners)
    if (p.x_in_w[size_t(v)]) return true;
  return false;
}

double Area(const ViewTessellation& tess, int t) {
  const auto& v = tess.triangles[size_t(t)].v;
  return 0.5 * std::abs(Orient2d(tess.vertices[size_t(v[0])].x_in_src,
                                 tess.vertices[size_t(v[1])].x_in_src,
                                 tess.vertices[size_t(v[2])].x_in_src));
}

// Whether the world point of tessellation vertex k lies on facet f (false for vertices that are
// not world points: T-junctions, crossings).
bool OnFacet(const Fixture& f, int k, int facet) {
  const auto& tv = f.tess.vertices[size_t(k)];
  if (!tv.is_scene_point || tv.id < 0 || tv.id >= PointId(f.synth.world.points.size()))
    return false;
  return std::abs(f.synth.world.facets[size_t(facet)].SignedDistance(
             f.synth.world.points[size_t(tv.id)])) < 1e-6;
}

class PlaneSelection : public ::testing::TestWithParam<double> {};

TEST_P(PlaneSelection, InconsistentTrianglesTakeThePlaneOfWhatTheyShow) {
  const double noise = GetParam();
  for (int src : {0, 1, 2}) {
    const Fixture f = Make(src, noise);
    const TriangleConsistency c = ScoreTriangleConsistency(f.tess, f.grey, f.partners);
    ASSERT_EQ(c.plane.size(), f.tess.triangles.size());
    ASSERT_EQ(c.moved_corners.size(), f.tess.triangles.size());
    int planar = 0, planar_consistent = 0, planar_replanned = 0, nonplanar = 0, nonplanar_low = 0,
        replanned = 0, on_plane_moved = 0, placed = 0, placed_on_facet = 0;
    double planar_weight = 0, nonplanar_weight = 0;
    for (size_t t = 0; t < f.tess.triangles.size(); ++t) {
      const int facet = f.truth.triangle_facet[t];
      if (facet < 0 || Area(f.tess, int(t)) < 100) continue;  // Background, or too small to say.
      // Its own three corners are world points on one plane (T-junction corners are not).
      bool own_world = true;
      for (int k : f.tess.triangles[t].v)
        own_world = own_world && OnFacet(f, k, facet);
      // A triangle with a corner no partner sees (the transfer cannot place it) has no plane of
      // its own corners to keep: it takes one through placeable vertices around it. The pipeline
      // triangulates only vertices another used view shares, so there such corners are T-junction
      // marks (covered through the renderer by tests/pipeline/plan_visibility_test); this
      // fixture triangulates every point of the view, so they are counted apart and reported.
      bool misplaced = false;
      for (int k : f.tess.triangles[t].v)
        misplaced = misplaced || !Placeable(f, k);
      if (misplaced) {
        if (c.plane[t] != f.tess.triangles[t].v) {
          bool on = true;
          for (int k : c.plane[t])
            on = on && OnFacet(f, k, facet);
          ++placed;
          placed_on_facet += on;
        }
        continue;
      }
      if (f.truth.triangle_planar[t] && own_world) {
        ++planar;
        planar_consistent += c.weight[t] >= 0.5f;
        planar_weight += c.weight[t];
        // A planar piece keeps its own plane, or takes a coplanar neighbour's (checked below).
        planar_replanned += c.plane[t] != f.tess.triangles[t].v;
      } else if (!f.truth.triangle_planar[t] && c.plane[t] == f.tess.triangles[t].v) {
        ++nonplanar;
        nonplanar_low += c.weight[t] < 0.5f;
        nonplanar_weight += c.weight[t];
      }
      if (c.plane[t] == f.tess.triangles[t].v) {
        EXPECT_EQ(c.moved_corners[t], 0);
        continue;
      }
      ++replanned;
      // The chosen plane is the facet most of the triangle shows: its corners lie on it.
      for (int k : c.plane[t])
        EXPECT_TRUE(OnFacet(f, k, facet))
            << "view " << src << " triangle " << t << " given the plane of vertices "
            << c.plane[t][0] << ", " << c.plane[t][1] << ", " << c.plane[t][2];
      // Every corner off that facet moves (kept, it would bend the triangle out of the plane);
      // corners on it stay, unless the partner cannot confirm it (not seen there).
      for (int k = 0; k < 3; ++k) {
        const int v = f.tess.triangles[t].v[size_t(k)];
        const bool moved = c.moved_corners[t] >> k & 1u;
        if (!OnFacet(f, v, facet)) {
          EXPECT_TRUE(moved) << "view " << src << " triangle " << t << " corner " << k;
        } else if (moved) {
          ++on_plane_moved;
        }
      }
    }
    std::printf(
        "[noise %.1f px, view %d] planar triangles %d (consistent %d, mean weight %.2f, given a "
        "coplanar neighbour's plane %d); non-planar keeping their plane %d (inconsistent %d, mean "
        "weight %.2f); replanned %d (all sizes %d; corners on the plane moved %d); with an "
        "unplaceable corner %d, on its facet's plane %d\n",
        noise, src, planar, planar_consistent, planar_weight / std::max(1, planar),
        planar_replanned, nonplanar, nonplanar_low, nonplanar_weight / std::max(1, nonplanar),
        replanned, c.replanned, on_plane_moved, placed, placed_on_facet);
    // The weight tells planar pieces from triangles across a discontinuity.
    ASSERT_GT(planar, 0);
    ASSERT_GT(nonplanar, 0);
    EXPECT_GT(planar_weight / planar, nonplanar_weight / nonplanar + 0.1);
    if (noise == 0.0) {
      EXPECT_GE(planar_consistent, 0.95 * planar);
      EXPECT_GT(replanned, 0);
      EXPECT_EQ(planar_replanned, 0);
      EXPECT_EQ(on_plane_moved, 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Noise, PlaneSelection, ::testing::Values(0.0, 0.5),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return i.param == 0.0 ? std::string("exact") : std::string("noise05");
                         });

TEST(PlaneSelection, OffKeepsEveryPlane) {
  const Fixture f = Make(1, 0.0);
  ConsistencyOptions o;
  o.select_planes = false;
  const TriangleConsistency c = ScoreTriangleConsistency(f.tess, f.grey, f.partners, o);
  EXPECT_EQ(c.replanned, 0);
  for (size_t t = 0; t < c.plane.size(); ++t) {
    EXPECT_EQ(c.plane[t], f.tess.triangles[t].v);
    EXPECT_EQ(c.moved_corners[t], 0);
  }
  // The weights of the triangles that keep their plane do not depend on the selection.
  const TriangleConsistency on = ScoreTriangleConsistency(f.tess, f.grey, f.partners);
  for (size_t t = 0; t < c.plane.size(); ++t)
    if (on.plane[t] == f.tess.triangles[t].v) {
      EXPECT_EQ(on.weight[t], c.weight[t]);
    }
}

}  // namespace
}  // namespace sv::mesh
