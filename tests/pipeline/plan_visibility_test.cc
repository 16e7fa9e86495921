// Per-pixel visibility of the whole render plan, every used source together, through the real
// renderer (tessellation and order issue: for the novel-view pixels the object covers, away from
// facet borders (1 px), the triangle painted last must be the one whose scene facet is truly
// visible there, >= 99%).
//
// The synthetic scene's source images are replaced by their true facet-id images and the request
// is rendered with nearest-texel fetches, no antialiasing and the default composition of sources:
// each output pixel then names the facet of the source texel that the painter's order, the
// culling and the choice between sources put there. The source views carry T-junction marks and
// background exclusion, as an operator prepares such a scene; seeds are every other novel-view
// point, with 0 or 0.5 px noise on every exported point, through the transfer engine.
//
// Which pixels count: the object (any world facet, the ground included) is there in the novel
// view, 1 px away from facet borders, and a used source sees that surface 1 px inside its
// tessellated domain, in a triangle that MODELS it: a triangle of that facet (the facet covering
// most of it) drawn with that facet's plane (every world-point corner of the plane it is drawn
// with, its own or the neighbour's that photo-consistency chose, lies on the facet). Such a pixel
// is right when the label drawn is that facet; wrong labels and holes both count against. A
// surface that no used source models (the right wall of the house seen by one source only,
// inside a triangle that joins the house's front edge to the garage) has no plane in the plan,
// and no order can draw it right: those pixels are reported apart ("every seen pixel") with a
// floor, and a control shows what plane selection does for them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/mesh/tessellation.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/synth/cameras.h"
#include "core/synth/synth.h"
#include "tests/mesh/mesh_fixture.h"
#include "tests/render/gl_test_util.h"

namespace sv {
namespace {

using synth::PinholeCamera;

struct Case {
  std::string name;
  synth::Preset preset;
  mesh::testing::NovelCameraFn novel;
  double noise_px = 0.0;
  bool select_planes = true;
  bool decal_points = true;
  bool reverse_order = false;  // Control: each source's painter's order reversed.
  int only_source = -1;        // >= 0: only that plan source is drawn (and scored).
};

struct FacetScore {
  // Pixels whose visible facet a used source models there (a triangle of that facet, drawn with
  // that facet's plane): what the order, the culling and the choice between sources decide.
  long counted = 0, correct = 0, holes = 0, wrong = 0;
  // Every pixel whose surface a used source sees inside its placeable triangles, modelled or not
  // (a surface that only one source sees, inside a triangle spanning a discontinuity, has no
  // plane in the plan: no order can draw it right).
  long seen = 0, seen_correct = 0;
  double Fraction() const { return counted ? double(correct) / double(counted) : 0.0; }
  double SeenFraction() const { return seen ? double(seen_correct) / double(seen) : 0.0; }
};

cv::Mat LabelImage(const cv::Mat& facet_id) {
  cv::Mat out(facet_id.size(), CV_8UC3);
  for (int y = 0; y < facet_id.rows; ++y)
    for (int x = 0; x < facet_id.cols; ++x) {
      const int code = facet_id.at<int>(y, x) + 1;  // 0 = background
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(code & 255), uchar(code >> 8), 255);
    }
  return out;
}

FacetScore RunCase(const Case& c) {
  synth::SynthOptions o = mesh::testing::OcclusionSceneOptions(c.preset, c.novel, c.noise_px);
  o.mark_tjunctions = true;
  const synth::SynthScene synth = synth::Synthesize(o);
  Scene scene = synth::ToScene(synth);
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const mesh::ViewTessellation tess = mesh::TessellateView(scene.views[v], int(v));
    mesh::testing::ExcludeBackground(
        tess, mesh::testing::TriangleFacets(tess, synth.views[v].render.facet_id), &scene.views[v]);
  }
  PrecomputeOptions precompute;
  precompute.consistency.select_planes = c.select_planes;
  precompute.decal_points = c.decal_points;
  const ScenePrecomputation pre = PrecomputeScene(scene, precompute);
  const synth::GroundTruthView& novel = synth.novel[0];
  nlohmann::json seeds = nlohmann::json::array();
  for (size_t i = 0; i < novel.points.size(); i += 2)
    seeds.push_back(
        {{"id", novel.points[i].id}, {"x", novel.points[i].x}, {"y", novel.points[i].y}});
  const nlohmann::json doc = {
      {"width", novel.camera.width}, {"height", novel.camera.height}, {"seeds", seeds}};
  NovelViewPlan plan = PlanNovelView(scene, pre, doc);
  if (c.reverse_order)
    for (SourcePlan& sp : plan.plan.sources)
      std::reverse(sp.triangles.begin(), sp.triangles.end());
  if (c.only_source >= 0) plan.plan.sources = {plan.plan.sources.at(size_t(c.only_source))};
  std::vector<int> drawn_views;
  for (const SourcePlan& sp : plan.plan.sources)
    drawn_views.push_back(sp.view);

