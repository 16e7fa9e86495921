#include "core/photos/tracks.h"

#include <algorithm>
#include <cstdint>
#include <map>
#include <numeric>

#include "core/geometry/fundamental.h"
#include "core/geometry/homography.h"

namespace sv::photos {
namespace {

struct UnionFind {
  explicit UnionFind(size_t n) : parent(n), views(n, 0) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  size_t Find(size_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  std::vector<size_t> parent;
  std::vector<std::uint64_t> views;  // Of each root: the views its nodes lie in.
};

}  // namespace

std::vector<Track> BuildTracks(const std::vector<int>& num_corners,
                               const std::vector<PairMatches>& matches,
                               const std::vector<std::vector<Eigen::Vector2d>>& corners,
                               const std::vector<PairModel>& models, TrackStats* stats_out) {
  TrackStats stats;
  const size_t n = num_corners.size();
  std::vector<size_t> first(n + 1, 0);
  for (size_t v = 0; v < n; ++v)
    first[v + 1] = first[v] + size_t(num_corners[v]);
  UnionFind uf(first[n]);
  for (size_t v = 0; v < n; ++v)
    for (size_t i = first[v]; i < first[v + 1]; ++i)
      uf.views[i] = std::uint64_t(1) << v;

  struct Link {
    double score;
    int va, a, vb, b;
  };
  std::vector<Link> links;
  for (const PairMatches& pm : matches)
    for (const CornerMatch& m : pm.matches)
      links.push_back({m.score, pm.view_a, m.a, pm.view_b, m.b});
  std::sort(links.begin(), links.end(), [](const Link& x, const Link& y) {
    if (x.score != y.score) return x.score > y.score;
    return std::tie(x.va, x.a, x.vb, x.b) < std::tie(y.va, y.a, y.vb, y.b);
  });
  stats.links = int(links.size());
  for (const Link& l : links) {
    const size_t ra = uf.Find(first[size_t(l.va)] + size_t(l.a));
    const size_t rb = uf.Find(first[size_t(l.vb)] + size_t(l.b));
    if (ra == rb) continue;
    if (uf.views[ra] & uf.views[rb]) {
      ++stats.links_refused_same_view;
      continue;
    }
    // The smaller index becomes the root: the result does not depend on the order of equal links.
    const size_t root = std::min(ra, rb), other = std::max(ra, rb);
    uf.parent[other] = root;
    uf.views[root] |= uf.views[other];
  }

  std::map<size_t, Track> groups;  // By root; filled in node order, so views ascend.
  for (size_t v = 0; v < n; ++v)
    for (size_t i = first[v]; i < first[v + 1]; ++i) {
      const size_t root = uf.Find(i);
      if (uf.views[root] == (std::uint64_t(1) << v)) continue;  // A lone corner.
      groups[root].observations.push_back({int(v), int(i - first[v])});
    }

  std::map<std::pair<int, int>, const PairModel*> model_of;
  for (const PairModel& m : models)
    model_of[{m.view_a, m.view_b}] = &m;
  const auto violates = [&](const Observation& u, const Observation& w, double* err) {
    const Observation& a = u.view < w.view ? u : w;
    const Observation& b = u.view < w.view ? w : u;
    auto it = model_of.find({a.view, b.view});
    if (it == model_of.end()) return false;
    const PairModel& m = *it->second;
    const Eigen::Vector2d& xa = corners[size_t(a.view)][size_t(a.corner)];
    const Eigen::Vector2d& xb = corners[size_t(b.view)][size_t(b.corner)];
    if (m.planar) {
      *err = HomographyTransferError(m.H_b_from_a, xa, xb);
    } else if (m.has_fundamental) {
      *err = SampsonDistance(m.F_b_from_a, xa, xb);
    } else {
      return false;
    }
    return !(*err <= m.threshold_px);
  };

  std::vector<Track> tracks;
  for (auto& [root, track] : groups) {
    auto& obs = track.observations;
    while (obs.size() >= 2) {
      std::vector<int> count(obs.size(), 0);
      std::vector<double> total(obs.size(), 0.0);
      bool any = false;
      for (size_t i = 0; i < obs.size(); ++i)
        for (size_t j = i + 1; j < obs.size(); ++j) {
          double err = 0.0;
          if (violates(obs[i], obs[j], &err)) {
            any = true;
            ++count[i];
            ++count[j];
            total[i] += std::min(err, 1e6);
            total[j] += std::min(err, 1e6);
          }
        }
      if (!any) break;
      size_t worst = 0;
      for (size_t i = 1; i < obs.size(); ++i)
        if (count[i] > count[worst] || (count[i] == count[worst] && total[i] > total[worst]))
          worst = i;
      obs.erase(obs.begin() + std::ptrdiff_t(worst));
      ++stats.observations_dropped;
    }
    if (obs.size() < 2) {
      ++stats.tracks_dropped;
      continue;
    }
    tracks.push_back(std::move(track));
  }
  std::sort(tracks.begin(), tracks.end(), [](const Track& x, const Track& y) {
    const Observation &a = x.observations[0], &b = y.observations[0];
    return std::tie(a.view, a.corner) < std::tie(b.view, b.corner);
  });
  stats.tracks = int(tracks.size());
  stats.by_views.assign(n + 1, 0);
  for (const Track& t : tracks)
    ++stats.by_views[t.observations.size()];
  if (stats_out) *stats_out = stats;
  return tracks;
}

}  // namespace sv::photos
