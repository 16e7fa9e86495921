#include "core/transfer/transfer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "core/geometry/bundle.h"
#include "core/geometry/projective.h"
#include "core/transfer/fusion.h"
#include "core/transfer/internal.h"
#include "core/util/error.h"

namespace sv {

using namespace transfer_internal;

const char* TransferMethodName(TransferMethod m) {
  switch (m) {
    case TransferMethod::kAllSeeds:
      return "all-seeds";
    case TransferMethod::kPaper:
      return "paper";
    case TransferMethod::kEpipolar:
      return "epipolar";
  }
  return "?";
}

TransferMethod ParseTransferMethod(const std::string& name, const std::string& field) {
  if (name == "all-seeds") return TransferMethod::kAllSeeds;
  if (name == "paper") return TransferMethod::kPaper;
  if (name == "epipolar") return TransferMethod::kEpipolar;
  throw InputError(
      field + ": unknown transfer method '" + name + "' (accepted: all-seeds, paper, epipolar)",
      field);
}

const TransferredPoint* TransferResult::Find(PointId id) const {
  auto it = std::lower_bound(points.begin(), points.end(), id,
                             [](const TransferredPoint& p, PointId v) { return p.id < v; });
  if (it == points.end() || it->id != id) return nullptr;
  return &*it;
}

const SourceLink* TransferResult::Source(int view) const {
  for (const auto& s : sources)
    if (s.view == view) return &s;
  return nullptr;
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

int MinSeedsPerView(TransferMethod m) {
  return m == TransferMethod::kAllSeeds ? kMinSeedsResection : kMinSeedsFundamental;
}

std::string MinSeedsWhy(TransferMethod m) {
  if (m == TransferMethod::kAllSeeds)
    return "the all-seeds method fits the novel view's 3x4 projective camera (11 degrees of "
           "freedom, 2 equations per "
           "seed): at least 6 seeds seen in two source views, not all coplanar";
  return std::string("the ") + TransferMethodName(m) +
         " method estimates the fundamental matrix between the novel view and each source view (7 "
         "degrees of freedom, "
         "8 points for the linear algorithm): at least 8 seeds per source view, 4 of them "
         "non-coplanar for the "
         "projection basis";
}

// The index in result.pairs of the link for pair `pg`; -1 when the request does not use it.
int LinkIndex(const TransferResult& result, const PairGeometry& pg) {
  for (size_t i = 0; i < result.pairs.size(); ++i)
    if (result.pairs[i].view_a == pg.view_a && result.pairs[i].view_b == pg.view_b) return int(i);
  return -1;
}

// Linear triangulation of (x_a, x_b) with the pair's cameras, in each view's normalized
// coordinates (conditioning); the point is in the pair's frame.
Eigen::Vector4d TriangulateInPair(const SceneGeometry& geometry, const PairGeometry& pg,
                                  const Eigen::Vector2d& x_a, const Eigen::Vector2d& x_b) {
  const Matrix34d cams_n[2] = {geometry.views[pg.view_a].T * pg.P_a,
                               geometry.views[pg.view_b].T * pg.P_b};
  const Eigen::Vector2d xn[2] = {(geometry.views[pg.view_a].T * Homogeneous(x_a)).head<2>(),
                                 (geometry.views[pg.view_b].T * Homogeneous(x_b)).head<2>()};
  return TriangulateLinear(cams_n, xn);
}

}  // namespace

TransferResult Transfer(const Scene& scene, const SceneGeometry& geometry, const SeedsDocument& doc,
                        const TransferOptions& options) {
  const auto t0 = Clock::now();
  if (geometry.views.size() != scene.views.size())
    throw std::logic_error("Transfer: the scene geometry was computed for another scene");
  ValidateSeedsAgainstScene(doc, scene, "seeds", [&](PointId id) {
    for (const auto& v : geometry.views)
      if (v.index.count(id)) return true;
    return false;
  });
  TransferResult result;
  result.method = options.method;
  result.width = doc.width;
  result.height = doc.height;
  Context ctx;
  ctx.scene = &scene;
  ctx.geometry = &geometry;
  ctx.options = &options;
  ctx.width = doc.width;
  ctx.height = doc.height;
  ctx.warnings = &result.warnings;
  ctx.seeds = doc.seeds;
  std::sort(ctx.seeds.begin(), ctx.seeds.end(),
            [](const Seed& a, const Seed& b) { return a.id < b.id; });
  {
    std::vector<Eigen::Vector2d> xs;
    for (const Seed& s : ctx.seeds)
      xs.emplace_back(s.x, s.y);
    ctx.T_n = NormalizingTransform(xs);
    ctx.T_n_inv = ctx.T_n.inverse();
    result.T_novel = ctx.T_n;
  }
  const TransferMethod method = options.method;
  const int need = MinSeedsPerView(method);
  if (static_cast<int>(doc.seeds.size()) < need)
    throw GeometryError("seeds: " + std::to_string(doc.seeds.size()) +
                            " seeds given, too few: " + MinSeedsWhy(method),
                        "seeds");

  // Source selection.
  std::vector<int> shared(scene.views.size(), 0);
  for (size_t v = 0; v < scene.views.size(); ++v)
    for (const Seed& s : ctx.seeds)
      shared[v] += geometry.views[v].Find(s.id).has_value();
  std::vector<int> selected;
  const bool explicit_sources = !options.sources.empty() || doc.sources.has_value();
  if (explicit_sources) {
    selected = !options.sources.empty() ? options.sources : *doc.sources;
    std::set<int> uniq;
    for (int v : selected) {
      if (v < 0 || v >= static_cast<int>(scene.views.size()))
        throw InputError("sources: view " + std::to_string(v) +
                             " does not exist (the scene has views 0.." +
                             std::to_string(scene.views.size() - 1) + ")",
                         "sources");
      if (!uniq.insert(v).second)
        throw InputError("sources: view " + std::to_string(v) + " named twice", "sources");
      if (std::find(doc.withhold.begin(), doc.withhold.end(), v) != doc.withhold.end())
        throw InputError("sources: view " + std::to_string(v) +
                             " is withheld by the seeds document (\"withhold\"): a source "
                             "cannot be withheld",
                         "sources");
    }
    if (selected.size() < 2)
      throw GeometryError(
          "sources: transfer needs at least 2 source views (points are transferred from pairs), "
          "got " +
              std::to_string(selected.size()),
          "sources");
    for (int v : selected)
      if (shared[v] < need)
        throw GeometryError("sources: source view " + std::to_string(v) + " shares " +
                                std::to_string(shared[v]) +
                                " seeds with the novel view, too few: " + MinSeedsWhy(method),
                            "sources");
  } else {
    std::vector<int> order(scene.views.size());
    for (size_t v = 0; v < order.size(); ++v)
      order[v] = static_cast<int>(v);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return shared[a] > shared[b]; });
    for (int v : order)
      if (shared[v] >= need && static_cast<int>(selected.size()) < options.max_auto_sources &&
          std::find(doc.withhold.begin(), doc.withhold.end(), v) == doc.withhold.end())
        selected.push_back(v);
    if (selected.size() < 2) {
      std::string counts;
      for (size_t v = 0; v < shared.size(); ++v)
        counts += (v ? ", " : "") + std::to_string(v) + ": " + std::to_string(shared[v]);
      throw GeometryError(
          "seeds: fewer than 2 source views share enough seeds with the novel view (seeds per "
          "view: " +
              counts + "); " + MinSeedsWhy(method),
          "seeds");
    }
  }
  std::sort(selected.begin(), selected.end());
  const auto t_select = Clock::now();

  // Output points: every point shared by two selected views.
  Points points;
  {
    std::vector<PointId> ids;
    for (size_t i = 0; i < selected.size(); ++i)
      for (size_t j = i + 1; j < selected.size(); ++j)
        if (const PairGeometry* pg = geometry.FindPair(selected[i], selected[j]))
          for (const auto& pp : pg->points)
            ids.push_back(pp.id);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    points.list.resize(ids.size());
    for (size_t k = 0; k < ids.size(); ++k) {
      points.list[k].id = ids[k];
      points.list[k].seed = ctx.FindSeed(ids[k]) != nullptr;
    }
  }

  // Per-source F from the seeds (paper, epipolar).
  std::map<int, SourceLink> links;
  std::map<int, std::string> link_failure;
  std::vector<std::string> reasons;
  if (method != TransferMethod::kAllSeeds) {
    for (int v : selected) {
      SourceLink link;
      std::vector<PointId> rejected;
      std::string why;
      if (EstimateSourceLink(ctx, v, &link, &rejected, &why)) {
        links[v] = link;
        if (!rejected.empty()) {
          std::string ids;
          for (size_t k = 0; k < rejected.size() && k < 10; ++k)
            ids += (k ? ", " : "") + std::to_string(rejected[k]);
          result.warnings.push_back("source view " + std::to_string(v) + ": " +
                                    std::to_string(rejected.size()) +
                                    " seed(s) off their epipolar lines, excluded: " + ids);
        }
      } else if (explicit_sources) {
        throw GeometryError("sources: " + why, "sources");
      } else {
        link_failure[v] = why;
      }
    }
  }
  const auto t_links = Clock::now();

  // Pairs.
  for (size_t i = 0; i < selected.size(); ++i) {
    for (size_t j = i + 1; j < selected.size(); ++j) {
      const int a = selected[i], b = selected[j];
      const PairGeometry* pg = geometry.FindPair(a, b);
      const std::string name = "views " + std::to_string(a) + "-" + std::to_string(b);
      if (!pg || (!pg->has_fundamental && !pg->degenerate)) {
        reasons.push_back(name + ": share " + std::to_string(pg ? pg->points.size() : 0) +
                          " points, fewer than the 8 needed for their epipolar geometry");
        continue;
      }
      PairLink link;
      std::string why;
      bool ok = false;
      const int index = static_cast<int>(result.pairs.size());
      if (pg->degenerate) {
        ok = RunHomographyPair(ctx, *pg, index, &link, &points, &why);
      } else if (method == TransferMethod::kAllSeeds) {
        ok = RunAllSeedsPair(ctx, *pg, index, &link, &points, &why);
      } else if (!links.count(a) || !links.count(b)) {
        why = name + ": " + link_failure[!links.count(a) ? a : b];
      } else if (method == TransferMethod::kPaper) {
        ok = RunPaperPair(ctx, *pg, index, links[a], links[b], &link, &points, &why);
      } else {
        RunEpipolarPair(ctx, *pg, index, links[a], links[b], &link, &points);
        ok = true;
      }
      if (ok) {
        result.pairs.push_back(std::move(link));
        if (method == TransferMethod::kAllSeeds && !pg->degenerate) {
          for (int side = 0; side < 2; ++side) {
            const int v = side == 0 ? a : b;
            if (links.count(v)) continue;
            SourceLink sl;
            SourceLinkFromCamera(ctx, v, side == 0 ? pg->P_a : pg->P_b, result.pairs.back().P_novel,
                                 shared[v], &sl);
            links[v] = sl;
          }
        }
      } else {
        reasons.push_back(why);
      }
    }
  }
  if (result.pairs.empty()) {
    std::string msg = "seeds: no source pair can be transferred with the " +
                      std::string(TransferMethodName(method)) + " method";
    for (const auto& r : reasons)
      msg += "; " + r;
    throw GeometryError(msg, "seeds");
  }
  for (const auto& r : reasons)
    result.warnings.push_back(r);
  std::set<int> used;
  for (const auto& p : result.pairs) {
    used.insert(p.view_a);
    used.insert(p.view_b);
  }
  if (explicit_sources)
    for (int v : selected)
      if (!used.count(v))
        throw GeometryError("sources: source view " + std::to_string(v) +
                                " is in no usable pair: " +
                                (reasons.empty() ? std::string("too few seeds") : reasons.front()),
                            "sources");
  result.views.assign(used.begin(), used.end());
  for (int v : result.views) {
    if (links.count(v))
      result.sources.push_back(links[v]);
    else {
      // Degenerate pairs only: no epipolar geometry with the novel view; its seeds' homography.
      SourceLink sl;
      sl.view = v;
      sl.shared_seeds = shared[v];
      for (const PairLink& p : result.pairs) {
        if (p.model != "homography") continue;
        if (p.view_a == v && p.homography_fitted[0]) sl.H_novel_from_src = p.H_novel_from_a;
        if (p.view_b == v && p.homography_fitted[1]) sl.H_novel_from_src = p.H_novel_from_b;
        if (sl.H_novel_from_src) break;
      }
      result.sources.push_back(sl);
    }
  }
  const auto t_transfer = Clock::now();

  // Fusion, restricted to points seen in >= 2 used views.
  for (auto& tp : points.list) {
    int seen = 0;
    for (int v : result.views)
      seen += geometry.views[v].Find(tp.id).has_value();
    if (seen < 2) continue;
    FusePoint(&tp, options.outlier_sigmas);
    if (!tp.valid) {
      // The reason, from the used pairs that share the point.
      char buf[200];
      for (const PairLink& l : result.pairs) {
        const PairGeometry* pg = geometry.FindPair(l.view_a, l.view_b);
        const auto j = pg ? pg->Find(tp.id) : std::nullopt;
        if (!j) continue;
        if (!pg->points[*j].inlier) {
          std::snprintf(buf, sizeof(buf),
                        "outlier of views %d-%d: %.3g px from its epipolar lines (Sampson), "
                        "beyond %.3g px (%g x the pair's noise)",
                        l.view_a, l.view_b, pg->points[*j].sampson_px, pg->outlier_threshold_px,
                        options.outlier_sigmas);
        } else {
          std::snprintf(buf, sizeof(buf),
                        "views %d-%d could not place it (degenerate ray or rejected estimate)",
                        l.view_a, l.view_b);
        }
        tp.reason += (tp.reason.empty() ? "" : "; ") + std::string(buf);
      }
      if (tp.reason.empty()) tp.reason = "no used pair of views shares it";
    }
    result.points.push_back(std::move(tp));
  }
  const auto t_fusion = Clock::now();
  result.timing_ms = {{"select", Ms(t0, t_select)},
                      {"novel_geometry", Ms(t_select, t_links)},
                      {"transfer", Ms(t_links, t_transfer)},
                      {"fusion", Ms(t_transfer, t_fusion)},
                      {"total", Ms(t0, t_fusion)}};
  return result;
}

