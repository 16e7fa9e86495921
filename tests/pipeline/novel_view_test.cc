// The whole chain (seeds -> transfer -> plan -> GL) on synthetic scenes against the generator's
// ground-truth images, on both GL backends: PSNR inside the object mask with noise-free seeds, the
// curve for seed and point noise of 0.5, 1 and 2 px, multi-source fusion against the best single
// source on the occlusion scene, and the contract of the plan (counts, scaling, refusals).
#include "core/pipeline/novel_view.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/pipeline/render_novel_view.h"
#include "core/synth/reference_warp.h"
#include "core/synth/synth.h"
#include "core/util/error.h"
#include "tests/mesh/mesh_fixture.h"
#include "tests/render/gl_test_util.h"
#include "tests/testing/testing.h"

namespace sv {
namespace {

using render::GlBackend;

// Object pixels of a ground-truth render away from facet borders (1 px): where a correct warp
// must reproduce the true image. The object is what the scene's points polygonize: the facets of
// the solids (buildings, the box). The ground is the support they stand on; its points (path,
// patio, building bases) bound only part of it, and triangles from ground points to roof corners
// span a depth discontinuity that no planar warp can render (paper: "only the object is
// polygonizable"), so it is scored separately (printed, not asserted). Facet borders are excluded
// because the generator's supersampled edges and the renderer's MSAA edges mix neighbours.
cv::Mat ObjectInterior(const synth::World& world, const synth::RenderResult& truth,
                       bool solids_only = true) {
  const cv::Mat& id = truth.facet_id;
  cv::Mat border(id.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < id.rows; ++y)
    for (int x = 0; x < id.cols; ++x) {
      const int f = id.at<int>(y, x);
      const bool b =
          (x > 0 && id.at<int>(y, x - 1) != f) || (x + 1 < id.cols && id.at<int>(y, x + 1) != f) ||
          (y > 0 && id.at<int>(y - 1, x) != f) || (y + 1 < id.rows && id.at<int>(y + 1, x) != f);
      border.at<uchar>(y, x) = b ? 255 : 0;
    }
  cv::dilate(border, border, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat mask(id.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < id.rows; ++y)
    for (int x = 0; x < id.cols; ++x) {
      const int f = id.at<int>(y, x);
      const bool object = f >= 0 && (!solids_only || world.facets[size_t(f)].solid >= 0);
      mask.at<uchar>(y, x) = object && border.at<uchar>(y, x) == 0 ? 255 : 0;
    }
  return mask;
}

struct Score {
  double psnr_covered = 0;  // Over the mask's pixels the render covers (alpha 255).
  double psnr_all = 0;      // Over the whole mask, uncovered pixels black.
  double coverage = 0;      // Fraction of the mask covered.
};

Score ScoreRender(const cv::Mat& bgra, const synth::World& world, const synth::RenderResult& truth,
                  bool solids_only = true) {
  const cv::Mat mask = ObjectInterior(world, truth, solids_only);
  std::vector<cv::Mat> ch;
  cv::split(bgra, ch);
  cv::Mat bgr;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  cv::Mat black_bgr = bgr.clone();
  black_bgr.setTo(cv::Scalar(0, 0, 0), ch[3] == 0);
  const cv::Mat covered = mask & (ch[3] == 255);
  Score s;
  s.coverage = double(cv::countNonZero(covered)) / std::max(1, cv::countNonZero(mask));
  s.psnr_covered = synth::Psnr(bgr, truth.image, covered);
  s.psnr_all = synth::Psnr(black_bgr, truth.image, mask);
  return s;
}

// Seeds: every other exported point of the novel view (noisy like the sources when the scene
// has noise).
nlohmann::json SeedsOf(const synth::GroundTruthView& novel) {
  nlohmann::json seeds = nlohmann::json::array();
  for (size_t i = 0; i < novel.points.size(); i += 2)
    seeds.push_back(
        {{"id", novel.points[i].id}, {"x", novel.points[i].x}, {"y", novel.points[i].y}});
  return {{"width", novel.camera.width}, {"height", novel.camera.height}, {"seeds", seeds}};
}

synth::SynthScene MakeScene(synth::Preset preset, double noise_px, uint64_t seed = 1) {
  synth::SynthOptions o;
  o.preset = preset;
  o.view.noise_sigma_px = noise_px;
  o.view.seed = seed;
  return synth::Synthesize(o);
}

class PipelineGl : public render::testing::GlBackendTest {
 protected:
  // Renders novel view `k` of `synth` through the whole chain.
  cv::Mat RenderNovel(const synth::SynthScene& synth, const Scene& scene,
                      const ScenePrecomputation& pre, size_t k, NovelViewOptions nv = {},
                      NovelViewPlan* plan_out = nullptr) {
    const NovelViewPlan plan = PlanNovelView(scene, pre, SeedsOf(synth.novel[k]), nv, "seeds");
    if (!textures) textures = render::SceneTextures::Upload(group, scene);
    render::Renderer renderer(*context);
    NovelViewOutputOptions out;
    out.encode_image = false;
    RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);
    if (plan_out) *plan_out = plan;
    return img.bgra;
  }
  std::shared_ptr<const render::SceneTextures> textures;
};

size_t NovelIndex(const synth::SynthScene& s, const std::string& name) {
  for (size_t k = 0; k < s.novel.size(); ++k)
    if (s.novel[k].name == name) return k;
  ADD_FAILURE() << "no novel view " << name;
  return 0;
}

TEST_P(PipelineGl, NoiseFreeSeedsReproduceTheTrueImage) {
  synth::SynthScene synth = MakeScene(synth::Preset::kHouse, 0.0);
  Scene scene = synth::ToScene(synth);
  // The T-junctions marked as the paper's operator marks them (Fig. 7, 9): where an edge
  // disappears behind another, the point with one id in the views that show it
  // (tests/mesh/mesh_fixture.h). Without them the CDT joins the occluder's corners to the
  // surface behind it, and those triangles span a depth discontinuity (33.9 dB here).
  mesh::testing::AddTJunctions(&synth, &scene);
  const ScenePrecomputation pre = PrecomputeScene(scene);
  for (const std::string name : {"between_0_1", "sideways_1"}) {
    SCOPED_TRACE(name);
    const size_t k = NovelIndex(synth, name);
    NovelViewPlan plan;
    const cv::Mat bgra = RenderNovel(synth, scene, pre, k, {}, &plan);
    const Score s = ScoreRender(bgra, synth.world, synth.novel[k].render);
    if (const char* keep = std::getenv("SPARSEVIEW_KEEP_RENDER")) {
      // Debugging aid: render | truth | 4 x |difference| inside the object mask.
      cv::Mat bgr, diff;
      cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
      cv::absdiff(bgr, synth.novel[k].render.image, diff);
      diff *= 4;
      cv::Mat masked(diff.size(), diff.type(), cv::Scalar(40, 0, 0));
      diff.copyTo(masked, ObjectInterior(synth.world, synth.novel[k].render));
      cv::Mat row;
      cv::hconcat(std::vector<cv::Mat>{bgr, synth.novel[k].render.image, masked}, row);
      cv::imwrite(std::string(keep) + "_" + name + ".png", row);
    }
    const Score g = ScoreRender(bgra, synth.world, synth.novel[k].render, false);
    std::printf(
        "[%s %s] object: PSNR %.2f dB covered, %.2f dB all, coverage %.4f; with the ground: "
        "%.2f dB covered, coverage %.4f; drawn %d of %d\n",
        render::GlBackendName(GetParam()), name.c_str(), s.psnr_covered, s.psnr_all, s.coverage,
        g.psnr_covered, g.coverage, plan.plan.counts.drawn, plan.plan.counts.total);
    EXPECT_GE(s.psnr_covered, 35.0);
    EXPECT_GE(s.coverage, 0.95);
    EXPECT_EQ(plan.plan.counts.order_cycles_broken, 0);
  }
}

// The reported curve: PSNR against the noise on every exported point (sources and seeds alike).
// Asserted only loosely (it must degrade gracefully, not collapse); the figures are printed.
TEST_P(PipelineGl, NoiseCurve) {
  double previous = 1e9;
  for (const double sigma : {0.5, 1.0, 2.0}) {
    const synth::SynthScene synth = MakeScene(synth::Preset::kHouse, sigma, 7);
    const Scene scene = synth::ToScene(synth);
    const ScenePrecomputation pre = PrecomputeScene(scene);
    const size_t k = NovelIndex(synth, "between_0_1");
    const cv::Mat bgra = RenderNovel(synth, scene, pre, k);
    textures.reset();
    const Score s = ScoreRender(bgra, synth.world, synth.novel[k].render);
    std::printf("[%s noise %.1f px] PSNR %.2f dB covered, coverage %.4f\n",
                render::GlBackendName(GetParam()), sigma, s.psnr_covered, s.coverage);
    // Baseline derived from the data, not a guess: warping must beat showing the nearest source
    // photograph unwarped.
    const cv::Mat mask = ObjectInterior(synth.world, synth.novel[k].render);
    double unwarped = -1e9;
    for (const auto& v : synth.views)
      unwarped = std::max(unwarped, synth::Psnr(v.render.image, synth.novel[k].render.image, mask));
    std::printf("[%s noise %.1f px] best unwarped source photo: %.2f dB\n",
                render::GlBackendName(GetParam()), sigma, unwarped);
    EXPECT_GT(s.psnr_covered, unwarped + 3.0) << "sigma " << sigma;
    EXPECT_GE(s.coverage, 0.95) << "sigma " << sigma;
    EXPECT_LT(s.psnr_covered, previous + 0.5) << "more noise should not help";
    previous = s.psnr_covered;
  }
}

// Fig. 14 j: every source together against each source alone, on the scene where the box hides
// part of the house from some views. The transfer uses all views in every case; only the texture
// sources change.
TEST_P(PipelineGl, FusionBeatsTheBestSingleSource) {
  const synth::SynthScene synth = MakeScene(synth::Preset::kHouseOccluded, 0.0);
  const Scene scene = synth::ToScene(synth);
  const ScenePrecomputation pre = PrecomputeScene(scene);
  const size_t k = NovelIndex(synth, "between_0_1");
  const Score all =
      ScoreRender(RenderNovel(synth, scene, pre, k), synth.world, synth.novel[k].render);
  double best_single = -1e9;
  for (int v = 0; v < int(scene.views.size()); ++v) {
    NovelViewOptions nv;
    nv.draw_sources = {v};
    const Score one =
        ScoreRender(RenderNovel(synth, scene, pre, k, nv), synth.world, synth.novel[k].render);
    std::printf("[%s] source %d alone: PSNR %.2f dB (uncovered black), coverage %.4f\n",
                render::GlBackendName(GetParam()), v, one.psnr_all, one.coverage);
    best_single = std::max(best_single, one.psnr_all);
  }
  std::printf("[%s] all sources: PSNR %.2f dB, coverage %.4f\n", render::GlBackendName(GetParam()),
              all.psnr_all, all.coverage);
  EXPECT_GT(all.psnr_all, best_single);
}

INSTANTIATE_TEST_SUITE_P(Backends, PipelineGl,
                         ::testing::Values(GlBackend::kEgl, GlBackend::kOsmesa),
                         render::testing::BackendParamName);

TEST(Pipeline, PlanCountsAndScaling) {
  const synth::SynthScene synth = MakeScene(synth::Preset::kHouseOccluded, 0.0);
  const Scene scene = synth::ToScene(synth);
  const ScenePrecomputation pre = PrecomputeScene(scene);
  const nlohmann::json seeds = SeedsOf(synth.novel[0]);
  const NovelViewPlan plan = PlanNovelView(scene, pre, seeds);
  const TriangleCounts& c = plan.plan.counts;
  EXPECT_EQ(plan.plan.width, synth.novel[0].camera.width);
  EXPECT_GT(c.drawn, 0);
  EXPECT_EQ(c.total, c.drawn + c.culled_backfacing + c.invalid);
  EXPECT_EQ(plan.plan.sources.size(), plan.transfer.views.size());
  ASSERT_EQ(plan.timing_ms.size(), 2u);

  // Half the size: every destination vertex moves to its scaled position, and each triangle's
  // homography still maps it to the same source pixel as at full size (a planar group's fill
  // passes near its corners, not through them: planar_groups.h).
  NovelViewOptions half;
  half.width = plan.plan.width / 2;
  half.height = plan.plan.height / 2;
  const NovelViewPlan scaled = PlanNovelView(scene, pre, seeds, half);
  ASSERT_EQ(scaled.plan.sources.size(), plan.plan.sources.size());
  const PlanTriangle& a = plan.plan.sources[0].triangles[0];
  const PlanTriangle& b = scaled.plan.sources[0].triangles[0];
  const double s = double(half.width) / plan.plan.width;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(b.dst[i].x(), (a.dst[i].x() + 0.5) * s - 0.5, 1e-9);
    const Eigen::Vector2d src = (b.src_from_dst * b.dst[i].homogeneous()).hnormalized();
    const Eigen::Vector2d full = (a.src_from_dst * a.dst[i].homogeneous()).hnormalized();
    EXPECT_NEAR((src - full).norm(), 0.0, 1e-6);
  }