  // The same plan drawn from facet labels.
  Scene labels = scene;
  for (size_t v = 0; v < labels.views.size(); ++v)
    labels.views[v].pixels = LabelImage(synth.views[v].render.facet_id);
  auto group = render::GlShareGroup::Create();
  const auto textures = render::SceneTextures::Upload(group, labels);
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  NovelViewOutputOptions out;
  out.encode_image = false;
  out.render.msaa_samples = 1;
  out.render.filter = render::TextureFilter::kNearest;
  out.fill_holes = false;  // The plan's own visibility: holes stay holes (the fill is apart).
  // Labels cannot be averaged: the per-sample choice between the sources' topmost triangles
  // (the blend composition averages the same candidates' colours).
  out.render.composition = render::Composition::kBestQuality;
  const RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);

  // Per used source: where its tessellation has triangles (the domain it can paint from).
  struct SourceDomain {
    int view;
    cv::Mat mask;
    cv::Mat tri;
    std::vector<int> facet;  // Per triangle: the world facet its drawing plane lies on, or -1.
  };
  std::vector<SourceDomain> domains;
  std::set<PointId> placed;
  for (const TransferredPoint& p : plan.transfer.points)
    if (p.valid) placed.insert(p.id);
  for (int v : drawn_views) {
    const auto mesh = pre.meshes->Get(scene, pre.geometry, v, plan.transfer.views);
    cv::Mat mask(scene.views[size_t(v)].height, scene.views[size_t(v)].width, CV_8U, cv::Scalar(0));
    cv::Mat tri(mask.size(), CV_32S, cv::Scalar(-1));
    int ti = -1;
    for (const auto& t : mesh->tess.triangles) {
      ++ti;
      // Only triangles whose corners the transfer places (a corner that no other used view sees,
      // or an F outlier, leaves the triangle to other sources); crossings are placed from their
      // edges' ends.
      bool placeable = true;
      for (int k : t.v) {
        const auto& tv = mesh->tess.vertices[size_t(k)];
        placeable = placeable && (!tv.is_scene_point || placed.count(tv.id));
      }
      if (!placeable) continue;
      constexpr int kShift = 8;
      std::vector<cv::Point> poly;
      for (int k : t.v)
        poly.emplace_back(cvRound(mesh->tess.vertices[size_t(k)].x_in_src.x() * (1 << kShift)),
                          cvRound(mesh->tess.vertices[size_t(k)].x_in_src.y() * (1 << kShift)));
      cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8, kShift);
      cv::fillConvexPoly(tri, poly, cv::Scalar(ti), cv::LINE_8, kShift);
    }
    // Away from the domain's border by 1 px, as from facet borders.
    cv::erode(mask, mask, cv::Mat::ones(3, 3, CV_8U));
    // A triangle models facet f when f covers most of it in the source and the plane it is drawn
    // with (its own, or the neighbour's that photo-consistency chose) is f's: every world-point
    // corner of that plane lies on f (T-junction and crossing corners are not world points).
    mesh::testing::SourceTruth truth =
        mesh::testing::TriangleFacets(mesh->tess, synth.views[size_t(v)].render.facet_id);
    mesh::testing::MarkPlanarTriangles(mesh->tess, synth.world, {}, &truth,
                                       &mesh->consistency.plane);
    std::vector<int> facet = truth.triangle_facet;
    for (size_t t = 0; t < facet.size(); ++t)
      if (!truth.triangle_planar[t]) facet[t] = -1;
    domains.push_back({v, mask, tri, std::move(facet)});
  }
  const cv::Mat& gt = novel.render.facet_id;
  const Eigen::Matrix3d Kn_inv = novel.camera.K.inverse();
  enum Seen { kNotSeen, kSeen, kModelled };
  auto seen_by = [&](const SourceDomain& d, int x, int y, int f) -> Seen {
    const synth::GroundTruthView& src = synth.views[size_t(d.view)];
    const double depth = novel.render.depth.at<float>(y, x);
    const Eigen::Vector3d X_cam = depth * (Kn_inv * Eigen::Vector3d(x, y, 1));
    const Eigen::Vector3d X = novel.camera.R.transpose() * (X_cam - novel.camera.t);
    if (src.camera.Depth(X) <= 0) return kNotSeen;
    const Eigen::Vector2d xs = src.camera.Project(X);
    const int sx = int(std::lround(xs.x())), sy = int(std::lround(xs.y()));
    if (sx < 1 || sy < 1 || sx + 1 >= d.mask.cols || sy + 1 >= d.mask.rows) return kNotSeen;
    if (!d.mask.at<uchar>(sy, sx)) return kNotSeen;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (src.render.facet_id.at<int>(sy + dy, sx + dx) == f &&
            std::abs(src.render.depth.at<float>(sy + dy, sx + dx) - src.camera.Depth(X)) <
                0.02 * src.camera.Depth(X)) {
          const int t = d.tri.at<int>(sy, sx);
          return t >= 0 && d.facet[size_t(t)] == f ? kModelled : kSeen;
        }
    return kNotSeen;
  };
  FacetScore s;
  cv::Mat category(gt.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 1; y + 1 < gt.rows; ++y)
    for (int x = 1; x + 1 < gt.cols; ++x) {
      const int f = gt.at<int>(y, x);
      if (f < 0) continue;
      if (mesh::testing::AtFacetBorder(gt, x, y)) continue;
      Seen seen = kNotSeen;
      for (const auto& d : domains)
        seen = std::max(seen, seen_by(d, x, y, f));
      if (seen == kNotSeen) continue;
      const cv::Vec4b px = img.bgra.at<cv::Vec4b>(y, x);
      const int label = px[3] == 0 ? -2 : int(px[0]) + 256 * int(px[1]) - 1;
      ++s.seen;
      if (label == f) ++s.seen_correct;
      if (seen != kModelled) {
        category.at<cv::Vec3b>(y, x) = label == f ? cv::Vec3b(0, 90, 0) : cv::Vec3b(0, 90, 140);
        continue;
      }
      ++s.counted;
      ++(label == f ? s.correct : label == -2 ? s.holes : s.wrong);
      category.at<cv::Vec3b>(y, x) = label == f    ? cv::Vec3b(0, 160, 0)
                                     : label == -2 ? cv::Vec3b(255, 0, 255)
                                                   : cv::Vec3b(0, 0, 255);
    }
  if (const char* dir = std::getenv("SPARSEVIEW_KEEP_RENDER"))
    cv::imwrite(std::string(dir) + "/" + c.name + ".png", category);
  std::printf(
      "[%s] sources %zu, triangles drawn %d of %d (culled %d, invalid %d, T-junctions %d, "
      "replanned %d): modelled pixels %ld, right %.4f, wrong %ld, holes %ld; every seen pixel "
      "%ld, right %.4f\n",
      c.name.c_str(), plan.transfer.views.size(), plan.plan.counts.drawn, plan.plan.counts.total,
      plan.plan.counts.culled_backfacing, plan.plan.counts.invalid, plan.plan.counts.tjunctions,
      plan.plan.counts.replanned, s.counted, s.Fraction(), s.wrong, s.holes, s.seen,
      s.SeenFraction());
  return s;
}