std::optional<TransferredPoint> TransferCorrespondence(const TransferResult& result,
                                                       const SceneGeometry& geometry, int src,
                                                       const Eigen::Vector2d& x_src, int other,
                                                       const Eigen::Vector2d& x_other) {
  const PairGeometry* pg = geometry.FindPair(src, other);
  if (!pg) return std::nullopt;
  const int pair_index = LinkIndex(result, *pg);
  if (pair_index < 0) return std::nullopt;
  const PairLink* link = &result.pairs[size_t(pair_index)];
  const bool src_is_a = src == pg->view_a;
  const Eigen::Vector2d x_a = src_is_a ? x_src : x_other;
  const Eigen::Vector2d x_b = src_is_a ? x_other : x_src;
  TransferredPoint tp;
  Candidate c;
  c.pair = pair_index;
  c.direction = src_is_a ? 0 : 1;
  if (link->model == "reconstruction") {
    BundleProblem prob;
    prob.cameras = {pg->P_a, pg->P_b};
    prob.camera_fixed = {1, 1};
    prob.points = {TriangulateInPair(geometry, *pg, x_a, x_b)};
    prob.observations = {{0, 0, x_a}, {1, 0, x_b}};
    BundleOptions bo;
    bo.compute_covariance = true;
    const BundleResult br = SolveBundle(prob, bo);
    Eigen::Vector4d X = prob.points[0];
    if ((pg->P_a * X).z() < 0) X = -X;
    const ProjectionJacobian J =
        ProjectWithJacobian(link->P_novel, X, Eigen::Vector2d::Zero(), 1.0);
    if (!J.valid) return std::nullopt;
    const double s2 = pg->sigma_px * pg->sigma_px;
    const Eigen::Matrix2d cov = J.d_camera * link->P_novel_covariance * J.d_camera.transpose() +
                                s2 * J.d_point * br.point_covariance[0] * J.d_point.transpose();
    c.x = J.residual;
    c.sigma = std::sqrt(std::max(cov.trace() / 2.0, 1e-24));
  } else if (link->model == "paper-basis") {
    const SourceLink* la = result.Source(pg->view_a);
    const SourceLink* lb = result.Source(pg->view_b);
    if (!la || !lb || link->bases.empty()) return std::nullopt;
    const auto y = PaperTransferOne(geometry, *pg, *la, *lb, result.T_novel, link->bases[0],
                                    c.direction, x_a, x_b);
    const auto x = y ? Dehomogenize(*y) : std::nullopt;
    if (!x) return std::nullopt;
    c.x = *x;
    c.sigma = link->bases[0].sigma_px[c.direction];
  } else if (link->model == "epipolar") {
    const SourceLink* la = result.Source(pg->view_a);
    const SourceLink* lb = result.Source(pg->view_b);
    if (!la || !lb) return std::nullopt;
    const Eigen::Vector3d l1 = la->F_novel_from_src * Homogeneous(x_a);
    const Eigen::Vector3d l2 = lb->F_novel_from_src * Homogeneous(x_b);
    const auto x = Dehomogenize(l1.cross(l2));
    if (!x) return std::nullopt;
    const double sine =
        std::abs(Det2(l1.head<2>(), l2.head<2>())) / (l1.head<2>().norm() * l2.head<2>().norm());
    c.x = *x;
    c.sigma = link->rms_px / std::max(sine, 1e-12);
  } else {
    const Eigen::Matrix3d& H = src_is_a ? link->H_novel_from_a : link->H_novel_from_b;
    const auto x = Dehomogenize(H * Homogeneous(x_src));
    if (!x) return std::nullopt;
    c.x = *x;
    c.sigma = std::max(link->rms_px, 1e-12);
  }
  tp.candidates.push_back(c);
  FusePoint(&tp, 1e9);
  if (!tp.valid) return std::nullopt;
  return tp;
}

