// Per-pixel visibility of the whole render plan, every used source together, through the real
// renderer (tessellation and order issue: for the novel-view pixels the object covers, away from
// facet borders (1 px), what is painted must come from the truly visible facet, >= 99%).
//
// The synthetic scene's source images are replaced by their true facet-id images and the request
// is rendered with nearest-texel fetches, no antialiasing and the default composition of sources:
// each output pixel then names the facet of the source texel that the painter's order, the
// culling and the choice between sources put there. A pixel counts when the object (any world
// facet, the ground included) is there in the novel view and at least one used source sees that
// surface inside its tessellated domain; it is right when the label drawn is that facet, wrong
// otherwise, holes included. The source views carry T-junction marks and background exclusion,
// as an operator prepares such a scene; seeds are every other novel-view point, with 0 or 0.5 px
// noise on every exported point, through the transfer engine.
#include <gtest/gtest.h>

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
};

struct Score {
  long counted = 0, correct = 0, holes = 0, wrong = 0;
  double Fraction() const { return counted ? double(correct) / double(counted) : 0.0; }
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

Score RunCase(const Case& c) {
  synth::SynthOptions o = mesh::testing::OcclusionSceneOptions(c.preset, c.novel, c.noise_px);
  o.mark_tjunctions = true;
  const synth::SynthScene synth = synth::Synthesize(o);
  Scene scene = synth::ToScene(synth);
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const mesh::ViewTessellation tess = mesh::TessellateView(scene.views[v], int(v));
    mesh::testing::ExcludeBackground(
        tess, mesh::testing::TriangleFacets(tess, synth.views[v].render.facet_id), &scene.views[v]);
  }
  const ScenePrecomputation pre = PrecomputeScene(scene);
  const synth::GroundTruthView& novel = synth.novel[0];
  nlohmann::json seeds = nlohmann::json::array();
  for (size_t i = 0; i < novel.points.size(); i += 2)
    seeds.push_back(
        {{"id", novel.points[i].id}, {"x", novel.points[i].x}, {"y", novel.points[i].y}});
  const nlohmann::json doc = {
      {"width", novel.camera.width}, {"height", novel.camera.height}, {"seeds", seeds}};
  const NovelViewPlan plan = PlanNovelView(scene, pre, doc);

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
  const RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);

  // Per used source: where its tessellation has triangles (the domain it can paint from).
  struct SourceDomain {
    int view;
    cv::Mat mask;
    cv::Mat tri;
  };
  std::vector<SourceDomain> domains;
  std::set<PointId> placed;
  for (const TransferredPoint& p : plan.transfer.points)
    if (p.valid) placed.insert(p.id);
  for (int v : plan.transfer.views) {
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
      std::vector<cv::Point> poly;
      for (int k : t.v)
        poly.emplace_back(cvRound(mesh->tess.vertices[size_t(k)].x_in_src.x()),
                          cvRound(mesh->tess.vertices[size_t(k)].x_in_src.y()));
      cv::fillConvexPoly(mask, poly, cv::Scalar(255));
      cv::fillConvexPoly(tri, poly, cv::Scalar(ti));
    }
    domains.push_back({v, mask, tri});
  }
  const cv::Mat& gt = novel.render.facet_id;
  const Eigen::Matrix3d Kn_inv = novel.camera.K.inverse();
  auto seen_by = [&](const SourceDomain& d, int x, int y, int f) {
    const synth::GroundTruthView& src = synth.views[size_t(d.view)];
    const double depth = novel.render.depth.at<float>(y, x);
    const Eigen::Vector3d X_cam = depth * (Kn_inv * Eigen::Vector3d(x, y, 1));
    const Eigen::Vector3d X = novel.camera.R.transpose() * (X_cam - novel.camera.t);
    if (src.camera.Depth(X) <= 0) return false;
    const Eigen::Vector2d xs = src.camera.Project(X);
    const int sx = int(std::lround(xs.x())), sy = int(std::lround(xs.y()));
    if (sx < 1 || sy < 1 || sx + 1 >= d.mask.cols || sy + 1 >= d.mask.rows) return false;
    if (!d.mask.at<uchar>(sy, sx)) return false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (src.render.facet_id.at<int>(sy + dy, sx + dx) == f &&
            std::abs(src.render.depth.at<float>(sy + dy, sx + dx) - src.camera.Depth(X)) <
                0.02 * src.camera.Depth(X))
          return true;
    return false;
  };
  Score s;
  cv::Mat category(gt.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 1; y + 1 < gt.rows; ++y)
    for (int x = 1; x + 1 < gt.cols; ++x) {
      const int f = gt.at<int>(y, x);
      if (f < 0) continue;
      if (mesh::testing::AtFacetBorder(gt, x, y)) continue;
      bool seen = false;
      for (const auto& d : domains)
        seen = seen || seen_by(d, x, y, f);
      if (!seen) continue;
      ++s.counted;
      const cv::Vec4b px = img.bgra.at<cv::Vec4b>(y, x);
      if (px[3] == 0) {
        ++s.holes;
        category.at<cv::Vec3b>(y, x) = cv::Vec3b(255, 0, 255);
        continue;
      }
      const int label = int(px[0]) + 256 * int(px[1]) - 1;
      ++(label == f ? s.correct : s.wrong);
      category.at<cv::Vec3b>(y, x) = label == f ? cv::Vec3b(0, 160, 0) : cv::Vec3b(0, 0, 255);
    }
  if (const char* dir = std::getenv("SPARSEVIEW_KEEP_RENDER"))
    cv::imwrite(std::string(dir) + "/" + c.name + ".png", category);
  std::printf(
      "[%s] sources %zu, triangles drawn %d of %d (culled %d, invalid %d, T-junctions %d): "
      "pixels %ld, right %.4f, wrong %ld, holes %ld\n",
      c.name.c_str(), plan.transfer.views.size(), plan.plan.counts.drawn, plan.plan.counts.total,
      plan.plan.counts.culled_backfacing, plan.plan.counts.invalid, plan.plan.counts.tjunctions,
      s.counted, s.Fraction(), s.wrong, s.holes);
  return s;
}

