#include "core/pipeline/novel_view.h"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_map>
#include <unordered_set>

#include "core/geometry/projective.h"
#include "core/mesh/oriented_epipole.h"
#include "core/transfer/report.h"
#include "core/util/error.h"
#include "core/util/timing.h"

namespace sv {
namespace {

// Helper views per mesh at most (HelperPoints): those that share the most points with it.
constexpr int kMaxHelperViews = 4;
// Views whose alignment images the mesh cache keeps (SourceMeshCache::align_).
constexpr int kAlignmentImageViews = 8;

// The used source that shares the most points with `view` and has F with it: the partner for
// T-junction recovery (the paper's two-view setting), or -1.
int TJunctionPartner(const SceneGeometry& geometry, const TransferResult& r, int view) {
  int best = -1;
  size_t best_shared = 0;
  for (int w : r.views) {
    if (w == view) continue;
    const PairGeometry* p = geometry.FindPair(view, w);
    if (p == nullptr || !p->has_fundamental || p->degenerate) continue;
    bool in_use = false;
    for (const PairLink& l : r.pairs)
      in_use = in_use || (std::min(l.view_a, l.view_b) == std::min(view, w) &&
                          std::max(l.view_a, l.view_b) == std::max(view, w));
    if (!in_use) continue;
    if (p->points.size() > best_shared) {
      best_shared = p->points.size();
      best = w;
    }
  }
  return best;
}

// The request's projective frame for depth between sources (plan_builder.h, DepthCameras): the
// reconstruction of the used pair with the most seeds (its two cameras and oriented points), the
// other used sources resected into it from the points they share with it, and the novel camera
// fitted there (the all-seeds transfer's, else resected from the seeds). Only the used views take
// part. Empty when no used pair has a reconstruction (homography-only scenes).
struct DepthFrame {
  std::map<int, Matrix34d> P_src;  // By source view, pixels.
  Matrix34d P_novel = Matrix34d::Zero();
  Eigen::Vector4d C_novel = Eigen::Vector4d::Zero();  // Not yet oriented (see OrientCentre).
  bool ok = false;
};

// Resection of pixel camera P (x ~ P X) from >= 6 points, in `T`-normalized image coordinates,
// signed so that most points have (P X)_3 > 0.
std::optional<Matrix34d> ResectOriented(const std::vector<Eigen::Vector4d>& X,
                                        const std::vector<Eigen::Vector2d>& x,
                                        const Eigen::Matrix3d& T) {
  if (X.size() < size_t(kMinSeedsResection)) return std::nullopt;
  std::vector<Eigen::Vector2d> xn(x.size());
  for (size_t i = 0; i < x.size(); ++i)
    xn[i] = (T * x[i].homogeneous()).hnormalized();
  const auto Pn = ResectDlt(X, xn);
  if (!Pn) return std::nullopt;
  Matrix34d P = T.inverse() * *Pn;
  int positive = 0;
  for (const auto& Xi : X)
    positive += (P * Xi).z() > 0;
  if (2 * positive < int(X.size())) P = -P;
  return P;
}

DepthFrame BuildDepthFrame(const Scene& scene, const SceneGeometry& geometry,
                           const TransferResult& r, const SeedsDocument& doc) {
  DepthFrame f;
  const PairLink* best = nullptr;
  for (const PairLink& l : r.pairs) {
    const PairGeometry* g = geometry.FindPair(l.view_a, l.view_b);
    if (g == nullptr || !g->HasReconstruction()) continue;
    if (best == nullptr || l.seeds > best->seeds) best = &l;
  }
  if (best == nullptr) return f;
  const PairGeometry& g = *geometry.FindPair(best->view_a, best->view_b);
  f.P_src[g.view_a] = g.P_a;
  f.P_src[g.view_b] = g.P_b;
  // The novel camera in this frame, signed so that the seeds are in front of it.
  std::vector<Eigen::Vector4d> Xs;
  std::vector<Eigen::Vector2d> xs;
  for (const Seed& seed : doc.seeds)
    if (const auto j = g.Find(seed.id); j && g.points[*j].inlier) {
      Xs.push_back(g.X[*j]);
      xs.emplace_back(seed.x, seed.y);
    }
  if (!best->P_novel.isZero()) {
    f.P_novel = best->P_novel;
    int positive = 0;
    for (const auto& X : Xs)
      positive += (f.P_novel * X).z() > 0;
    if (2 * positive < int(Xs.size())) f.P_novel = -f.P_novel;
  } else {
    const auto P = ResectOriented(Xs, xs, r.T_novel);
    if (!P) return f;
    f.P_novel = *P;
  }
  f.C_novel = CameraCentre(f.P_novel);
  // Other used sources: resected from the frame's points they see.
  for (int v : r.views) {
    if (f.P_src.count(v)) continue;
    std::vector<Eigen::Vector4d> X;
    std::vector<Eigen::Vector2d> x;
    const SceneView& sv = scene.views[size_t(v)];
    for (size_t j = 0; j < g.points.size(); ++j) {
      if (!g.points[j].inlier) continue;
      const auto i = geometry.views[size_t(v)].Find(g.points[j].id);
      if (!i) continue;
      X.push_back(g.X[j]);
      x.emplace_back(sv.points[size_t(*i)].x, sv.points[size_t(*i)].y);
    }
    if (const auto P = ResectOriented(X, x, geometry.views[size_t(v)].T)) f.P_src[v] = *P;
  }
  f.ok = f.C_novel.allFinite() && f.C_novel.squaredNorm() > 0;
  return f;
}

// Points `view` shows that no other used view does, but a helper does: a view of the scene that
// the request neither draws from nor withholds (SourceMeshCache::Get). Such a point (a door's
// corner behind a box in the partner, seen from further round) has a position in the partner
// after all: the helpers are resected into the reconstruction of (view, partner) from the points
// the three share, the point is triangulated from `view` and the helpers that show it, and
// projected into the partner, where it becomes a virtual correspondence like a decal's
// (decal_points.h). Refused: a helper whose resection does not fit its points within
// max(1.5 px, 4 sigma); a point whose triangulation does not (an outlier, a mismatch), that lies
// behind a camera, or whose partner position moves more than kMaxGain px per px of its helper
// position along the epipolar line (a helper too close to `view` for the depth).
std::vector<mesh::DecalPoint> HelperPoints(const Scene& scene, const SceneGeometry& geometry,
                                           int view, int partner, const std::vector<int>& helpers,
                                           const std::vector<PointId>& one_view) {
  constexpr double kMaxGain = 3.0;
  constexpr int kMinShared = 8;
  std::vector<mesh::DecalPoint> out;
  const PairGeometry* pair = geometry.FindPair(view, partner);
  if (pair == nullptr || !pair->HasReconstruction() || helpers.empty() || one_view.empty())
    return out;
  const bool a = pair->view_a == view;
  const Matrix34d& P_v = a ? pair->P_a : pair->P_b;
  const Matrix34d& P_p = a ? pair->P_b : pair->P_a;
  const double tol = std::max(1.5, 4.0 * pair->sigma_px);
  const auto obs = [&](int v, PointId id) -> std::optional<Eigen::Vector2d> {
    const auto i = geometry.views[size_t(v)].Find(id);
    if (!i) return std::nullopt;
    const ViewPoint& p = scene.views[size_t(v)].points[size_t(*i)];
    return Eigen::Vector2d(p.x, p.y);
  };
  const auto reprojection = [](const Matrix34d& P, const Eigen::Vector4d& X,
                               const Eigen::Vector2d& x) {
    const Eigen::Vector3d y = P * X;
    return y.z() > 0 ? (y.hnormalized() - x).norm() : std::numeric_limits<double>::infinity();
  };
  // Each helper resected from the pair's inliers it shows; dropped when it does not fit them.
  std::map<int, Matrix34d> P_helper;
  for (const int w : helpers) {
    std::vector<Eigen::Vector4d> X;
    std::vector<Eigen::Vector2d> x;
    for (size_t j = 0; j < pair->points.size(); ++j)
      if (pair->points[j].inlier)
        if (const auto xw = obs(w, pair->points[j].id)) {
          X.push_back(pair->X[j]);
          x.push_back(*xw);
        }
    if (int(X.size()) < kMinShared) continue;
    const auto P = ResectOriented(X, x, geometry.views[size_t(w)].T);
    if (!P) continue;
    double sum = 0.0;
    for (size_t i = 0; i < X.size(); ++i)
      sum += std::pow(std::min(reprojection(*P, X[i], x[i]), 1e3), 2);
    if (std::sqrt(sum / double(X.size())) <= tol) P_helper[w] = *P;
  }
  // Epipolar geometry of `view` against each helper, for the sensitivity test below.
  std::map<int, Eigen::Matrix3d> F_helper;
  for (const auto& [w, P] : P_helper)
    F_helper[w] = FundamentalFromCameras(P_v, P);
  if (P_helper.empty()) return out;
  const Eigen::Matrix3d& T_v = geometry.views[size_t(view)].T;
  for (const PointId id : one_view) {
    const auto x_v = obs(view, id);
    if (!x_v) continue;
    std::vector<Matrix34d> cams = {T_v * P_v};
    std::vector<Eigen::Vector2d> xs = {(T_v * x_v->homogeneous()).hnormalized()};
    std::vector<std::pair<int, Eigen::Vector2d>> seen;  // Helper, pixel position.
    for (const auto& [w, P] : P_helper)
      if (const auto x_w = obs(w, id)) {
        const Eigen::Matrix3d& T_w = geometry.views[size_t(w)].T;
        cams.push_back(T_w * P);
        xs.push_back((T_w * x_w->homogeneous()).hnormalized());
        seen.emplace_back(w, *x_w);
      }
    if (seen.empty()) continue;
    const auto triangulate = [&](const std::vector<Eigen::Vector2d>& x) {
      Eigen::Vector4d X = TriangulateLinear(cams, x);
      if ((P_v * X).z() < 0) X = -X;
      return X;
    };
    const Eigen::Vector4d X = triangulate(xs);
    bool fits = reprojection(P_v, X, *x_v) <= tol;
    for (const auto& [w, x_w] : seen)
      fits = fits && reprojection(P_helper[w], X, x_w) <= tol;
    const Eigen::Vector3d y = P_p * X;
    if (!fits || !(y.z() > 0) || !y.allFinite()) continue;
    const Eigen::Vector2d x_p = y.hnormalized();
    // Sensitivity: the first helper's position moved 1 px along its epipolar line of x_v.
    const auto& [w0, x_w0] = seen.front();
    const Eigen::Vector3d l = F_helper.at(w0) * x_v->homogeneous();
    const Eigen::Vector2d dir = Eigen::Vector2d(l.y(), -l.x()).normalized();
    std::vector<Eigen::Vector2d> moved = xs;
    const Eigen::Matrix3d& T_w0 = geometry.views[size_t(w0)].T;
    moved[1] = (T_w0 * (x_w0 + dir).homogeneous()).hnormalized();
    const Eigen::Vector3d y_moved = P_p * triangulate(moved);
    if (!(y_moved.z() > 0) || (y_moved.hnormalized() - x_p).norm() > kMaxGain) continue;
    out.push_back({id, -1, x_p});
  }
  return out;
}

}  // namespace

std::size_t SourceMesh::Bytes() const {
  std::size_t bytes = sizeof(SourceMesh) + tess.vertices.size() * sizeof(mesh::TessVertex) +
                      tess.triangles.size() * sizeof(mesh::TessTriangle) +
                      (tess.vertex_triangles.size() + tess.vertex_triangle_begin.size() +
                       2 * tess.vertex_neighbours.size() + tess.vertex_neighbour_begin.size()) *
                          sizeof(int) +
                      tess.vertex_of_point.size() * 32 +
                      graph.pairs.size() * sizeof(mesh::AdjacentPair);
  for (const auto& [w, tj] : tjunctions)
    bytes += tj.size() * sizeof(mesh::TJunction);
  bytes += virtual_matches.size() * sizeof(VirtualMatch);
  for (const auto& X : group_plane_X)
    bytes += X.size() * sizeof(Eigen::Vector4d);
  return bytes;
}

std::shared_ptr<const SourceMesh> SourceMeshCache::Get(const Scene& scene,
                                                       const SceneGeometry& geometry, int view,
                                                       std::vector<int> views,
                                                       const std::vector<int>& withheld) const {
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  if (view < 0 || view >= int(scene.views.size()) ||
      !std::binary_search(views.begin(), views.end(), view))
    throw std::logic_error("SourceMeshCache::Get: view not among the used views");
  // Built under the lock: a mesh takes milliseconds, and a second worker asking for the same one
  // would only build it twice.
  std::lock_guard<std::mutex> lock(mutex_);
  // Helpers: the views neither used nor withheld (HelperPoints), at most kMaxHelperViews, those
  // that share the most points with `view` first (counted once per pair of views: this runs for
  // every source of every request).
  std::vector<int> helpers;
  if (options_.helper_views && !options_.keep_all_points) {
    const size_t n = scene.views.size();
    if (shared_.size() != n * n) shared_.assign(n * n, -1);
    std::vector<std::pair<int, int>> shared;
    for (int w = 0; w < int(n); ++w) {
      if (std::binary_search(views.begin(), views.end(), w) ||
          std::find(withheld.begin(), withheld.end(), w) != withheld.end())
        continue;
      int& count = shared_[size_t(view) * n + size_t(w)];
      if (count < 0) {
        count = 0;
        for (const ViewPoint& p : scene.views[size_t(view)].points)
          count += geometry.views[size_t(w)].Find(p.id).has_value();
      }
      if (count > 0) shared.emplace_back(count, w);
    }
    std::sort(shared.begin(), shared.end(), std::greater<>());
    for (size_t i = 0; i < shared.size() && i < size_t(kMaxHelperViews); ++i)
      helpers.push_back(shared[i].second);
    std::sort(helpers.begin(), helpers.end());
  }
  const Key key{view, views, helpers};
  if (auto it = cache_.find(key); it != cache_.end()) return it->second;
  const auto t0 = SteadyClock::now();
  auto m = std::make_shared<SourceMesh>();
  m->view = view;
  m->views = views;
  const SceneView& full = scene.views[size_t(view)];
  // Keep the points another used view shares (transferable) and those of excluded regions; with
  // keep_all_points every point (the others are placed by a neighbouring plane,
  // photo_consistency.h, and keep their edges in the triangulation: an occluder's outline through a
  // T-junction only this view shows).
  std::unordered_set<PointId> keep;
  for (const ViewPoint& p : full.points)
    for (int w : views)
      if (options_.keep_all_points || (w != view && geometry.views[size_t(w)].Find(p.id))) {
        keep.insert(p.id);
        break;
      }
  if (auto it = full.extra.find("excluded_regions"); it != full.extra.end() && it->is_array())
    for (const auto& region : *it)
      if (region.is_array())
        for (const auto& id : region)
          if (id.is_number_integer()) keep.insert(id.get<PointId>());
  // Grey images once per scene, shared by every mesh of the cache.
  const bool photo = options_.photo_consistency && !full.pixels.empty();
  if (photo && grey_.empty()) {
    grey_.resize(scene.views.size());
    for (size_t v = 0; v < scene.views.size(); ++v) {
      const cv::Mat& px = scene.views[v].pixels;
      if (px.empty() || px.channels() == 1) {
        grey_[v] = px;
      } else {
        cv::cvtColor(px, grey_[v], px.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
      }
    }
  }
  const auto grey = [&](int v) { return grey_[size_t(v)]; };
  // The mesh of `points`; `decals` (points only this view shows, mesh/decal_points.h)
  // get their virtual position in the groups' partner.
  std::vector<mesh::ConsistencyPartner> partners;
  // A view's smoothed image and gradients for group alignment, from the bounded cache.
  const auto alignment_image = [&](int v) {
    const auto it =
        std::find_if(align_.begin(), align_.end(), [v](const auto& e) { return e.first == v; });
    std::shared_ptr<const mesh::AlignmentImage> image;
    if (it != align_.end()) {
      image = it->second;
      align_.erase(it);
    } else {
      image = std::make_shared<const mesh::AlignmentImage>(
          mesh::MakeAlignmentImage(grey(v), options_.alignment.blur_sigma_px));
      if (align_.size() >= size_t(kAlignmentImageViews)) align_.erase(align_.begin());
    }
    align_.emplace_back(v, image);
    return image;
  };
  const auto align = [&]() {
    if (!options_.align_groups || m->groups.partner < 0 || m->groups.vertices.empty()) return;
    // Images of this view and of the groups' partner only.
    const auto own = alignment_image(view);
    const auto other = alignment_image(partners[size_t(m->groups.partner)].view);
    std::vector<mesh::AlignmentImage> partner_images(partners.size());
    partner_images[size_t(m->groups.partner)] = *other;
    mesh::AlignPlanarGroups(m->tess, *own, partners, partner_images, &m->groups,
                            options_.alignment);
    m->group_plane_X.assign(m->groups.w_from_v.size(), {});
    for (size_t g = 0; g < m->groups.w_from_v.size(); ++g)
      if (m->groups.w_from_v[g])
        m->group_plane_X[g] = TriangulateOnPlane(geometry, view, m->groups.partner_view,
                                                 *m->groups.w_from_v[g], m->groups.plane_points[g]);
  };
  const auto build = [&](const std::unordered_set<PointId>& points,
                         const std::vector<mesh::DecalPoint>& decals, int decal_view) {
    SceneView filtered;
    filtered.image = full.image;
    filtered.width = full.width;
    filtered.height = full.height;
    filtered.extra = full.extra;
    for (const ViewPoint& p : full.points)
      if (points.count(p.id)) filtered.points.push_back(p);
    for (const ViewEdge& e : full.edges)
      if (points.count(e.a) && points.count(e.b)) filtered.edges.push_back(e);
    m->tess = mesh::TessellateView(filtered, view, options_.tessellation);
    m->graph = mesh::BuildOrderGraph(m->tess);
    m->tjunctions.clear();
    for (int w : views) {
      if (w == view) continue;
      const auto F_w_from_v = geometry.Fundamental(view, w);
      if (!F_w_from_v) continue;
      m->tjunctions[w] =
          mesh::DetectTJunctions(m->tess, scene.views[size_t(w)], *F_w_from_v, options_.tjunction);
    }
    m->virtual_matches.clear();
    for (const mesh::DecalPoint& d : decals)
      if (const auto it = m->tess.vertex_of_point.find(d.id); it != m->tess.vertex_of_point.end())
        m->virtual_matches.push_back({it->second, decal_view, d.x_in_partner});
    if (!photo) {
      m->consistency.weight.assign(m->tess.triangles.size(), 1.0f);
      return;
    }
    partners.clear();
    for (int w : views) {
      if (w == view || scene.views[size_t(w)].pixels.empty()) continue;
      const auto F_w_from_v = geometry.Fundamental(view, w);
      if (!F_w_from_v) continue;
      mesh::ConsistencyPartner p;
      p.view = w;
      p.grey = grey(w);
      if (const PairGeometry* g = geometry.FindPair(view, w)) p.sigma_px = g->sigma_px;
      p.F_w_from_v = *F_w_from_v;
      p.x_in_w.resize(m->tess.vertices.size());
      const SceneView& sw = scene.views[size_t(w)];
      const PairGeometry* pair = geometry.FindPair(view, w);
      for (size_t i = 0; i < m->tess.vertices.size(); ++i) {
        const auto& tv = m->tess.vertices[i];
        if (!tv.is_scene_point) continue;
        // Only the image of the same scene point: the pair's inliers (a T-junction's peer is not).
        const auto j = pair ? pair->Find(tv.id) : std::nullopt;
        if (!j || !pair->points[*j].inlier) continue;
        if (const auto k = geometry.views[size_t(w)].Find(tv.id))
          p.x_in_w[i] = Eigen::Vector2d(sw.points[size_t(*k)].x, sw.points[size_t(*k)].y);
      }
      if (w == decal_view)
        for (const SourceMesh::VirtualMatch& vm : m->virtual_matches)
          p.x_in_w[size_t(vm.vertex)] = vm.x_in_other;
      partners.push_back(std::move(p));
    }
    m->consistency =
        mesh::ScoreTriangleConsistency(m->tess, grey(view), partners, options_.consistency);
    m->groups = {};
    if (!options_.planar_groups) return;
    m->groups = mesh::FindPlanarGroups(m->tess, partners, m->consistency, options_.groups);
  };
  // Points no other used view shows: placed in the partner by the helper views that show them
  // (HelperPoints), else by the planar group their edges end on (decals). The partner of a pair is
  // known before the mesh, so the helpers' points go into its first build; for more views it is
  // the planar groups' choice, and the mesh is rebuilt with what was placed.
  std::vector<PointId> one_view;
  for (const ViewPoint& p : full.points)
    if (!keep.count(p.id)) one_view.push_back(p.id);
  std::vector<mesh::DecalPoint> placed;
  const auto place_by_helpers = [&](int partner_view) {
    placed = HelperPoints(scene, geometry, view, partner_view, helpers, one_view);
    if (placed.empty()) return;
    m->helpers = helpers;
    std::unordered_set<PointId> by_helpers;
    for (const mesh::DecalPoint& d : placed)
      by_helpers.insert(d.id);
    std::erase_if(one_view, [&](PointId id) { return by_helpers.count(id) > 0; });
  };
  const auto with_placed = [&] {
    std::unordered_set<PointId> more = keep;
    for (const mesh::DecalPoint& d : placed)
      more.insert(d.id);
    return more;
  };
  int partner_view = -1;
  if (!options_.keep_all_points && views.size() == 2) {
    const int other = views[0] == view ? views[1] : views[0];
    const PairGeometry* pair = geometry.FindPair(view, other);
    if (pair != nullptr && pair->HasReconstruction()) {
      partner_view = other;
      place_by_helpers(partner_view);
    }
  }
  build(with_placed(), placed, placed.empty() ? -1 : partner_view);
  if (!options_.keep_all_points) {
    const size_t built_with = placed.size();
    if (partner_view < 0) {
      // The groups' partner, else the used view with the pair reconstruction of most points.
      if (m->groups.partner >= 0) {
        partner_view = partners[size_t(m->groups.partner)].view;
      } else {
        size_t most = 0;
        for (const int w : views) {
          const PairGeometry* pair = w == view ? nullptr : geometry.FindPair(view, w);
          if (pair != nullptr && pair->HasReconstruction() && pair->points.size() > most) {
            most = pair->points.size();
            partner_view = w;
          }
        }
      }
      if (partner_view >= 0) place_by_helpers(partner_view);
    }
    if (options_.decal_points && m->groups.partner >= 0 &&
        partners[size_t(m->groups.partner)].view == partner_view) {
      const mesh::ConsistencyPartner& part = partners[size_t(m->groups.partner)];
      for (const mesh::DecalPoint& d :
           mesh::FindDecalPoints(full, m->tess, m->groups, part, one_view))
        placed.push_back(d);
    }
    if (placed.size() != built_with) build(with_placed(), placed, partner_view);
  }
  // Aligned once, on the final mesh (the decals are placed by the groups' corners' fits: aligning
  // both meshes tripled the load time of the 5-view house).
  if (photo && options_.planar_groups) align();
  m->build_ms = MsBetween(t0, SteadyClock::now());
  cache_[key] = m;
  return m;
}

std::size_t SourceMeshCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cache_.size();
}

std::size_t SourceMeshCache::Bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t bytes = 0;
  for (const auto& [k, m] : cache_)
    bytes += m->Bytes();
  for (const auto& [v, a] : align_)
    bytes += (a->grey.total() + a->dx.total() + a->dy.total()) * sizeof(float);
  for (const cv::Mat& g : grey_)  // Views with one channel share their pixels instead.
    if (!g.empty() && g.u && g.u->refcount == 1) bytes += g.total() * g.elemSize();
  return bytes;
}

