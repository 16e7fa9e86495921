#include "core/matching/guided_matching.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "core/geometry/homography.h"
#include "core/matching/warped_window.h"
#include "core/util/timing.h"

namespace sv::matching {
namespace {

// One direction of search: corners of `from` looked for in `to`.
struct Direction {
  const cv::Mat* grey_from = nullptr;
  const cv::Mat* grey_to = nullptr;
  Eigen::Matrix3d F_to_from;  // x_to^T F x_from = 0
  Eigen::Vector3d epipole_in_from, epipole_in_to;
  // The points both views see, in each view, and the Delaunay triangles (indices) in `from`.
  std::vector<Eigen::Vector2d> shared_in_from, shared_in_to;
  std::vector<std::array<int, 3>> triangles;
  Eigen::Matrix3d N_from, N_to, N_to_inv;
};

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

std::vector<std::array<int, 3>> Delaunay(const std::vector<Eigen::Vector2d>& pts,
                                         const cv::Mat& image) {
  std::vector<std::array<int, 3>> out;
  if (pts.size() < 3) return out;
  cv::Subdiv2D subdiv(cv::Rect(-2, -2, image.cols + 4, image.rows + 4));
  std::map<std::pair<float, float>, int> index;
  for (size_t i = 0; i < pts.size(); ++i) {
    const cv::Point2f p(float(pts[i].x()), float(pts[i].y()));
    if (p.x < -2 || p.y < -2 || p.x >= image.cols + 2 || p.y >= image.rows + 2) continue;
    if (!index.emplace(std::make_pair(p.x, p.y), int(i)).second) continue;  // Same position.
    subdiv.insert(p);
  }
  std::vector<cv::Vec6f> tris;
  subdiv.getTriangleList(tris);
  for (const cv::Vec6f& t : tris) {
    std::array<int, 3> v{};
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      auto it = index.find({t[2 * k], t[2 * k + 1]});
      ok = it != index.end();
      if (ok) v[size_t(k)] = it->second;
    }
    if (ok) out.push_back(v);  // Triangles with a corner of the bounding triangle are dropped.
  }
  return out;
}

enum class Outcome { kMatched, kOutside, kFlat, kLowScore };

struct Hit {
  Eigen::Vector2d x_in_to;
  double score = -1.0;
  double second = -1.0;  // The best other local maximum of the score, 1.5 px or more away.
};

// Steps 1-3 of the header for the corner x (pixels of `from`).
Outcome Search(const Direction& d, const Eigen::Vector2d& x, const GuidedMatchingOptions& o,
               Hit* hit) {
  const cv::Mat& ga = *d.grey_from;
  const cv::Mat& gb = *d.grey_to;
  const int r = o.patch_radius;
  if (x.x() < r || x.y() < r || x.x() > ga.cols - 1 - r || x.y() > ga.rows - 1 - r)
    return Outcome::kOutside;
  // The containing triangle.
  const std::array<int, 3>* tri = nullptr;
  for (const auto& t : d.triangles) {
    const auto &p0 = d.shared_in_from[size_t(t[0])], &p1 = d.shared_in_from[size_t(t[1])],
               &p2 = d.shared_in_from[size_t(t[2])];
    const double area = Cross(p0, p1, p2);
    if (area == 0.0) continue;
    const double l0 = Cross(p1, p2, x) / area, l1 = Cross(p2, p0, x) / area,
                 l2 = Cross(p0, p1, x) / area;
    if (l0 >= -1e-9 && l1 >= -1e-9 && l2 >= -1e-9) {
      tri = &t;
      break;
    }
  }
  if (!tri && o.max_outside_px > 0.0) {
    // Just outside the shared points' hull: the plane of the nearest triangle (by its closest
    // corner) still centres the search.
    double nearest = o.max_outside_px * o.max_outside_px;
    for (const auto& t : d.triangles)
      for (int k = 0; k < 3; ++k) {
        const double d2 = (d.shared_in_from[size_t(t[size_t(k)])] - x).squaredNorm();
        if (d2 < nearest) {
          nearest = d2;
          tri = &t;
        }
      }
  }
  if (!tri) return Outcome::kOutside;
  std::array<Eigen::Vector3d, 3> in_from, in_to;
  for (int k = 0; k < 3; ++k) {
    in_from[size_t(k)] = d.N_from * d.shared_in_from[size_t((*tri)[size_t(k)])].homogeneous();
    in_to[size_t(k)] = d.N_to * d.shared_in_to[size_t((*tri)[size_t(k)])].homogeneous();
  }
  const auto Hn =
      PlaneHomography(in_from, in_to, d.N_from * d.epipole_in_from, d.N_to * d.epipole_in_to);
  if (!Hn) return Outcome::kOutside;
  const Eigen::Matrix3d H = d.N_to_inv * *Hn * d.N_from;
  // The window of `from` (mean removed) and its image offsets through H, relative to H x.
  const std::optional<WarpedWindow> window = MakeWarpedWindow(ga, x, H, r);
  if (!window) return Outcome::kOutside;
  if (window->Contrast() < o.min_contrast) return Outcome::kFlat;
  const Eigen::Vector2d q = window->centre;

  // The epipolar line of x in `to`, and the foot of H x on it.
  const Eigen::Vector3d l = d.F_to_from * x.homogeneous();
  const double norm = l.head<2>().norm();
  if (norm == 0.0) return Outcome::kOutside;
  const Eigen::Vector2d n = l.head<2>() / norm;
  const Eigen::Vector2d dir(-n.y(), n.x());
  const Eigen::Vector2d foot = q - (l.dot(q.homogeneous()) / norm) * n;

  const int steps = int(std::floor(o.search_px / o.step_px));
  std::vector<double> score(size_t(2 * steps + 1), -2.0);
  std::vector<double> b;
  int best = -1;
  for (int i = -steps; i <= steps; ++i) {
    const std::optional<double> ncc = Correlate(*window, gb, foot + (i * o.step_px) * dir, &b);
    if (!ncc) continue;
    const size_t at = size_t(i + steps);
    score[at] = *ncc;
    if (best < 0 || score[at] > score[size_t(best)]) best = int(at);
  }
  if (best < 0) return Outcome::kOutside;
  // A maximum at the end of the range is no peak: the correspondent may lie beyond it.
  if (best == 0 || best == int(score.size()) - 1 || score[size_t(best - 1)] < -1.0 ||
      score[size_t(best + 1)] < -1.0)
    return Outcome::kLowScore;
  const double s0 = score[size_t(best - 1)], s1 = score[size_t(best)], s2 = score[size_t(best + 1)];
  const double curvature = s0 - 2.0 * s1 + s2;
  const double delta = curvature < 0.0 ? std::clamp(0.5 * (s0 - s2) / curvature, -0.5, 0.5) : 0.0;
  double second = -1.0;
  for (int i = 1; i + 1 < int(score.size()); ++i)
    if (std::abs(i - best) * o.step_px > 1.5 && score[size_t(i)] >= score[size_t(i - 1)] &&
        score[size_t(i)] >= score[size_t(i + 1)])
      second = std::max(second, score[size_t(i)]);
  hit->second = second;
  hit->score = s1;
  hit->x_in_to = foot + ((best - steps + delta) * o.step_px) * dir;
  return s1 >= o.min_ncc ? Outcome::kMatched : Outcome::kLowScore;
}

Direction MakeDirection(const Scene& scene, const SceneGeometry& geometry,
                        const std::vector<cv::Mat>& grey, int from, int to) {
  Direction d;
  d.grey_from = &grey[size_t(from)];
  d.grey_to = &grey[size_t(to)];
  d.F_to_from = *geometry.Fundamental(from, to);
  const PairGeometry& pair = *geometry.FindPair(from, to);
  d.epipole_in_from = from == pair.view_a ? pair.epipoles.in_a : pair.epipoles.in_b;
  d.epipole_in_to = from == pair.view_a ? pair.epipoles.in_b : pair.epipoles.in_a;
  const SceneView& vf = scene.views[size_t(from)];
  const SceneView& vt = scene.views[size_t(to)];
  for (const ViewPoint& p : vf.points)
    if (const auto j = vt.FindPoint(p.id)) {
      d.shared_in_from.emplace_back(p.x, p.y);
      d.shared_in_to.emplace_back(vt.points[*j].x, vt.points[*j].y);
    }
  d.triangles = Delaunay(d.shared_in_from, grey[size_t(from)]);
  d.N_from = ImageNormalizer(grey[size_t(from)]);
  d.N_to = ImageNormalizer(grey[size_t(to)]);
  d.N_to_inv = d.N_to.inverse();
  return d;
}

bool NearAny(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& x, double r) {
  return std::any_of(pts.begin(), pts.end(),
                     [&](const Eigen::Vector2d& p) { return (p - x).squaredNorm() < r * r; });
}

}  // namespace

