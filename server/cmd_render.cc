// `sparseview render SCENE_DIR --seeds FILE|--view-spec FILE [--sources 0,2] [--size WxH]
//  --out OUT.png|.jpg [--report REPORT.json] [--overlay triangles,gaps,uncertainty,epipolar]
//  [--gl auto|egl|osmesa]`:
// the whole chain of core/pipeline on one request (transfer, plan, GL, encode), written
// atomically. The report holds the transfer report's fields, the plan's triangle counts and the
// per-stage times (scene load and precomputation included, so a user sees where the time goes).
// --view-spec: the seeds come from a view specification (core/views); the report adds its
// validity report under "view".
#include <cstdio>
#include <iostream>
#include <optional>

#include "core/codec/codec.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"
#include "core/util/timing.h"
#include "core/views/view_seeds.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct RenderArgs {
  std::string scene_dir;
  std::string seeds;
  std::string view_spec;
  std::string out;
  std::string report;
  std::vector<int> sources;
  std::string size;
  std::string overlay;
  std::string gl = "auto";
  std::string method;
  std::string composition = "blend";
  int msaa = 4;
  // Unset: codec::kDefaultJpegQuality, kInteractiveJpegQuality with --interactive.
  std::optional<int> quality;
  std::string background = "0,0,0";
  bool no_tjunctions = false;
  bool interactive = false;
  std::vector<int> draw_sources;
};

