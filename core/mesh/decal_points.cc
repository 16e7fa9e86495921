#include "core/mesh/decal_points.h"

#include <algorithm>
#include <unordered_set>

namespace sv::mesh {

std::vector<DecalPoint> FindDecalPoints(const SceneView& view, const ViewTessellation& tess,
                                        const PlanarGroups& groups,
                                        const ConsistencyPartner& partner,
                                        const std::vector<PointId>& one_view) {
  std::vector<DecalPoint> out;
  if (groups.vertices.empty() || one_view.empty() ||
      groups.group_of_triangle.size() != tess.triangles.size() ||
      partner.x_in_w.size() != tess.vertices.size())
    return out;
  // Each group's homography into the partner, when first needed: aligned, else its corners' fit.
  std::vector<std::optional<Eigen::Matrix3d>> H(groups.vertices.size());
  std::vector<char> tried(groups.vertices.size(), 0);
  const auto homography = [&](size_t g) -> const std::optional<Eigen::Matrix3d>& {
    if (!tried[g]) {
      tried[g] = 1;
      if (g < groups.w_from_v.size() && groups.w_from_v[g]) {
        H[g] = groups.w_from_v[g];
      } else {
        std::vector<Eigen::Vector2d> a, b;
        GroupCorners(tess, groups.vertices[g], partner, &a, &b);
        if (const auto fit = FitHomography(a, b)) H[g] = fit->dst_from_src;
      }
    }
    return H[g];
  };
  const std::unordered_set<PointId> one(one_view.begin(), one_view.end());
  std::unordered_map<PointId, std::vector<PointId>> edges_of;
  for (const ViewEdge& e : view.edges) {
    edges_of[e.a].push_back(e.b);
    edges_of[e.b].push_back(e.a);
  }
  // Per one-view point, the groups its transferable edge neighbours belong to (one vote per
  // neighbour and group).
  std::unordered_map<PointId, std::unordered_map<int, int>> votes;
  for (const PointId id : one_view) {
    auto& mine = votes[id];
    const auto it = edges_of.find(id);
    if (it == edges_of.end()) continue;
    for (const PointId nb : it->second) {
      if (one.count(nb)) continue;
      const auto u = tess.vertex_of_point.find(nb);
      if (u == tess.vertex_of_point.end()) continue;
      for (size_t g = 0; g < groups.vertices.size(); ++g)
        if (std::binary_search(groups.vertices[g].begin(), groups.vertices[g].end(), u->second))
          ++mine[int(g)];
    }
  }
  for (const PointId id : one_view) {
    const auto index = view.FindPoint(id);
    if (!index) continue;
    // Two of its transferable edge neighbours in one group at least. (Adding the votes of the
    // one-view points it has an edge to - a door's two hidden corners, each joined to one visible
    // corner of the wall - placed a garage's hidden back corners on its side wall: t1 26.39 ->
    // 26.28 dB, t2 unchanged; counting them only for a point inside the convex hull of the
    // group's vertices: t1 26.40, t2 unchanged, the 5-view scene +0.02 dB; not taken.)
    const std::unordered_map<int, int>& total = votes[id];
    int group = -1, best = 1;
    for (const auto& [g, n] : total)
      if (n > best || (n == best && group >= 0 && g < group)) group = g, best = n;
    if (group < 0) continue;
    const auto& Hg = homography(size_t(group));
    if (!Hg) continue;
    const Eigen::Vector2d x(view.points[*index].x, view.points[*index].y);
    const Eigen::Vector3d y = *Hg * x.homogeneous();
    if (!(y.z() > 0) || !y.allFinite()) continue;
    out.push_back({id, group, y.hnormalized()});
  }
  return out;
}

}  // namespace sv::mesh