std::shared_ptr<const SceneSubset> SceneSubsetCache::Get(const Scene& scene,
                                                         std::vector<int> views) const {
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  int with_images = 0;
  for (int v : views) {
    if (v < 0 || v >= int(scene.views.size()))
      throw std::logic_error("SceneSubsetCache::Get: not a view");
    with_images += !scene.views[size_t(v)].pixels.empty();
  }
  if (with_images < 2) return nullptr;
  std::lock_guard<std::mutex> lock(mutex_);
  for (size_t i = 0; i < cache_.size(); ++i)
    if (cache_[i]->views == views) {
      auto hit = cache_[i];
      cache_.erase(cache_.begin() + long(i));
      cache_.push_back(hit);
      return hit;
    }
  const auto t0 = SteadyClock::now();
  auto sub = std::make_shared<SceneSubset>();
  sub->views = views;
  sub->scene = scene;  // cv::Mat images are shared, not copied.
  // Corners a view detected but no track uses (the VGG importer keeps them): candidates too.
  std::vector<std::vector<ViewPoint>> unmatched(scene.views.size());
  for (int v : views)
    if (auto it = scene.views[size_t(v)].extra.find("unmatched_corners");
        it != scene.views[size_t(v)].extra.end() && it->is_array())
      for (const auto& c : *it)
        if (c.is_array() && c.size() == 2 && c[0].is_number() && c[1].is_number())
          unmatched[size_t(v)].push_back({0, c[0].get<double>(), c[1].get<double>()});
  matching::GuidedMatchingOptions mo = options_.matching;
  mo.views = views;
  const matching::DensifyReport report = matching::DensifyScene(&sub->scene, unmatched, mo);
  sub->observations_added = report.observations_added;
  sub->points_added = report.points_added;
  // Lazy: the subset's requests use the pairs among its views only.
  SceneGeometryOptions geometry_options = options_.geometry;
  geometry_options.eager = false;
  sub->geometry = ComputeSceneGeometry(sub->scene, geometry_options);
  sub->meshes = std::make_shared<SourceMeshCache>(options_);
  sub->build_ms = MsBetween(t0, SteadyClock::now());
  cache_.push_back(sub);
  while (cache_.size() > std::max<size_t>(1, options_.max_subsets))
    cache_.erase(cache_.begin());
  return sub;
}