void RunRender(const RenderArgs& a) {
  const auto t0 = SteadyClock::now();
  // Options first, so that a typo costs nothing.
  NovelViewOptions nv;
  if (!a.size.empty()) {
    ParseSizeOption(a.size, &nv.width, &nv.height);
    if (nv.width < 1 || nv.height < 1 || nv.width > 16384 || nv.height > 16384)
      throw InputError("--size: " + a.size + " has a side outside 1..16384", "size");
  }
  if (!a.method.empty()) nv.transfer.method = ParseTransferMethod(a.method, "--method");
  nv.transfer.sources = a.sources;
  nv.tjunctions = !a.no_tjunctions;
  nv.draw_sources = a.draw_sources;
  NovelViewOutputOptions out_opt;
  out_opt.overlay = render::ParseOverlaySet(a.overlay, "--overlay");
  out_opt.render.composition = render::ParseComposition(a.composition, "--composition");
  if (a.msaa < 1 || a.msaa > 16)
    throw InputError("--msaa: " + std::to_string(a.msaa) + " is not in 1..16");
  out_opt.render.msaa_samples = a.msaa;
  out_opt.encode.format = codec::ImageFormatFromPath(a.out);
  if (a.quality && (*a.quality < 1 || *a.quality > 100))
    throw InputError("--quality: " + std::to_string(*a.quality) + " is not in 1..100");
  if (a.interactive) UseInteractiveSettings(&out_opt);
  out_opt.encode.jpeg_quality =
      a.quality ? *a.quality
                : (a.interactive ? kInteractiveJpegQuality : codec::kDefaultJpegQuality);
  out_opt.encode.background = codec::ParseRgb(a.background, "--background");
  render::GlContextOptions gl;
  gl.backend = render::ParseGlBackend(a.gl, "--gl");
  if (a.seeds.empty() == a.view_spec.empty())
    throw InputError(
        "give --seeds FILE (seed points) or --view-spec FILE (a view specification), "
        "one of them");
  nlohmann::json body;
  if (!a.seeds.empty()) {
    try {
      body = ParseJsonText(ReadFile(a.seeds));
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(a.seeds + ": not valid JSON: " + e.what());
    }
  }
  const Scene scene = LoadScene(a.scene_dir);
  std::optional<views::ViewRequest> view_request;
  if (!a.view_spec.empty()) view_request = ReadViewRequest(a.view_spec, scene, a.sources);
  const auto t1 = SteadyClock::now();
  const ScenePrecomputation pre = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  const auto t2 = SteadyClock::now();
  nlohmann::json view_report;
  double view_ms = 0.0;
  if (view_request) {
    const views::CalibrationCache calibrations;
    views::ViewSeeds s = views::SeedsForView({scene, pre.geometry, calibrations}, *view_request);
    body = std::move(s.document);
    view_report = std::move(s.report);
    view_ms = MsBetween(t2, SteadyClock::now());
  }
  if (!a.method.empty()) body.erase("method");  // The command line wins over the document.
  if (!a.sources.empty()) body.erase("sources");
  const NovelViewPlan plan =
      PlanNovelView(scene, pre, body, nv, a.seeds.empty() ? a.view_spec : a.seeds);
  const auto t3 = SteadyClock::now();

  std::shared_ptr<render::GlShareGroup> group;
  try {
    group = render::GlShareGroup::Create(gl);
  } catch (const render::GlUnavailableError& e) {
    throw InputError(std::string("--gl ") + a.gl + ": no OpenGL context: " + e.what());
  }
  const auto textures = render::SceneTextures::OnFirstUse(group, scene);  // The views it draws.
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  const auto t4 = SteadyClock::now();
  RenderedNovelView image = RenderNovelView(renderer, *textures, plan, out_opt);
  const auto t5 = SteadyClock::now();
  WriteFileAtomic(a.out, std::string_view(reinterpret_cast<const char*>(image.bytes.data()),
                                          image.bytes.size()));
  const auto t6 = SteadyClock::now();

  TimingList timing = {{"load", MsBetween(t0, t1)},
                       {"precompute", MsBetween(t1, t2)},
                       {"view_seeds", view_ms},
                       {"gl_setup", MsBetween(t3, t4)}};
  timing.insert(timing.end(), plan.timing_ms.begin(), plan.timing_ms.end());
  timing.insert(timing.end(), image.timing_ms.begin(), image.timing_ms.end());
  timing.push_back({"write", MsBetween(t5, t6)});
  // "total" is the request's own work (what the server does per request), the rest is set-up.
  double request_ms = 0.0;
  for (const auto& [k, v] : plan.timing_ms)
    request_ms += v;
  for (const auto& [k, v] : image.timing_ms)
    request_ms += v;
  timing.push_back({"total", request_ms});
  if (!a.report.empty()) {
    nlohmann::json report = NovelViewReport(plan, timing);
    if (view_request) report["view"] = view_report;
    report["render"] = {{"gl", context->info().platform},
                        {"gl_renderer", context->info().renderer},
                        {"composition", render::CompositionName(out_opt.render.composition)},
                        {"msaa_samples", image.stats.msaa_samples},
                        {"filter", render::TextureFilterName(image.stats.filter)},
                        {"triangles_skipped", image.stats.triangles_skipped},
                        {"format", codec::ImageFormatName(out_opt.encode.format)},
                        {"bytes", image.bytes.size()}};
    if (out_opt.overlay.gaps)
      report["render"]["overlay_gap_pixels"] = image.gap_pixels,
      report["render"]["overlay_overlap_pixels"] = image.overlap_pixels;
    WriteFileAtomic(a.report, report.dump(2) + "\n");
  }
  const TriangleCounts& c = plan.plan.counts;
  std::printf(
      "render: %dx%d from views %s (%s, %s): %d of %d triangles drawn (%d culled back-facing, %d "
      "T-junctions, %d order cycles broken); request %.1f ms (transfer %.1f, plan %.1f, draw "
      "%.1f, encode %.1f); wrote %s%s%s\n",
      plan.plan.width, plan.plan.height, nlohmann::json(plan.transfer.views).dump().c_str(),
      TransferMethodName(plan.transfer.method), context->info().platform.c_str(), c.drawn, c.total,
      c.culled_backfacing, c.tjunctions, c.order_cycles_broken, request_ms,
      plan.timing_ms[0].second, plan.timing_ms[1].second, image.timing_ms[0].second,
      image.timing_ms.back().second, a.out.c_str(), a.report.empty() ? "" : " and ",
      a.report.c_str());
  if (view_request) PrintViewReport(view_report);
  for (const std::string& w : plan.warnings)
    std::fprintf(stderr, "sparseview: warning: %s\n", w.c_str());
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "render the novel view given by seed points (transfer, plan, GL, encode)");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--seeds", args->seeds,
                  "seeds document {\"width\", \"height\", \"seeds\": [{\"id\", \"x\", \"y\"}]}");
  cmd->add_option("--view-spec", args->view_spec,
                  "instead of --seeds: a view specification (proto/view.schema.json), e.g. "
                  "{\"view\": {\"between\": [0, 1], \"t\": 0.5, \"method\": \"rectified\"}}");
  cmd->add_option("--out", args->out, "output image, .png (alpha) or .jpg/.jpeg")->required();
  cmd->add_option("--report", args->report,
                  "write the report JSON (transfer fields, triangle counts, timing_ms)");
  cmd->add_option("--sources", args->sources, "source view indices, e.g. 0,2 (default: automatic)")
      ->delimiter(',');
  cmd->add_option("--size", args->size, "output WIDTHxHEIGHT (default: the seeds document's)");
  cmd->add_option("--overlay", args->overlay,
                  "debug overlays, comma-separated: triangles, gaps, uncertainty, epipolar");
  cmd->add_option("--gl", args->gl, "GL backend: auto (EGL, then OSMesa), egl or osmesa")
      ->capture_default_str();
  cmd->add_option("--method", args->method,
                  "transfer method: all-seeds (default), paper, epipolar");
  cmd->add_option("--composition", args->composition,
                  "how sources combine: blend (default), best (per sample), priority")
      ->capture_default_str();
  auto* msaa =
      cmd->add_option("--msaa", args->msaa, "MSAA samples (1 = off)")->capture_default_str();
  cmd->add_option("--quality", args->quality,
                  "JPEG quality 1..100 (default " + std::to_string(codec::kDefaultJpegQuality) +
                      ", " + std::to_string(kInteractiveJpegQuality) + " with --interactive)");
  cmd->add_flag("--interactive", args->interactive,
                "the fast settings of a frame shown while the user moves: no MSAA, bilinear "
                "texture lookups, JPEG quality " +
                    std::to_string(kInteractiveJpegQuality))
      ->excludes(msaa);
  cmd->add_option("--background", args->background,
                  "JPEG background for uncovered pixels: r,g,b or #rrggbb")
      ->capture_default_str();
  cmd->add_flag("--no-tjunctions", args->no_tjunctions, "skip T-junction recovery (comparisons)");
  cmd->add_option("--draw-sources", args->draw_sources,
                  "draw only these of the views the transfer uses, e.g. 0 (one source's triangles, "
                  "with --overlay triangles; comparisons)")
      ->delimiter(',');
  cmd->callback([args] { RunRender(*args); });
}

}  // namespace sv::cli
