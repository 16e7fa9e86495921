#include "core/scene/scene.h"

#include <algorithm>
#include <set>

namespace sv {

std::optional<size_t> SceneView::FindPoint(PointId id) const {
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].id == id) return i;
  }
  return std::nullopt;
}

size_t Scene::NumScenePoints() const {
  std::vector<PointId> ids;
  for (const auto& v : views)
    for (const auto& p : v.points)
      ids.push_back(p.id);
  std::sort(ids.begin(), ids.end());
  return static_cast<size_t>(std::unique(ids.begin(), ids.end()) - ids.begin());
}

size_t Scene::NumObservations() const {
  size_t n = 0;
  for (const auto& v : views)
    n += v.points.size();
  return n;
}

std::vector<int> Scene::SharedPointCounts() const {
  const size_t n = views.size();
  std::vector<std::pair<PointId, size_t>> seen;  // (id, view)
  for (size_t v = 0; v < n; ++v)
    for (const auto& p : views[v].points)
      seen.emplace_back(p.id, v);
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  std::vector<int> counts(n * n, 0);
  for (size_t s = 0; s < seen.size();) {
    size_t e = s;
    while (e < seen.size() && seen[e].first == seen[s].first)
      ++e;
    for (size_t a = s; a < e; ++a)
      for (size_t b = a + 1; b < e; ++b)
        ++counts[seen[a].second * n + seen[b].second];
    s = e;
  }
  return counts;
}

std::vector<PointId> Scene::SharedPoints(size_t i, size_t j) const {
  std::vector<PointId> a, b, out;
  for (const auto& p : views.at(i).points)
    a.push_back(p.id);
  for (const auto& p : views.at(j).points)
    b.push_back(p.id);
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace sv
