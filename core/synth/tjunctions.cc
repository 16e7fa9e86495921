#include "core/synth/tjunctions.h"

#include <algorithm>
#include <set>

#include "core/synth/visibility.h"

namespace sv::synth {
namespace {

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

}  // namespace

std::vector<int> MarkTJunctions(const SynthScene& synth, Scene* scene) {
  std::vector<int> added(synth.views.size(), 0);
  const World& world = synth.world;
  const VisibilityOptions vis = synth.options.view.visibility;
  for (size_t v = 0; v < synth.views.size(); ++v) {
    const PinholeCamera& cam = synth.views[v].camera;
    SceneView& view = scene->views[v];
    const auto projected = ProjectFacets(world, cam, vis.near_m);
    std::set<PointId> visible;
    for (const auto& p : view.points)
      visible.insert(p.id);
    std::vector<ViewEdge> edges = view.edges;
    for (size_t e = 0; e < world.edges.size(); ++e) {
      const int a = world.edges[e].a, b = world.edges[e].b;
      const bool va = visible.count(a), vb = visible.count(b);
      if (va == vb) continue;
      const int s = va ? a : b;  // Visible end: the support's far end S.
      const Eigen::Vector3d XS = world.points[s], XH = world.points[va ? b : a];
      // Bisect the last visible point of the edge (exact visibility, no clearance).
      auto visible_at = [&](double u) {
        const Eigen::Vector3d X = XS + u * (XH - XS);
        if (cam.Depth(X) <= vis.near_m) return false;
        return !IsOccluded(world, projected, X, cam.Project(X), cam.Depth(X), 0.0,
                           vis.depth_tolerance);
      };
      if (!visible_at(0.02)) continue;
      double lo = 0.02, hi = 1.0;
      if (visible_at(hi)) continue;  // Hidden end is off-image or clipped, not occluded.
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (visible_at(mid) ? lo : hi) = mid;
      }
      const Eigen::Vector2d xs = cam.Project(XS);
      const Eigen::Vector2d xt = cam.Project(XS + lo * (XH - XS));
      // The top: the visible edge of this view passing closest to the transition.
      int top = -1;
      double best = 0.5;
      for (size_t k = 0; k < edges.size(); ++k) {
        const auto ia = view.FindPoint(edges[k].a), ib = view.FindPoint(edges[k].b);
        if (!ia || !ib || edges[k].a == s || edges[k].b == s) continue;
        const Eigen::Vector2d pa(view.points[*ia].x, view.points[*ia].y);
        const Eigen::Vector2d pb(view.points[*ib].x, view.points[*ib].y);
        const double d = SegmentDistance(xt, pa, pb);
        if (d < best) {
          best = d;
          top = int(k);
        }
      }
      if (top < 0) continue;
      const auto ia = view.FindPoint(edges[top].a), ib = view.FindPoint(edges[top].b);
      const Eigen::Vector2d pa(view.points[*ia].x, view.points[*ia].y);
      const Eigen::Vector2d pb(view.points[*ib].x, view.points[*ib].y);
      // T: the support's image line meets the top's image line (exactly on the top).
      const Eigen::Vector3d T =
          xs.homogeneous().cross(xt.homogeneous()).cross(pa.homogeneous().cross(pb.homogeneous()));
      if (std::abs(T.z()) < 1e-12) continue;
      const Eigen::Vector2d xT = T.hnormalized();
      const double u = (xT - pa).dot(pb - pa) / (pb - pa).squaredNorm();
      if (u <= 1e-6 || u >= 1 - 1e-6) continue;  // At a corner of the top: not a T.
      const PointId id = kTJunctionIdBase + 2 * PointId(e) + (va ? 1 : 0);
      view.points.push_back({id, xT.x(), xT.y()});
      const ViewEdge old = edges[top];
      edges[top] = {old.a, id};
      edges.push_back({id, old.b});
      edges.push_back({PointId(s), id});
      ++added[v];
    }
    view.edges = edges;
  }
  return added;
}

}  // namespace sv::synth
