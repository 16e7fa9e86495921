// Points only one source shows, placed on a planar group by their scene edges (decal_points.h):
// a wall with a door whose bottom-left corner the partner cannot see, a box in front of it whose
// hidden back corner joins two corners of its top, and two points the rule must leave alone.
#include "core/mesh/decal_points.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace sv::mesh {
namespace {

SceneView View() {
  SceneView v;
  v.width = 400;
  v.height = 400;
  const std::vector<std::tuple<PointId, double, double>> points = {
      {1, 100, 100},  {2, 300, 100},  {3, 300, 300},  {4, 100, 300},   // wall
      {5, 180, 200},  {6, 220, 200},  {7, 180, 280},  {8, 220, 280},   // door (7 hidden)
      {10, 320, 150}, {11, 380, 150}, {12, 380, 200}, {13, 320, 200},  // box top
      {14, 350, 130},                                                  // box back (hidden)
      {15, 150, 150},                                                  // one edge to the wall
      {16, 310, 120}};  // one edge to the wall, one to the box
  for (const auto& [id, x, y] : points)
    v.points.push_back({id, x, y});
  for (const auto& [a, b] : std::vector<std::pair<PointId, PointId>>{{1, 2},
                                                                     {2, 3},
                                                                     {3, 4},
                                                                     {4, 1},
                                                                     {5, 6},
                                                                     {6, 8},
                                                                     {8, 7},
                                                                     {7, 5},
                                                                     {10, 11},
                                                                     {11, 12},
                                                                     {12, 13},
                                                                     {13, 10},
                                                                     {14, 10},
                                                                     {14, 11},
                                                                     {15, 1},
                                                                     {16, 2},
                                                                     {16, 10}})
    v.edges.push_back({a, b});
  return v;
}

Eigen::Matrix3d Wall() {
  Eigen::Matrix3d H;
  H << 0.95, 0.02, 14.0, -0.01, 1.0, 3.0, 1e-4, 0.0, 1.0;
  return H;
}
Eigen::Matrix3d BoxTop() {
  Eigen::Matrix3d H;
  H << 1.1, 0.0, -20.0, 0.05, 0.9, 8.0, 0.0, 2e-4, 1.0;
  return H;
}

TEST(DecalPoints, AHiddenCornerTakesThePlaneOfTwoOfItsEdges) {
  const SceneView full = View();
  const std::vector<PointId> one_view = {7, 14, 15, 16};
  SceneView transferable = full;
  transferable.points.clear();
  transferable.edges.clear();
  for (const ViewPoint& p : full.points)
    if (std::find(one_view.begin(), one_view.end(), p.id) == one_view.end())
      transferable.points.push_back(p);
  for (const ViewEdge& e : full.edges)
    if (std::find(one_view.begin(), one_view.end(), e.a) == one_view.end() &&
        std::find(one_view.begin(), one_view.end(), e.b) == one_view.end())
      transferable.edges.push_back(e);
  const ViewTessellation tess = TessellateView(transferable, 0);

  const std::set<PointId> wall = {1, 2, 3, 4, 5, 6, 8}, box = {10, 11, 12, 13};
  PlanarGroups groups;
  groups.vertices.resize(2);
  ConsistencyPartner partner;
  partner.view = 1;
  partner.x_in_w.resize(tess.vertices.size());
  for (size_t i = 0; i < tess.vertices.size(); ++i) {
    const TessVertex& v = tess.vertices[i];
    const bool on_wall = wall.count(v.id) > 0;
    if (!on_wall && !box.count(v.id)) continue;
    groups.vertices[on_wall ? 0 : 1].push_back(int(i));
    partner.x_in_w[i] = ((on_wall ? Wall() : BoxTop()) * v.x_in_src.homogeneous()).hnormalized();
  }
  groups.group_of_triangle.assign(tess.triangles.size(), -1);
  for (size_t t = 0; t < tess.triangles.size(); ++t)
    for (int g = 0; g < 2; ++g) {
      const auto& members = groups.vertices[size_t(g)];
      const auto& tv = tess.triangles[t].v;
      if (std::all_of(tv.begin(), tv.end(),
                      [&](int k) { return std::binary_search(members.begin(), members.end(), k); }))
        groups.group_of_triangle[t] = g;
    }
  groups.partner = 0;
  groups.partner_view = 1;
  groups.w_from_v = {Wall(), BoxTop()};

  const std::vector<DecalPoint> decals = FindDecalPoints(full, tess, groups, partner, one_view);
  ASSERT_EQ(decals.size(), 2u);
  EXPECT_EQ(decals[0].id, 7);
  EXPECT_EQ(decals[0].group, 0);
  EXPECT_LT((decals[0].x_in_partner - (Wall() * Eigen::Vector3d(180, 280, 1)).hnormalized()).norm(),
            1e-9);
  EXPECT_EQ(decals[1].id, 14);
  EXPECT_EQ(decals[1].group, 1);
  EXPECT_LT(
      (decals[1].x_in_partner - (BoxTop() * Eigen::Vector3d(350, 130, 1)).hnormalized()).norm(),
      1e-9);
  // 15 (one edge to the wall) and 16 (one edge to the wall, one to the box) stay out.

  // Without the groups' homographies the corners' fit gives the same plane (exact corners).
  groups.w_from_v = {std::nullopt, std::nullopt};
  const std::vector<DecalPoint> fitted = FindDecalPoints(full, tess, groups, partner, one_view);
  ASSERT_EQ(fitted.size(), 2u);
  EXPECT_LT((fitted[0].x_in_partner - decals[0].x_in_partner).norm(), 1e-6);
  EXPECT_LT((fitted[1].x_in_partner - decals[1].x_in_partner).norm(), 1e-6);
}

}  // namespace
}  // namespace sv::mesh
