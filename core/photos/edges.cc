#include "core/photos/edges.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/photos/point_grid.h"
#include "core/vgg/vgg_import.h"

namespace sv::photos {
namespace {

double Orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Do segments pq and rs cross at a point interior to both?
bool Cross(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r,
           const Eigen::Vector2d& s) {
  const double d1 = Orient(p, q, r), d2 = Orient(p, q, s), d3 = Orient(r, s, p),
               d4 = Orient(r, s, q);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

}  // namespace

EdgeResult BuildEdges(const std::vector<std::vector<Segment>>& segments,
                      const std::vector<std::vector<ViewPoint>>& points, const EdgeOptions& o) {
  const size_t n = segments.size();
  EdgeResult out;
  out.edges.resize(n);
  out.tjunctions.resize(n);
  // (a, b) -> the views joining them.
  std::map<std::pair<PointId, PointId>, std::set<int>> support;
  std::vector<std::vector<std::pair<PointId, PointId>>> found(n);
  for (size_t v = 0; v < n; ++v) {
    std::vector<vgg::LineSegment> segs;
    for (const Segment& s : segments[v])
      segs.push_back({s.a.x(), s.a.y(), s.b.x(), s.b.y()});
    out.stats.segments += int(segs.size());
    const vgg::SnapResult snap = vgg::SnapSegmentsToPoints(segs, points[v], o.snap_px);
    const double noise = vgg::CornerLineNoisePx(segs, points[v], o.snap_px);
    const double distance = std::min(o.snap_px, std::max(o.chain_min_px, o.chain_sigmas * noise));
    const vgg::ChainResult chain =
        vgg::ChainSegmentsThroughPoints(segs, points[v], distance, o.snap_px, snap.edges);
    for (const auto* list : {&snap.edges, &chain.edges})
      for (const ViewEdge& e : *list) {
        const std::pair<PointId, PointId> key{std::min(e.a, e.b), std::max(e.a, e.b)};
        if (support[key].insert(int(v)).second) {
          found[v].push_back(key);
          ++out.stats.candidate_edges;
        }
      }
  }

  for (size_t v = 0; v < n; ++v) {
    std::map<PointId, Eigen::Vector2d> at;
    for (const ViewPoint& p : points[v])
      at[p.id] = {p.x, p.y};
    struct Candidate {
      std::pair<PointId, PointId> key;
      int views;
      double length;
    };
    std::vector<Candidate> cands;
    for (const auto& key : found[v]) {
      const int views = int(support[key].size());
      if (views < o.min_views) {
        ++out.stats.single_view;
        continue;
      }
      cands.push_back({key, views, (at[key.first] - at[key.second]).norm()});
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
      if (x.views != y.views) return x.views > y.views;
      if (x.length != y.length) return x.length < y.length;
      return x.key < y.key;
    });
    std::vector<Candidate> kept;
    for (const Candidate& c : cands) {
      const Eigen::Vector2d &p = at[c.key.first], &q = at[c.key.second];
      const bool crosses = std::any_of(kept.begin(), kept.end(), [&](const Candidate& k) {
        if (k.key.first == c.key.first || k.key.first == c.key.second ||
            k.key.second == c.key.first || k.key.second == c.key.second)
          return false;
        return Cross(p, q, at[k.key.first], at[k.key.second]);
      });
      if (crosses) {
        ++out.stats.crossing_dropped;
        continue;
      }
      kept.push_back(c);
    }
    for (const Candidate& c : kept)
      out.edges[v].push_back({c.key.first, c.key.second});
    std::sort(out.edges[v].begin(), out.edges[v].end(), [](const ViewEdge& x, const ViewEdge& y) {
      return std::tie(x.a, x.b) < std::tie(y.a, y.b);
    });
    out.stats.edges += int(out.edges[v].size());

    // T-junction candidates.
    const std::vector<Segment>& segs = segments[v];
    double max_x = 1.0, max_y = 1.0;
    for (const ViewPoint& p : points[v]) {
      max_x = std::max(max_x, p.x);
      max_y = std::max(max_y, p.y);
    }
    PointGrid corner_grid(16.0, int(max_x) + 2, int(max_y) + 2);
    std::vector<Eigen::Vector2d> corner_xy;
    for (const ViewPoint& p : points[v]) {
      corner_xy.emplace_back(p.x, p.y);
      corner_grid.Add(corner_xy.back(), int(corner_xy.size()) - 1);
    }
    const double min_sine = std::sin(20.0 * M_PI / 180.0);
    for (size_t i = 0; i < segs.size(); ++i)
      for (const Eigen::Vector2d& e : {segs[i].a, segs[i].b}) {
        bool near_corner = false;
        corner_grid.ForNear(e, o.snap_px, [&](int k) {
          near_corner = near_corner || (corner_xy[size_t(k)] - e).norm() <= o.snap_px;
        });
        if (near_corner) continue;
        const Eigen::Vector2d u = (segs[i].b - segs[i].a).normalized();
        for (size_t j = 0; j < segs.size(); ++j) {
          if (j == i) continue;
          const double len = segs[j].length();
          if (!(len > 2 * o.tjunction_inside_px)) continue;
          const Eigen::Vector2d w = (segs[j].b - segs[j].a) / len;
          const Eigen::Vector2d d = e - segs[j].a;
          const double t = w.dot(d), dist = std::abs(w.x() * d.y() - w.y() * d.x());
          if (dist > o.tjunction_px || t < o.tjunction_inside_px || t > len - o.tjunction_inside_px)
            continue;
          if (std::abs(u.x() * w.y() - u.y() * w.x()) < min_sine) continue;
          const bool dup =
              std::any_of(out.tjunctions[v].begin(), out.tjunctions[v].end(),
                          [&](const Eigen::Vector2d& x) { return (x - e).norm() < 2.0; });
          if (!dup) out.tjunctions[v].push_back(e);
          break;
        }
      }
    out.stats.tjunction_candidates += int(out.tjunctions[v].size());
  }
  return out;
}

}  // namespace sv::photos