nlohmann::json DensifyReport::ToJson() const {
  nlohmann::json dirs = nlohmann::json::array();
  for (const DirectionStats& s : directions)
    dirs.push_back({{"from", s.from},
                    {"to", s.to},
                    {"candidates", s.candidates},
                    {"matched", s.matched},
                    {"new_points", s.new_points},
                    {"outside", s.outside},
                    {"flat", s.flat},
                    {"low_score", s.low_score},
                    {"failed_back", s.failed_back},
                    {"ambiguous", s.ambiguous},
                    {"conflicts", s.conflicts},
                    {"occluded", s.occluded}});
  return {{"method", "guided epipolar NCC"},
          {"observations_added", observations_added},
          {"points_added", points_added},
          {"directions", std::move(dirs)}};
}

namespace {

// Where point `id`, seen at x_from in `from`, lies in `to` by the epipolar lines from `from` and
// from a third taking-part view that sees it (the best-conditioned one): nullopt when no such
// view exists or the lines are nearly parallel (the three centres nearly collinear there).
template <class TakingPart>
std::optional<Eigen::Vector2d> PredictFromThirdView(const Scene& scene,
                                                    const SceneGeometry& geometry, PointId id,
                                                    int from, int to, const Eigen::Vector2d& x_from,
                                                    const TakingPart& taking_part) {
  const auto F_from = geometry.Fundamental(from, to);
  if (!F_from) return std::nullopt;
  const Eigen::Vector3d l1 = *F_from * x_from.homogeneous();
  std::optional<Eigen::Vector2d> best;
  double best_sine = 0.2;  // Lines closer than ~11.5 degrees: no prediction.
  for (int c = 0; c < int(scene.views.size()); ++c) {
    if (c == from || c == to || !taking_part(c)) continue;
    const auto i = geometry.views[size_t(c)].Find(id);
    if (!i) continue;
    const PairGeometry* pc = geometry.FindPair(c, to);
    const auto j = pc ? pc->Find(id) : std::nullopt;
    const auto F_c = geometry.Fundamental(c, to);
    if (!F_c || (j && !pc->points[*j].inlier)) continue;
    const ViewPoint& q = scene.views[size_t(c)].points[size_t(*i)];
    const Eigen::Vector3d l2 = *F_c * Eigen::Vector3d(q.x, q.y, 1.0);
    const double n1 = l1.head<2>().norm(), n2 = l2.head<2>().norm();
    if (!(n1 > 0 && n2 > 0)) continue;
    const double sine = std::abs(l1.x() * l2.y() - l1.y() * l2.x()) / (n1 * n2);
    const Eigen::Vector3d x = l1.cross(l2);
    if (sine > best_sine && std::abs(x.z()) > 1e-12 * x.head<2>().norm()) {
      best_sine = sine;
      best = x.hnormalized();
    }
  }
  return best;
}

}  // namespace