std::vector<Eigen::Vector4d> TriangulateOnPlane(const SceneGeometry& geometry, int src, int other,
                                                const Eigen::Matrix3d& other_from_src,
                                                const std::vector<Eigen::Vector2d>& x_src) {
  std::vector<Eigen::Vector4d> out(x_src.size(), Eigen::Vector4d::Zero());
  const PairGeometry* pg = geometry.FindPair(src, other);
  if (pg == nullptr || !pg->HasReconstruction()) return out;
  const bool src_is_a = src == pg->view_a;
  for (size_t i = 0; i < x_src.size(); ++i) {
    const Eigen::Vector3d y = other_from_src * Homogeneous(x_src[i]);
    if (!(std::abs(y.z()) > 0)) continue;
    const Eigen::Vector2d x_other = y.hnormalized();
    const Eigen::Vector2d& x_a = src_is_a ? x_src[i] : x_other;
    const Eigen::Vector2d& x_b = src_is_a ? x_other : x_src[i];
    const Eigen::Vector4d X = TriangulateInPair(geometry, *pg, x_a, x_b);
    if (X.allFinite()) out[i] = X;
  }
  return out;
}

std::vector<std::optional<Eigen::Vector2d>> TransferOnPlane(const TransferResult& result,
                                                            const SceneGeometry& geometry, int src,
                                                            int other,
                                                            const std::vector<Eigen::Vector4d>& X) {
  std::vector<std::optional<Eigen::Vector2d>> out(X.size());
  const PairGeometry* pg = geometry.FindPair(src, other);
  const int pair_index = pg ? LinkIndex(result, *pg) : -1;
  if (pair_index < 0 || result.pairs[size_t(pair_index)].model != "reconstruction") return out;
  const PairLink& link = result.pairs[size_t(pair_index)];
  for (size_t i = 0; i < X.size(); ++i) {
    if (X[i].isZero()) continue;
    const Eigen::Vector3d p = link.P_novel * X[i];
    if (!(std::abs(p.z()) > 0) || !p.allFinite()) continue;
    out[i] = p.hnormalized();
  }
  return out;
}

}  // namespace sv