std::size_t SceneSubsetCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cache_.size();
}

std::size_t SceneSubsetCache::Bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t bytes = 0;
  for (const auto& s : cache_) {
    bytes += sizeof(SceneSubset) + (s->meshes ? s->meshes->Bytes() : 0);
    for (const SceneView& v : s->scene.views)
      bytes += sizeof(SceneView) + v.points.size() * sizeof(ViewPoint) +
               v.edges.size() * sizeof(ViewEdge);
    for (const PairGeometry* p : s->geometry.FittedPairs())
      bytes += sizeof(PairGeometry) + p->points.size() * sizeof(PairPoint) +
               p->X.size() * sizeof(Eigen::Vector4d) +
               p->X_covariance.size() * sizeof(Eigen::Matrix4d);
  }
  return bytes;
}

ScenePrecomputation PrecomputeScene(const Scene& scene, const PrecomputeOptions& options) {
  ScenePrecomputation pre;
  const auto t0 = SteadyClock::now();
  pre.geometry = ComputeSceneGeometry(scene, options.geometry);
  const auto t1 = SteadyClock::now();
  pre.meshes = std::make_shared<SourceMeshCache>(options);
  std::vector<int> all(scene.views.size());
  for (size_t v = 0; v < all.size(); ++v)
    all[v] = int(v);
  if (options.all_view_meshes)
    for (int v : all)
      pre.meshes->Get(scene, pre.geometry, v, all);
  pre.geometry_ms = MsBetween(t0, t1);
  pre.mesh_ms = MsBetween(t1, SteadyClock::now());
  // A scene whose tracks are complete (scene field "tracks": "complete", as `synth` writes:
  // every point a view shows is in it) has nothing for guided matching to find.
  const auto tracks = scene.extra.find("tracks");
  const bool complete = tracks != scene.extra.end() && *tracks == "complete";
  if (options.densify && !complete) pre.subsets = std::make_shared<SceneSubsetCache>(options);
  return pre;
}

