#include "core/pipeline/render_novel_view.h"

#include <algorithm>
#include <cmath>

#include "core/util/timing.h"

namespace sv {
namespace {

// Seeds-document pixels -> output pixels (the plan may have been scaled, ScalePlan).
Eigen::Matrix3d OutputFromDocument(const NovelViewPlan& p) {
  return ScaledFromOriginal(p.transfer.width, p.transfer.height, p.plan.width, p.plan.height);
}
Eigen::Vector2d ToOutput(const NovelViewPlan& p, const Eigen::Vector2d& x) {
  return (OutputFromDocument(p) * x.homogeneous()).hnormalized();
}

void DrawOverlays(cv::Mat& bgra, render::Renderer& renderer, const NovelViewPlan& p,
                  const render::OverlaySet& set, RenderedNovelView* out) {
  if (set.gaps) {
    const std::vector<cv::Mat> counts = renderer.CoverageCounts(p.plan);
    const cv::Mat reference = render::UnionCoverage(counts);
    for (const cv::Mat& c : counts) {
      const auto [gaps, overlaps] = render::PaintGapsAndOverlaps(bgra, c, reference);
      out->gap_pixels += gaps;
      out->overlap_pixels += overlaps;
    }
  }
  if (set.triangles) render::DrawTriangleWireframe(bgra, p.plan);
  if (set.uncertainty) {
    std::vector<render::UncertaintyPolygon> polygons;
    for (const TransferredPoint& q : p.transfer.points) {
      if (!q.valid) continue;
      render::UncertaintyPolygon poly;
      for (const Candidate& c : q.candidates)
        if (c.kept) poly.candidates_in_novel.push_back(ToOutput(p, c.x));
      poly.chosen_in_novel = ToOutput(p, q.x);
      polygons.push_back(std::move(poly));
    }
    render::DrawUncertaintyPolygons(bgra, polygons);
  }
  if (set.epipolar && !p.transfer.sources.empty()) {
    // Epipolar lines in the novel view of eight seeds spread over the list, from the first
    // source: they all pass through that source's epipole (the image of its centre).
    const SourceLink& link = p.transfer.sources.front();
    std::vector<const TransferredPoint*> seeds;
    for (const TransferredPoint& q : p.transfer.points)
      if (q.valid && q.seed) seeds.push_back(&q);
    const Eigen::Matrix3d line_map = OutputFromDocument(p).inverse().transpose();
    std::vector<render::EpipolarLine> lines;
    const size_t step = std::max<size_t>(1, seeds.size() / 8);
    for (size_t i = 0; i < seeds.size() && lines.size() < 8; i += step) {
      // The line of x_novel through the source epipole: e_novel x x_novel.
      const Eigen::Vector3d l =
          link.epipole_in_novel.cross(Eigen::Vector3d(seeds[i]->x.x(), seeds[i]->x.y(), 1.0));
      lines.push_back({line_map * l, ToOutput(p, seeds[i]->x)});
    }
    render::DrawEpipolarLines(bgra, lines);
  }
}

}  // namespace

void UseInteractiveSettings(NovelViewOutputOptions* options) {
  options->render.msaa_samples = 1;
  options->render.filter = render::TextureFilter::kBilinear;
}

RenderedNovelView RenderNovelView(render::Renderer& renderer, const render::SceneTextures& textures,
                                  const NovelViewPlan& plan,
                                  const NovelViewOutputOptions& options) {
  RenderedNovelView out;
  render::RenderOptions ro = options.render;
  // The fill prefers the farther side of a hole only by real depth keys; without them the
  // depth buffer holds quality ranks, not worth its readback (1-3 ms at 768x576 on llvmpipe).
  bool has_depth = false;
  for (const SourcePlan& src : plan.plan.sources)
    for (const PlanTriangle& t : src.triangles)
      has_depth = has_depth || t.has_depth;
  ro.read_depth = ro.read_depth || (options.fill_holes && has_depth);
  render::RenderResult r = renderer.Render(plan.plan, textures, ro);
  out.stats = r.stats;
  out.timing_ms.push_back({"draw", r.timing.vertices_ms + r.timing.draw_ms});
  out.timing_ms.push_back({"readback", r.timing.readback_ms});
  out.bgra = std::move(r.bgra);
  if (options.fill_holes) {
    const auto t0 = SteadyClock::now();
    out.filled_pixels = render::FillHoles(out.bgra, r.depth, options.hole_fill);
    out.timing_ms.push_back({"fill", MsSince(t0)});
  }
  if (options.overlay.any()) {
    const auto t0 = SteadyClock::now();
    DrawOverlays(out.bgra, renderer, plan, options.overlay, &out);
    out.timing_ms.push_back({"overlay", MsSince(t0)});
  }
  if (options.encode_image) {
    const auto t0 = SteadyClock::now();
    out.bytes = codec::EncodeImage(out.bgra, options.encode);
    out.timing_ms.push_back({"encode", MsSince(t0)});
  }
  return out;
}

}  // namespace sv