  const nlohmann::json report = NovelViewReport(plan, {{"transfer", 1.0}, {"plan", 2.0}});
  EXPECT_EQ(report["triangles"]["drawn"], c.drawn);
  EXPECT_EQ(report["timing_ms"]["total"], 3.0);
  EXPECT_EQ(report["points"].size(), plan.transfer.points.size());
}

TEST(Pipeline, RefusalsNameTheProblem) {
  const synth::SynthScene synth = MakeScene(synth::Preset::kHouse, 0.0);
  const Scene scene = synth::ToScene(synth);
  const ScenePrecomputation pre = PrecomputeScene(scene);
  nlohmann::json seeds = SeedsOf(synth.novel[0]);
  // Too few seeds: the transfer refuses (GeometryError, HTTP 422).
  nlohmann::json few = seeds;
  few["seeds"] = nlohmann::json::array({seeds["seeds"][0], seeds["seeds"][1], seeds["seeds"][2]});
  EXPECT_THROW(PlanNovelView(scene, pre, few), GeometryError);
  // A draw source the transfer does not use.
  NovelViewOptions nv;
  nv.transfer.sources = {0, 1};
  nv.draw_sources = {2};
  try {
    PlanNovelView(scene, pre, seeds, nv);
    ADD_FAILURE() << "accepted a draw source outside the transfer's views";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("draw source 2"), std::string::npos) << e.what();
  }
  // Malformed document.
  EXPECT_THROW(PlanNovelView(scene, pre, nlohmann::json::array()), InputError);
}

}  // namespace
}  // namespace sv