void PrecomputePairMeshes(const Scene& scene, const ScenePrecomputation& pre) {
  const int n = int(scene.views.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if (pre.geometry.FindPair(a, b) != nullptr)
        for (const int v : {a, b})
          pre.meshes->Get(scene, pre.geometry, v, {a, b});
}

NovelViewPlan PlanNovelView(const Scene& loaded, const ScenePrecomputation& pre,
                            const nlohmann::json& seeds_document, NovelViewOptions options,
                            const std::string& source) {
  if (pre.geometry.views.size() != loaded.views.size() || !pre.meshes)
    throw std::logic_error("PlanNovelView: the precomputation belongs to another scene");
  NovelViewPlan out;
  const auto t0 = SteadyClock::now();
  const SeedsDocument doc = ParseSeedsDocument(seeds_document, source);
  if (doc.method) options.transfer.method = ParseTransferMethod(*doc.method);
  if (doc.sources && options.transfer.sources.empty()) options.transfer.sources = *doc.sources;
  // The scene densified among the views this request uses (named, else the automatic choice on
  // the scene as loaded), when densifying is on.
  const Scene* sc = &loaded;
  const SceneGeometry* geo = &pre.geometry;
  const SourceMeshCache* mesh_cache = pre.meshes.get();
  double densify_ms = -1.0;
  if (pre.subsets && options.densify) {
    std::vector<int> used = options.transfer.sources;
    if (used.empty()) used = Transfer(loaded, pre.geometry, doc, options.transfer).views;
    // Sources that are no views are refused by the transfer below, with its message.
    const bool valid = std::all_of(used.begin(), used.end(),
                                   [&](int v) { return v >= 0 && v < int(loaded.views.size()); });
    const auto td = SteadyClock::now();
    if (valid) out.subset = pre.subsets->Get(loaded, used);
    densify_ms = MsBetween(td, SteadyClock::now());
    if (out.subset) {
      sc = &out.subset->scene;
      geo = &out.subset->geometry;
      mesh_cache = out.subset->meshes.get();
      options.transfer.sources = out.subset->views;
    }
  }
  const Scene& scene = *sc;
  const SceneGeometry& geometry = *geo;
  out.transfer = Transfer(scene, geometry, doc, options.transfer);
  const TransferResult& r = out.transfer;
  out.warnings = r.warnings;
  const auto t1 = SteadyClock::now();

  std::unordered_map<PointId, mesh::NovelVertex> by_id;
  by_id.reserve(r.points.size());
  for (const TransferredPoint& p : r.points)
    if (p.valid) by_id[p.id] = {p.x, true, p.sigma};
  // A seed is a measurement of its point in the novel view, as good as a corner in any source
  // image (noise scale: the pairs' residual sigma); the transfer's estimate of the same point is
  // another. Their inverse-variance mean is the vertex (the same fusion rule as section 5.2).
  double sigma_seed = 0.0;
  int pairs_in_use = 0;
  for (const PairLink& l : r.pairs)
    if (const PairGeometry* g = geometry.FindPair(l.view_a, l.view_b)) {
      sigma_seed += g->sigma_px;
      ++pairs_in_use;
    }
  sigma_seed = std::max(options.transfer.min_sigma_px,
                        pairs_in_use ? sigma_seed / pairs_in_use : options.transfer.min_sigma_px);
  if (options.fuse_seeds)
    for (const Seed& seed : doc.seeds) {
      auto it = by_id.find(seed.id);
      if (it == by_id.end()) continue;
      mesh::NovelVertex& v = it->second;
      const double wt = 1.0 / std::max(1e-12, v.sigma * v.sigma);
      const double ws = 1.0 / (sigma_seed * sigma_seed);
      v.x = (wt * v.x + ws * Eigen::Vector2d(seed.x, seed.y)) / (wt + ws);
      v.sigma = 1.0 / std::sqrt(wt + ws);
    }

  const DepthFrame frame = options.depth ? BuildDepthFrame(scene, geometry, r, doc) : DepthFrame{};
  std::vector<mesh::SourceRequest> requests;
  std::vector<std::shared_ptr<const SourceMesh>> meshes;  // Keeps the requests' pointers alive.
  std::vector<double> parallax;                           // Per request, px (-1: unknown).
  for (const int v : options.draw_sources)
    if (r.Source(v) == nullptr)
      throw InputError("draw source " + std::to_string(v) +
                       " is not one of the views the transfer used " +
                       nlohmann::json(r.views).dump());
  for (const SourceLink& link : r.sources) {
    const int v = link.view;
    if (!options.draw_sources.empty() &&
        std::find(options.draw_sources.begin(), options.draw_sources.end(), v) ==
            options.draw_sources.end())
      continue;
    const SceneView& view = scene.views[size_t(v)];
    meshes.push_back(mesh_cache->Get(scene, geometry, v, r.views, doc.withhold));
    const SourceMesh& m = *meshes.back();
    mesh::SourceRequest req;
    req.view = v;
    req.tess = &m.tess;
    req.graph = &m.graph;
    req.consistency = &m.consistency;
    req.groups = &m.groups;
    if (options.align_groups && m.groups.aligned > 0) {
      req.group_plane.reserve(m.group_plane_X.size());
      for (const std::vector<Eigen::Vector4d>& X : m.group_plane_X)
        req.group_plane.push_back(TransferOnPlane(r, geometry, v, m.groups.partner_view, X));
    }
    req.F_novel_from_src = link.F_novel_from_src;
    req.novel = mesh::NovelVerticesById(*req.tess, by_id);
    // Points only this view shows, on a plane of its mesh: their virtual correspondences.
    for (const SourceMesh::VirtualMatch& vm : m.virtual_matches) {
      if (req.novel[size_t(vm.vertex)].valid || r.Source(vm.other_view) == nullptr) continue;
      const auto p =
          TransferCorrespondence(r, geometry, v, req.tess->vertices[size_t(vm.vertex)].x_in_src,
                                 vm.other_view, vm.x_in_other);
      if (p && p->valid) req.novel[size_t(vm.vertex)] = mesh::NovelVertex{p->x, true, p->sigma};
    }
    if (link.H_novel_from_src) {
      // Planar scene or pure rotation: the seeds' homography maps the whole view.
      req.H_novel_from_src = link.H_novel_from_src;
      parallax.push_back(0.0);
      out.epipoles.emplace_back();
      requests.push_back(std::move(req));
      continue;
    }

    // Orientation from the seeds this view shows (observed positions in both images).
    std::vector<Eigen::Vector2d> xs, xn;
    for (const Seed& s : doc.seeds) {
      const auto i = geometry.views[size_t(v)].Find(s.id);
      if (!i) continue;
      xs.emplace_back(view.points[size_t(*i)].x, view.points[size_t(*i)].y);
      xn.emplace_back(s.x, s.y);
    }
    const auto oriented = mesh::OrientEpipoles(link.F_novel_from_src, xs, xn,
                                               {view.width, view.height}, {doc.width, doc.height});
    if (!oriented) {
      out.warnings.push_back("view " + std::to_string(v) +
                             ": the epipoles could not be oriented (degenerate F between the "
                             "novel view and this view); its triangles are not drawn");
      continue;
    }
    req.epipoles = *oriented;
    // Parallax of this source against the novel view: the RMS residual of the one homography
    // that best maps its seeds onto theirs. A source nearer the novel viewpoint has less of it
    // (for a pure rotation, none), and fewer visibility changes and view-dependent effects.
    if (xs.size() >= 4) {
      std::vector<cv::Point2d> a, b;
      for (size_t i = 0; i < xs.size(); ++i) {
        a.emplace_back(xs[i].x(), xs[i].y());
        b.emplace_back(xn[i].x(), xn[i].y());
      }
      const cv::Mat H = cv::findHomography(a, b, 0);
      if (!H.empty()) {
        double sum = 0;
        for (size_t i = 0; i < a.size(); ++i) {
          const cv::Mat p = H * (cv::Mat_<double>(3, 1) << a[i].x, a[i].y, 1.0);
          const double w = p.at<double>(2);
          sum +=
              std::pow(p.at<double>(0) / w - b[i].x, 2) + std::pow(p.at<double>(1) / w - b[i].y, 2);
        }
        parallax.push_back(std::sqrt(sum / double(a.size())));
      } else {
        parallax.push_back(-1.0);
      }
    } else {
      parallax.push_back(-1.0);
    }
    if (oriented->support < 0.9)
      out.warnings.push_back(
          "view " + std::to_string(v) + ": only " +
          std::to_string(int(100 * oriented->support + 0.5)) +
          "% of the seeds are in front of both cameras under the chosen epipole orientation; the "
          "painter's order may be reversed");

    if (options.tjunctions) {
      const int w = TJunctionPartner(geometry, r, v);
      const auto it = w < 0 ? m.tjunctions.end() : m.tjunctions.find(w);
      if (it != m.tjunctions.end() && !it->second.empty()) {
        const mesh::TransferFn transfer =
            [&, v, w](const Eigen::Vector2d& x_s,
                      const Eigen::Vector2d& x_o) -> std::optional<mesh::NovelVertex> {
          const auto p = TransferCorrespondence(r, geometry, v, x_s, w, x_o);
          if (!p || !p->valid) return std::nullopt;
          return mesh::NovelVertex{p->x, true, p->sigma};
        };
        req.tjunctions = int(it->second.size());
        req.overrides = mesh::TJunctionOverrides(*req.tess, it->second, req.novel,
                                                 link.F_novel_from_src, transfer);
      }
    }
    if (frame.ok)
      if (auto it = frame.P_src.find(v); it != frame.P_src.end()) {
        mesh::DepthCameras d;
        d.P_src = it->second;
        d.P_novel = frame.P_novel;
        d.C_novel = frame.C_novel;
        req.depth = d;
      }
    out.epipoles.push_back(req.epipoles);
    requests.push_back(std::move(req));
  }
  // Orient the novel centre by the best-supported oriented epipole of a source in the frame (the
  // image of the centre in that source, with the sign that says in front or behind).
  {
    const mesh::SourceRequest* ref = nullptr;
    for (const auto& q : requests)
      if (q.depth && (ref == nullptr || q.epipoles.support > ref->epipoles.support)) ref = &q;
    if (ref != nullptr) {
      const Eigen::Vector3d e = ref->depth->P_src * ref->depth->C_novel;
      const double sign = e.dot(ref->epipoles.novel_centre_in_src) < 0 ? -1.0 : 1.0;
      for (auto& q : requests)
        if (q.depth) q.depth->C_novel *= sign;
    }
  }
  // Source prior: quality scales with (least parallax + e) / (this source's parallax + e), so the
  // nearest source wins ties and a farther one still wins where its triangles are consistent and
  // the nearer one's are not (photo_consistency.h); e (3 noise sigmas, at least 1 px) keeps
  // sources equal when every parallax is at the noise level (a planar scene, a pure rotation).
  if (options.source_prior) {
    double least = -1.0;
    for (double p : parallax)
      if (p >= 0 && (least < 0 || p < least)) least = p;
    const double e = std::max(1.0, 3.0 * sigma_seed);
    for (size_t k = 0; k < requests.size(); ++k)
      if (least >= 0 && parallax[k] >= 0)
        requests[k].source_weight = float((least + e) / (parallax[k] + e));
  }
  for (size_t k = 0; k < requests.size(); ++k)
    out.source_weight.push_back(requests[k].source_weight), out.parallax_px.push_back(parallax[k]);
  out.plan = mesh::BuildRenderPlan(doc.width, doc.height, requests, options.plan);
  const int width = options.width > 0 ? options.width : doc.width;
  const int height = options.height > 0 ? options.height : doc.height;
  if (width != doc.width || height != doc.height) ScalePlan(&out.plan, width, height);
  const auto t2 = SteadyClock::now();
  out.timing_ms = {{"transfer", MsBetween(t0, t1) - std::max(0.0, densify_ms)},
                   {"plan", MsBetween(t1, t2)}};
  if (out.subset) out.timing_ms.push_back({"densify", densify_ms});
  return out;
}

Eigen::Matrix3d ScaledFromOriginal(int width, int height, int new_width, int new_height) {
  const double sx = double(new_width) / width, sy = double(new_height) / height;
  Eigen::Matrix3d S;
  S << sx, 0, 0.5 * sx - 0.5, 0, sy, 0.5 * sy - 0.5, 0, 0, 1;
  return S;
}

void ScalePlan(RenderPlan* plan, int new_width, int new_height) {
  if (new_width <= 0 || new_height <= 0)
    throw InputError("output size " + std::to_string(new_width) + "x" + std::to_string(new_height) +
                     " is not positive");
  const Eigen::Matrix3d S = ScaledFromOriginal(plan->width, plan->height, new_width, new_height);
  const Eigen::Matrix3d old_from_new = S.inverse();
  for (SourcePlan& s : plan->sources) {
    for (PlanTriangle& t : s.triangles) {
      for (auto& d : t.dst)
        d = (S * d.homogeneous()).hnormalized();
      t.src_from_dst = t.src_from_dst * old_from_new;
    }
  }
  plan->width = new_width;
  plan->height = new_height;
}

nlohmann::json TriangleCountsToJson(const TriangleCounts& c) {
  return {{"total", c.total},
          {"drawn", c.drawn},
          {"culled_backfacing", c.culled_backfacing},
          {"tjunctions", c.tjunctions},
          {"order_cycles_broken", c.order_cycles_broken},
          {"degenerate_dropped", c.degenerate_dropped},
          {"replanned", c.replanned},
          {"invalid", c.invalid},
          {"distrusted", c.distrusted}};
}

nlohmann::json NovelViewReport(const NovelViewPlan& plan, const TimingList& timing) {
  nlohmann::json j = TransferReportToJson(plan.transfer);
  j["format"] = "sparseview-render-report";
  j["output"] = {{"width", plan.plan.width}, {"height", plan.plan.height}};
  j["triangles"] = TriangleCountsToJson(plan.plan.counts);
  nlohmann::json per_source = nlohmann::json::array();
  for (size_t k = 0; k < plan.plan.sources.size(); ++k) {
    const SourcePlan& s = plan.plan.sources[k];
    nlohmann::json e = {{"view", s.view}, {"drawn", s.triangles.size()}};
    if (k < plan.epipoles.size()) {
      const auto& o = plan.epipoles[k];
      e["novel_centre_in_src"] = {o.novel_centre_in_src.x(), o.novel_centre_in_src.y(),
                                  o.novel_centre_in_src.z()};
      e["novel_in_front_of_src"] = o.novel_in_front_of_src;
      e["orientation_support"] = o.support;
    }
    if (k < plan.source_weight.size()) {
      e["parallax_px"] = plan.parallax_px[k];
      e["source_weight"] = plan.source_weight[k];
    }
    per_source.push_back(std::move(e));
  }
  j["sources_plan"] = std::move(per_source);
  j["warnings"] = plan.warnings;
  nlohmann::json t = nlohmann::json::object();
  double sum = 0.0;
  bool has_total = false;
  for (const auto& [k, v] : timing) {
    t[k] = v;
    if (k == "total") {
      has_total = true;
    } else {
      sum += v;
    }
  }
  if (!has_total) t["total"] = sum;
  j["timing_ms"] = std::move(t);
  return j;
}

}  // namespace sv