DensifyReport DensifyScene(Scene* scene, const std::vector<std::vector<ViewPoint>>& unmatched,
                           const GuidedMatchingOptions& options) {
  const auto start = SteadyClock::now();
  // Lazy: only the pairs among the views taking part are fitted (and the third views' pairs
  // with them that a prediction asks for).
  const SceneGeometry geometry = ComputeSceneGeometry(*scene, {.eager = false});
  DensifyReport report;
  const size_t n = scene->views.size();
  std::vector<cv::Mat> grey(n);
  for (size_t v = 0; v < n; ++v) {
    const cv::Mat& px = scene->views[v].pixels;
    if (px.empty()) continue;
    cv::Mat g8;
    if (px.channels() == 3) {
      cv::cvtColor(px, g8, cv::COLOR_BGR2GRAY);
    } else if (px.channels() == 4) {
      cv::cvtColor(px, g8, cv::COLOR_BGRA2GRAY);
    } else {
      g8 = px;
    }
    g8.convertTo(grey[v], CV_32F);
  }
  // Corners matched nowhere yet, per view; consumed as they find matches.
  std::vector<std::vector<ViewPoint>> loose(n);
  for (size_t v = 0; v < n && v < unmatched.size(); ++v)
    loose[v] = unmatched[v];
  PointId next_id = 0;
  for (const SceneView& v : scene->views)
    for (const ViewPoint& p : v.points)
      next_id = std::max(next_id, p.id + 1);

  auto taking_part = [&](int v) {
    return options.views.empty() ||
           std::find(options.views.begin(), options.views.end(), v) != options.views.end();
  };
  for (const PairKey& key : geometry.pair_keys()) {
    if (!taking_part(key.view_a) || !taking_part(key.view_b)) continue;
    const PairGeometry& pair = *geometry.FindPair(key.view_a, key.view_b);
    if (!pair.has_fundamental || pair.degenerate) continue;
    for (const auto& direction :
         {std::pair{pair.view_a, pair.view_b}, {pair.view_b, pair.view_a}}) {
      // Plain variables, not a structured binding: the lambdas below use them, and clang before
      // 16 cannot capture structured bindings (the sanitize and fuzz presets build with clang-14).
      const int from = direction.first, to = direction.second;
      if (grey[size_t(from)].empty() || grey[size_t(to)].empty()) continue;
      const Direction fwd = MakeDirection(*scene, geometry, grey, from, to);
      const Direction back = MakeDirection(*scene, geometry, grey, to, from);
      if (fwd.triangles.empty() || back.triangles.empty()) continue;
      DirectionStats stats;
      stats.from = from;
      stats.to = to;
      SceneView& vf = scene->views[size_t(from)];
      SceneView& vt = scene->views[size_t(to)];
      std::vector<Eigen::Vector2d> existing_in_to;
      for (const ViewPoint& p : vt.points)
        existing_in_to.emplace_back(p.x, p.y);
      struct Candidate {
        std::optional<PointId> id;  // nullopt: a loose corner, index `loose_index`.
        size_t loose_index = 0;
        Eigen::Vector2d x_in_from;
        Hit hit;
      };
      std::vector<Candidate> found;
      auto try_corner = [&](Candidate c) {
        ++stats.candidates;
        switch (Search(fwd, c.x_in_from, options, &c.hit)) {
          case Outcome::kOutside:
            ++stats.outside;
            return;
          case Outcome::kFlat:
            ++stats.flat;
            return;
          case Outcome::kLowScore:
            ++stats.low_score;
            return;
          case Outcome::kMatched:
            break;
        }
        Hit back_hit;
        const Outcome bo = Search(back, c.hit.x_in_to, options, &back_hit);
        if (bo != Outcome::kMatched ||
            (back_hit.x_in_to - c.x_in_from).norm() > options.max_back_px) {
          ++stats.failed_back;
          return;
        }
        if (std::min(c.hit.score - c.hit.second, back_hit.score - back_hit.second) <
            options.min_margin) {
          ++stats.ambiguous;
          return;
        }
        if (NearAny(existing_in_to, c.hit.x_in_to, options.min_separation_px)) {
          ++stats.conflicts;
          return;
        }
        // A tracked point that a third taking-part view sees is already fixed in `to`: its two
        // epipolar lines meet there. A match elsewhere on the line is another surface's corner
        // (the point is hidden in `to`, by its own object or another: the known limit of a local
        // window), not the point.
        if (c.id)
          if (const auto predicted = PredictFromThirdView(*scene, geometry, *c.id, from, to,
                                                          c.x_in_from, taking_part)) {
            const PairGeometry* pt = geometry.FindPair(from, to);
            const double tol = std::max(options.third_view_px, 4.0 * (pt ? pt->sigma_px : 0.0));
            if ((*predicted - c.hit.x_in_to).norm() > tol) {
              ++stats.occluded;
              return;
            }
          }
        found.push_back(c);
      };
      // A tracked point that some pair of taking-part views calls an outlier is no single scene
      // point (a T-junction's marks, a mismatch): nothing to look for. (Views outside the set take
      // no part: one of them may be the view a render is compared with.)
      const auto consistent = [&](PointId id) {
        for (int c = 0; c < int(n); ++c) {
          if (c == from || !taking_part(c)) continue;
          const PairGeometry* pc = geometry.FindPair(from, c);
          const auto j = pc ? pc->Find(id) : std::nullopt;
          if (j && pc->has_fundamental && !pc->points[*j].inlier) return false;
        }
        return true;
      };
      for (const ViewPoint& p : vf.points)
        if (!vt.FindPoint(p.id) && consistent(p.id))
          try_corner({p.id, 0, Eigen::Vector2d(p.x, p.y), {}});
      for (size_t i = 0; i < loose[size_t(from)].size(); ++i) {
        const ViewPoint& p = loose[size_t(from)][i];
        try_corner({std::nullopt, i, Eigen::Vector2d(p.x, p.y), {}});
      }
      // Two matches on one spot of `to`: keep the better score.
      std::sort(found.begin(), found.end(),
                [](const Candidate& x, const Candidate& y) { return x.hit.score > y.hit.score; });
      std::vector<Eigen::Vector2d> accepted;
      std::vector<bool> loose_used(loose[size_t(from)].size(), false);
      for (const Candidate& c : found) {
        if (NearAny(accepted, c.hit.x_in_to, options.min_separation_px)) {
          ++stats.conflicts;
          continue;
        }
        accepted.push_back(c.hit.x_in_to);
        PointId id;
        if (c.id) {
          id = *c.id;
        } else {
          id = next_id++;
          const ViewPoint& corner = loose[size_t(from)][c.loose_index];
          vf.points.push_back({id, corner.x, corner.y});
          loose_used[c.loose_index] = true;
          ++stats.new_points;
        }
        vt.points.push_back({id, c.hit.x_in_to.x(), c.hit.x_in_to.y(), /*guided=*/true});
        ++stats.matched;
      }
      // Loose corners of `from` that became points, and loose corners of `to` on a new match
      // (the same corner, detected there too), are no longer loose.
      std::vector<ViewPoint> keep;
      for (size_t i = 0; i < loose[size_t(from)].size(); ++i)
        if (!loose_used[i]) keep.push_back(loose[size_t(from)][i]);
      loose[size_t(from)] = std::move(keep);
      std::erase_if(loose[size_t(to)], [&](const ViewPoint& p) {
        return NearAny(accepted, Eigen::Vector2d(p.x, p.y), options.min_separation_px);
      });
      report.observations_added += stats.matched;
      report.points_added += stats.new_points;
      report.directions.push_back(stats);
    }
  }
  for (SceneView& v : scene->views)
    std::sort(v.points.begin(), v.points.end(),
              [](const ViewPoint& x, const ViewPoint& y) { return x.id < y.id; });
  report.ms = MsSince(start);
  scene->extra["densified"] = report.ToJson();
  return report;
}

}  // namespace sv::matching