class PlanVisibility : public ::testing::TestWithParam<Case> {};

TEST_P(PlanVisibility, PaintedLabelIsTheVisibleFacet) {
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  const FacetScore s = RunCase(GetParam());
  EXPECT_GT(s.counted, 50000);
  EXPECT_GE(s.Fraction(), 0.99);
  // Modelled pixels are most of what the sources see (measured 91-95%), and the rest is mostly
  // drawn right as well (measured: 96.2-99.4% of every seen pixel right, 2026-12-13).
  EXPECT_GE(double(s.counted) / double(s.seen), 0.9);
  EXPECT_GE(s.SeenFraction(), 0.95);
}

// Control: without plane selection the triangles that join ground corners to building corners
// keep their virtual planes and are culled or land elsewhere (measured: 93.5% of every seen
// pixel right in `between`, holes along the ground's border). Points only one source shows,
// placed on a plane by their edges (mesh/decal_points.h), repair some of those triangles too
// (96.2% right with them), so the control leaves both out.
TEST(PlanVisibilityControl, WithoutPlaneSelectionSeenPixelsFail) {
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  Case c{"between_no_plane_selection", synth::Preset::kHouseOccluded, mesh::testing::BetweenCamera,
         0.0};
  c.select_planes = false;
  c.decal_points = false;
  const FacetScore s = RunCase(c);
  EXPECT_LT(s.SeenFraction(), 0.95);
}

