#include "tests/mesh/mesh_fixture.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

namespace sv::mesh::testing {
namespace {

using synth::PinholeCamera;

std::vector<cv::Point> ToCv(const std::array<Eigen::Vector2d, 3>& x, int shift) {
  std::vector<cv::Point> out;
  for (const auto& p : x)
    out.emplace_back(int(std::lround(p.x() * (1 << shift))),
                     int(std::lround(p.y() * (1 << shift))));
  return out;
}

}  // namespace

std::vector<int> AddTJunctions(synth::SynthScene* synth, Scene* scene) {
  return synth::MarkTJunctions(*synth, scene);
}

SourceTruth TriangleFacets(const ViewTessellation& tess, const cv::Mat& facet_id) {
  const int kShift = 8;
  cv::Mat tri_id(facet_id.size(), CV_32S, cv::Scalar(-1));
  for (size_t t = 0; t < tess.triangles.size(); ++t) {
    std::array<Eigen::Vector2d, 3> x;
    for (int k = 0; k < 3; ++k)
      x[k] = tess.vertices[tess.triangles[t].v[k]].x_in_src;
    const auto poly = ToCv(x, kShift);
    cv::fillConvexPoly(tri_id, poly, cv::Scalar(int(t)), cv::LINE_8, kShift);
  }
  std::vector<std::map<int, int>> hist(tess.triangles.size());
  for (int y = 0; y < facet_id.rows; ++y)
    for (int x = 0; x < facet_id.cols; ++x) {
      const int t = tri_id.at<int>(y, x);
      if (t >= 0) ++hist[t][facet_id.at<int>(y, x)];
    }
  std::vector<int> out(tess.triangles.size(), -1);
  for (size_t t = 0; t < hist.size(); ++t) {
    int best = 0;
    for (const auto& [f, n] : hist[t])
      if (n > best) {
        best = n;
        out[t] = f;
      }
    if (hist[t].empty()) {
      // Thinner than a pixel: the facet at the centroid.
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (int k = 0; k < 3; ++k)
        c += tess.vertices[tess.triangles[t].v[k]].x_in_src / 3.0;
      const int px = std::clamp(int(std::lround(c.x())), 0, facet_id.cols - 1);
      const int py = std::clamp(int(std::lround(c.y())), 0, facet_id.rows - 1);
      out[t] = facet_id.at<int>(py, px);
    }
  }
  if (const char* dir = std::getenv("SV_MESH_DEBUG_DIR")) {
    cv::Mat img(facet_id.size(), CV_8UC3);
    for (int y = 0; y < facet_id.rows; ++y)
      for (int x = 0; x < facet_id.cols; ++x) {
        const int f = facet_id.at<int>(y, x);
        img.at<cv::Vec3b>(y, x) =
            f < 0 ? cv::Vec3b(0, 0, 0)
                  : cv::Vec3b((f * 67) % 200 + 55, (f * 131) % 200 + 55, (f * 29) % 200 + 55);
      }
    for (const auto& t : tess.triangles) {
      std::array<Eigen::Vector2d, 3> x;
      for (int k = 0; k < 3; ++k)
        x[k] = tess.vertices[t.v[k]].x_in_src;
      cv::polylines(img, ToCv(x, 8), true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA, 8);
    }
    for (const auto& v : tess.vertices)
      if (v.id >= kTJunctionIdBase)
        cv::circle(img, cv::Point(int(v.x_in_src.x()), int(v.x_in_src.y())), 5,
                   cv::Scalar(0, 0, 255), 2);
    static int counter = 0;
    cv::imwrite(std::string(dir) + "/src_" + std::to_string(counter++) + ".png", img);
  }
  return {out, tri_id, std::vector<char>(out.size(), 1), std::vector<char>(out.size(), 0)};
}

void MarkPlanarTriangles(const ViewTessellation& tess, const synth::World& world,
                         const std::vector<TJunction>& unrecovered, SourceTruth* truth,
                         const std::vector<std::array<int, 3>>* plane) {
  for (size_t t = 0; t < tess.triangles.size(); ++t) {
    const int f = truth->triangle_facet[t];
    bool planar = f >= 0;
    const std::array<int, 3> corners = plane != nullptr && plane->size() == tess.triangles.size()
                                           ? (*plane)[t]
                                           : tess.triangles[t].v;
    for (int v : corners) {
      const auto& tv = tess.vertices[v];
      if (!planar || !tv.is_scene_point || tv.id < 0 || tv.id >= PointId(world.points.size()))
        continue;
      planar = std::abs(world.facets[f].SignedDistance(world.points[tv.id])) < 1e-6;
    }
    truth->triangle_planar[t] = planar;
  }
  for (const auto& tj : unrecovered) {
    const Eigen::Vector2d& a = tess.vertices[tj.top[0]].x_in_src;
    const Eigen::Vector2d& b = tess.vertices[tj.top[1]].x_in_src;
    const double s_side = Orient2d(a, b, tess.vertices[tj.support].x_in_src);
    for (int j = tess.vertex_triangle_begin[tj.vertex];
         j < tess.vertex_triangle_begin[tj.vertex + 1]; ++j) {
      const int t = tess.vertex_triangles[j];
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (int v : tess.triangles[t].v)
        c += tess.vertices[v].x_in_src / 3.0;
      if (Orient2d(a, b, c) * s_side > 0) truth->triangle_planar[t] = 0;
    }
  }
}

VisibilityScore ScoreVisibility(const SourcePlan& plan, const SourceTruth& truth,
                                const PinholeCamera& src, const synth::RenderResult& src_render,
                                const PinholeCamera& novel, const synth::RenderResult& novel_render,
                                cv::Mat* last_painted) {
  const int kShift = 8;
  const cv::Mat& gt = novel_render.facet_id;
  cv::Mat last(gt.size(), CV_32S, cv::Scalar(-1));
  cv::Mat last_plan(gt.size(), CV_32S, cv::Scalar(-1));
  for (size_t i = 0; i < plan.triangles.size(); ++i) {
    const auto& t = plan.triangles[i];
    cv::fillConvexPoly(last, ToCv(t.dst, kShift), cv::Scalar(t.source_triangle), cv::LINE_8,
                       kShift);
    cv::fillConvexPoly(last_plan, ToCv(t.dst, kShift), cv::Scalar(int(i)), cv::LINE_8, kShift);
  }
  const cv::Mat& src_facet = src_render.facet_id;
  auto src_facet_near = [&](const Eigen::Vector2d& q, int f) {
    const int qx = std::clamp(int(std::lround(q.x())), 0, src_facet.cols - 1);
    const int qy = std::clamp(int(std::lround(q.y())), 0, src_facet.rows - 1);
    const int c = src_facet.at<int>(qy, qx);
    if (c == f) return true;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = std::clamp(qx + dx, 0, src_facet.cols - 1);
        const int ny = std::clamp(qy + dy, 0, src_facet.rows - 1);
        if (src_facet.at<int>(ny, nx) == f) return true;  // At a source facet border.
      }
    return false;
  };
  VisibilityScore s;
  cv::Mat category(gt.size(), CV_8U, cv::Scalar(0));  // 1 ok 2 wrong 3 hole 4 excluded 5 border
  const Eigen::Matrix3d Kn_inv = novel.K.inverse();
  for (int y = 1; y + 1 < gt.rows; ++y) {
    for (int x = 1; x + 1 < gt.cols; ++x) {
      const int f = gt.at<int>(y, x);
      if (f < 0) continue;
      if (AtFacetBorder(gt, x, y)) {
        category.at<uchar>(y, x) = 5;
        continue;
      }
      // Seen by the source? Back-project with the true depth, compare with the source's depth.
      const double depth = novel_render.depth.at<float>(y, x);
      const Eigen::Vector3d X_cam = depth * (Kn_inv * Eigen::Vector3d(x, y, 1));
      const Eigen::Vector3d X = novel.R.transpose() * (X_cam - novel.t);
      const Eigen::Vector2d xs = src.Project(X);
      const int sx = int(std::lround(xs.x())), sy = int(std::lround(xs.y()));
      bool seen = src.Depth(X) > 0 && sx >= 0 && sy >= 0 && sx < src_render.depth.cols &&
                  sy < src_render.depth.rows;
      if (seen) {
        // Nearest-pixel depth lookup: allow the neighbourhood (a pixel's depth varies across it).
        bool match = false;
        for (int dy = -1; dy <= 1 && !match; ++dy)
          for (int dx = -1; dx <= 1 && !match; ++dx) {
            const int qx = std::clamp(sx + dx, 0, src_render.depth.cols - 1);
            const int qy = std::clamp(sy + dy, 0, src_render.depth.rows - 1);
            match =
                src_render.facet_id.at<int>(qy, qx) == f &&
                std::abs(src_render.depth.at<float>(qy, qx) - src.Depth(X)) < 0.02 * src.Depth(X);
          }
        seen = match;
      }
      if (!seen) {
        ++s.disoccluded;
        category.at<uchar>(y, x) = 4;
        continue;
      }
      if (truth.triangle_id.at<int>(sy, sx) < 0) {
        ++s.outside;
        category.at<uchar>(y, x) = 4;
        continue;
      }
      if (truth.triangle_unplaced[truth.triangle_id.at<int>(sy, sx)]) {
        ++s.unplaced;
        category.at<uchar>(y, x) = 4;
        continue;
      }
      ++s.covered;
      const bool nonplanar = !truth.triangle_planar[truth.triangle_id.at<int>(sy, sx)];
      s.nonplanar += nonplanar;
      const int t = last.at<int>(y, x);
      if (t < 0) {
        ++s.holes;
        category.at<uchar>(y, x) = 3;
        continue;
      }
      if (truth.triangle_facet[t] == f) {
        ++s.correct;
        s.nonplanar_correct += nonplanar;
      } else {
        ++s.wrong;
      }
      category.at<uchar>(y, x) = truth.triangle_facet[t] == f ? 1 : 2;
      const PlanTriangle& pt = plan.triangles[last_plan.at<int>(y, x)];
      const Eigen::Vector3d q = pt.src_from_dst * Eigen::Vector3d(x, y, 1);
      if (q.z() > 0 && src_facet_near(q.hnormalized(), f)) ++s.texel_correct;
    }
  }
  if (last_painted) *last_painted = last;
  if (const char* dir = std::getenv("SV_MESH_DEBUG_DIR")) {
    // Debug picture: green correct, red wrong, blue hole.
    cv::Mat img(gt.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    for (int y = 0; y < gt.rows; ++y)
      for (int x = 0; x < gt.cols; ++x) {
        static const cv::Vec3b colours[6] = {{0, 0, 0},   {0, 160, 0},  {0, 0, 255},
                                             {255, 0, 0}, {90, 90, 90}, {140, 140, 140}};
        img.at<cv::Vec3b>(y, x) = colours[category.at<uchar>(y, x)];
      }
    for (const auto& t : plan.triangles)
      cv::polylines(img, ToCv(t.dst, 8), true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA, 8);
    static int counter = 0;
    cv::imwrite(std::string(dir) + "/vis_" + std::to_string(counter++) + ".png", img);
  }
  return s;
}

int ExcludeBackground(const ViewTessellation& tess, const SourceTruth& truth, SceneView* view) {
  nlohmann::json regions = nlohmann::json::array();
  for (size_t t = 0; t < tess.triangles.size(); ++t) {
    if (truth.triangle_facet[t] >= 0) continue;
    nlohmann::json poly = nlohmann::json::array();
    bool ok = true;
    for (int v : tess.triangles[t].v) {
      ok = ok && tess.vertices[v].is_scene_point;
      poly.push_back(tess.vertices[v].id);
    }
    if (ok) regions.push_back(poly);
  }
  view->extra["excluded_regions"] = regions;
  return int(regions.size());
}

std::vector<NovelVertex> TrueNovelVertices(const ViewTessellation& tess, const synth::World& world,
                                           const PinholeCamera& novel) {
  std::vector<NovelVertex> out(tess.vertices.size());
  for (size_t v = 0; v < tess.vertices.size(); ++v) {
    const auto& tv = tess.vertices[v];
    if (!tv.is_scene_point || tv.id < 0 || tv.id >= PointId(world.points.size())) continue;
    const Eigen::Vector3d& X = world.points[tv.id];
    if (novel.Depth(X) <= 1e-6) continue;
    out[v] = {novel.Project(X), true, 0.0};
  }
  return out;
}

Eigen::Matrix3d TrueFundamental(const PinholeCamera& a, const PinholeCamera& b) {
  const synth::Matrix34d Pa = a.P(), Pb = b.P();
  const Eigen::Vector3d e = Pb * a.Center().homogeneous();
  Eigen::Matrix3d ex;
  ex << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
  const Eigen::Matrix<double, 4, 3> Pa_pinv = Pa.transpose() * (Pa * Pa.transpose()).inverse();
  const Eigen::Matrix3d F = ex * Pb * Pa_pinv;
  return F / F.norm();
}

std::optional<NovelVertex> OracleTransfer(const PinholeCamera& a, const Eigen::Vector2d& x_a,
                                          const PinholeCamera& b, const Eigen::Vector2d& x_b,
                                          const PinholeCamera& novel) {
  const synth::Matrix34d Pa = a.P(), Pb = b.P();
  Eigen::Matrix4d A;
  A.row(0) = x_a.x() * Pa.row(2) - Pa.row(0);
  A.row(1) = x_a.y() * Pa.row(2) - Pa.row(1);
  A.row(2) = x_b.x() * Pb.row(2) - Pb.row(0);
  A.row(3) = x_b.y() * Pb.row(2) - Pb.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d Xh = svd.matrixV().col(3);
  if (std::abs(Xh(3)) < 1e-12) return std::nullopt;
  const Eigen::Vector3d X = Xh.head<3>() / Xh(3);
  if (novel.Depth(X) <= 1e-6) return std::nullopt;
  return NovelVertex{novel.Project(X), true, 0.0};
}

synth::PinholeCamera BetweenCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::InterpolateCameras(v[1], v[2], 0.5);
}
synth::PinholeCamera BehindCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::MoveCamera(v[1], {0.5, -0.3, -8.0});
}
synth::PinholeCamera TurnAwayCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::InterpolateCameras(v[0], v[1], 0.8);
}
synth::PinholeCamera WideCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::InterpolateCameras(v[1], v[2], 1.4);
}
synth::PinholeCamera BehindAsideCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::MoveCamera(v[1], {5.0, -0.5, -7.0});
}
synth::PinholeCamera NearCamera(const std::vector<synth::PinholeCamera>& v) {
  return synth::MoveCamera(v[1], {0.4, 0.1, 0.3});
}

synth::SynthOptions OcclusionSceneOptions(synth::Preset preset, const NovelCameraFn& novel,
                                          double noise_px) {
  synth::SynthOptions o;
  o.preset = preset;
  o.view.render.supersample = 1;
  o.default_novel_views = false;
  o.view.noise_sigma_px = noise_px;
  o.novel = {{"novel", novel(synth::ArcCameras(o.path, synth::MakeWorld(preset).look_at))}};
  return o;
}

bool AtFacetBorder(const cv::Mat& facet_id, int x, int y) {
  const int f = facet_id.at<int>(y, x);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (facet_id.at<int>(y + dy, x + dx) != f) return true;
  return false;
}

}  // namespace sv::mesh::testing