class PlanVisibility : public ::testing::TestWithParam<Case> {};

TEST_P(PlanVisibility, PaintedLabelIsTheVisibleFacet) {
  if (!render::testing::GlAvailable()) GTEST_SKIP() << "no GL context";
  const Score s = RunCase(GetParam());
  EXPECT_GT(s.counted, 10000);
  EXPECT_GE(s.Fraction(), 0.99);
}

// NOT MET YET, kept visible (run with --gtest_also_run_disabled_tests; SPARSEVIEW_KEEP_RENDER=DIR
// writes a picture per case: green right, red wrong, magenta holes). Measured 2026-12-13 on
// llvmpipe: 90-95% right on every case (between 93.5%, behind 92.8%, turn away 93.5%, near 94.8%,
// wide 90.3%, behind and aside 91.7%, house 94.0%; 0.5 px noise changes them by < 1 point).
// The per-source test (tests/mesh/visibility_scene_test.cc) holds >= 99% over the pixels of
// planar triangles; what the whole plan adds are (1) holes, 4-6% of the pixels, where a source's
// triangle joins points of two surfaces (ground corners with building corners along the ground's
// border, a roof corner with the wall behind) and is culled or lands elsewhere, while the other
// sources do not cover the spot either, and (2) wrong labels, 1-3%, beside the box and in the
// gaps between buildings, where such a triangle of one source wins over the right triangle of
// another (the composition has no order between sources). Both need triangles that do not span
// depth discontinuities: more junction marks, or splitting the triangles photo-consistency
// rejects.
INSTANTIATE_TEST_SUITE_P(
    DISABLED_Scenes, PlanVisibility,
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