// Control: the check must fail when the order is wrong, else it would prove nothing. Each
// source's painter's order reversed. With every source drawn, the choice between sources hides
// most of it (another source often covers the spot without the overlap: measured 99.4% right
// reversed against 99.9% in `turn_away`, 964 wrong pixels against 203), so the control draws one
// source alone: view 2, which sees the facet that turns away (measured 98.7% right reversed,
// 1,778 wrong pixels against 266).
TEST(PlanVisibilityControl, ReversedOrderFails) {
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  Case c{"turn_away_one_source", synth::Preset::kHouseOccluded, mesh::testing::TurnAwayCamera, 0.0};
  c.only_source = 2;
  const FacetScore proper = RunCase(c);
  c.name = "turn_away_reversed";
  c.reverse_order = true;
  const FacetScore reversed = RunCase(c);
  EXPECT_LT(reversed.Fraction(), 0.99);
  EXPECT_GT(reversed.wrong, 3 * proper.wrong);
}

// SPARSEVIEW_KEEP_RENDER=DIR writes a picture per case: green right, red wrong, magenta holes
// (modelled pixels); dark green right, brown wrong (seen, not modelled).
INSTANTIATE_TEST_SUITE_P(
    Scenes, PlanVisibility,
    ::testing::Values(
        Case{"between", synth::Preset::kHouseOccluded, mesh::testing::BetweenCamera, 0.0},
        Case{"between_noise05", synth::Preset::kHouseOccluded, mesh::testing::BetweenCamera, 0.5},
        Case{"behind", synth::Preset::kHouseOccluded, mesh::testing::BehindCamera, 0.0},
        Case{"behind_noise05", synth::Preset::kHouseOccluded, mesh::testing::BehindCamera, 0.5},
        Case{"turn_away", synth::Preset::kHouseOccluded, mesh::testing::TurnAwayCamera, 0.0},
        Case{"turn_away_noise05", synth::Preset::kHouseOccluded, mesh::testing::TurnAwayCamera,
             0.5},
        Case{"near", synth::Preset::kHouseOccluded, mesh::testing::NearCamera, 0.0},
        Case{"near_noise05", synth::Preset::kHouseOccluded, mesh::testing::NearCamera, 0.5},
        Case{"wide", synth::Preset::kHouseOccluded, mesh::testing::WideCamera, 0.0},
        Case{"wide_noise05", synth::Preset::kHouseOccluded, mesh::testing::WideCamera, 0.5},
        Case{"behind_aside", synth::Preset::kHouseOccluded, mesh::testing::BehindAsideCamera, 0.0},
        Case{"behind_aside_noise05", synth::Preset::kHouseOccluded,
             mesh::testing::BehindAsideCamera, 0.5},
        Case{"house_between", synth::Preset::kHouse, mesh::testing::BetweenCamera, 0.0},
        Case{"house_between_noise05", synth::Preset::kHouse, mesh::testing::BetweenCamera, 0.5}),
    [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

}  // namespace
}  // namespace sv
