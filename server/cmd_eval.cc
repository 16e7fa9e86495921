// `sparseview eval SCENE_DIR [--sources others|adjacent] [--step N] [--fraction F] [--views 0,2]
//  [--out DIR]`: leave-one-out evaluation (core/eval): every view rendered from the others,
// scored against its own photograph over the hull of the points it shares with them, unmasked.
// Prints a line per view and a summary; with --out writes eval.json, the renders (view_K.png,
// alpha = coverage) and contact_sheet.png (render | photo | error), each atomically.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "core/codec/codec.h"
#include "core/eval/leave_one_out.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/timing.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct EvalArgs {
  std::string scene_dir;
  std::string sources = "others";
  int step = 1;
  double fraction = 0.5;
  std::uint64_t seed = 1;
  std::vector<int> views;
  std::string out;
  std::string gl = "auto";
  std::string method;
  int msaa = 4;
  int panel_width = 400;
  bool depth = false;
  bool all_triangles = false;
  double depth_tolerance = -1;
  double distrust = -1;
  double min_weight = -1;
  bool no_fill = false;
  bool no_densify = false;
  bool keep_all_points = false;
  std::string filter = "auto";
  std::string composition = "blend";
  bool no_groups = false;
  bool no_align = false;
  bool no_decals = false;
  bool no_helpers = false;
  double replan_below = -1, replan_min = -1, place_min = -1;
  float blend_power = 1.0f;
  bool interactive = false;
};

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void RunEval(const EvalArgs& a) {
  eval::LeaveOneOutOptions o;
  o.sources = eval::ParseSourceChoice(a.sources, "--sources");
  o.step = a.step;
  o.seed_fraction = a.fraction;
  o.seed = a.seed;
  o.views = a.views;
  if (!a.method.empty()) o.novel.transfer.method = ParseTransferMethod(a.method, "--method");
  if (a.msaa < 1 || a.msaa > 16)
    throw InputError("--msaa: " + std::to_string(a.msaa) + " is not in 1..16");
  o.output.render.msaa_samples = a.msaa;
  o.output.render.blend_power = a.blend_power;
  o.novel.depth = a.depth;
  o.output.render.topmost_per_source = !a.all_triangles;
  if (a.depth_tolerance >= 0) o.novel.plan.depth_tolerance_px = a.depth_tolerance;
  if (a.distrust >= 0) o.novel.plan.distrust_px = a.distrust;
  if (a.min_weight >= 0) o.novel.plan.min_weight = float(a.min_weight);
  o.output.fill_holes = !a.no_fill;
  o.novel.densify = !a.no_densify;
  o.output.render.filter = render::ParseTextureFilter(a.filter, "--filter");
  o.output.render.composition = render::ParseComposition(a.composition, "--composition");
  if (a.interactive) UseInteractiveSettings(&o.output);

  if (a.panel_width < 64 || a.panel_width > 4096)
    throw InputError("--panel-width: " + std::to_string(a.panel_width) + " is not in 64..4096");
  render::GlContextOptions gl;
  gl.backend = render::ParseGlBackend(a.gl, "--gl");
  const std::filesystem::path out(a.out);
  if (!a.out.empty()) {
    if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
      throw InputError("--out: " + a.out + " exists and is not a directory", "out");
    std::filesystem::create_directories(out);
  }

  const auto t0 = SteadyClock::now();
  const Scene scene = LoadScene(a.scene_dir);
  // Each view is rendered from the others: no mesh for the set of all views, no pair unused.
  PrecomputeOptions precompute = PrecomputeOptions::OnDemand();
  precompute.planar_groups = !a.no_groups;
  precompute.align_groups = !a.no_align;
  precompute.decal_points = !a.no_decals;
  precompute.helper_views = !a.no_helpers;
  precompute.keep_all_points = a.keep_all_points;
  if (a.replan_below >= 0) precompute.consistency.replan_below = a.replan_below;
  if (a.replan_min >= 0) precompute.consistency.replan_min = a.replan_min;
  if (a.place_min >= 0) precompute.consistency.place_min = a.place_min;
  const ScenePrecomputation pre = PrecomputeScene(scene, precompute);
  std::shared_ptr<render::GlShareGroup> group;
  try {
    group = render::GlShareGroup::Create(gl);
  } catch (const render::GlUnavailableError& e) {
    throw InputError(std::string("--gl ") + a.gl + ": no OpenGL context: " + e.what());
  }
  const auto textures = render::SceneTextures::Upload(group, scene);
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  std::fprintf(stderr, "eval: %s, %zu views, scene load and precomputation %.0f ms\n",
               a.scene_dir.c_str(), scene.views.size(), MsBetween(t0, SteadyClock::now()));

  const auto progress = [](const eval::ViewEvaluation& v, int index, int count) {
    std::string srcs = nlohmann::json(v.sources).dump();
    if (!v.error.empty()) {
      std::printf("view %d from %s: refused: %s\n", v.view, srcs.c_str(), v.error.c_str());
    } else {
      std::printf(
          "view %d from %s: PSNR %.2f dB, SSIM %.3f, coverage %.1f%%, gross %.2f%% (%d seeds of "
          "%d shared points, %d triangles drawn, %.1f ms)\n",
          v.view, srcs.c_str(), v.score.psnr_db, v.score.ssim, 100 * v.score.coverage,
          100 * v.score.gross, v.NumSeeds(), v.shared_points, v.triangles.drawn, v.request_ms);
    }
    std::fflush(stdout);
    if (isatty(fileno(stderr))) std::fprintf(stderr, "eval: %d/%d views\r", index + 1, count);
  };
  const eval::LeaveOneOutReport report =
      eval::EvaluateLeaveOneOut(scene, pre, renderer, *textures, o, progress);
  if (isatty(fileno(stderr))) std::fprintf(stderr, "\n");
  const eval::LeaveOneOutSummary& s = report.summary;
  if (s.views == 0) throw GeometryError("eval: no view could be rendered from its sources");
  std::printf(
      "leave-one-out (%s): %d views, mean PSNR %.2f dB (min %.2f), mean SSIM %.3f, coverage "
      "mean %.1f%% (min %.1f%%), gross mean %.2f%% (max %.2f%%)%s\n",
      a.sources == "adjacent"
          ? ("k-" + std::to_string(a.step) + ",k+" + std::to_string(a.step)).c_str()
          : "all others",
      s.views, s.mean_psnr_db, s.min_psnr_db, s.mean_ssim, 100 * s.mean_coverage,
      100 * s.min_coverage, 100 * s.mean_gross, 100 * s.max_gross,
      s.refused ? (", " + std::to_string(s.refused) + " refused").c_str() : "");
  if (!a.out.empty()) {
    for (const eval::ViewEvaluation& v : report.views)
      if (v.error.empty()) {
        WriteBytes(out / ("view_" + std::to_string(v.view) + ".png"), codec::EncodeImage(v.render));
        WriteFileAtomic(out / ("seeds_" + std::to_string(v.view) + ".json"),
                        v.seeds_document.dump(1) + "\n");
      }
    const cv::Mat sheet = eval::ContactSheet(scene, report, a.panel_width);
    cv::Mat bgra;
    cv::cvtColor(sheet, bgra, cv::COLOR_BGR2BGRA);
    WriteBytes(out / "contact_sheet.png", codec::EncodeImage(bgra));
    WriteFileAtomic(out / "eval.json", eval::ReportToJson(report).dump(2) + "\n");
    std::printf("wrote %s/eval.json, contact_sheet.png, the renders and their seeds\n",
                a.out.c_str());
  }
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "leave-one-out evaluation: render every view from the others and score it against its "
      "photograph (PSNR, SSIM, coverage, gross errors), unmasked");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--sources", args->sources,
                  "others (every other view) or adjacent (views k-step and k+step)")
      ->capture_default_str();
  cmd->add_option("--step", args->step, "with --sources adjacent: the distance to the sources")
      ->capture_default_str();
  cmd->add_option("--fraction", args->fraction,
                  "share of the points a view shares with its sources given as seeds")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed of the seed selection")->capture_default_str();
  cmd->add_option("--views", args->views, "views to evaluate, e.g. 0,2 (default: all)")
      ->delimiter(',');
  cmd->add_option("--out", args->out,
                  "directory for eval.json, contact_sheet.png, the renders (view_K.png) and their "
                  "seeds (seeds_K.json, for sparseview render --seeds)");
  cmd->add_option("--method", args->method,
                  "transfer method: all-seeds (default), paper, epipolar");
  auto* msaa =
      cmd->add_option("--msaa", args->msaa, "MSAA samples (1 = off)")->capture_default_str();
  cmd->add_option("--panel-width", args->panel_width, "contact sheet panel width in pixels")
      ->capture_default_str();
  cmd->add_flag("--depth", args->depth,
                "compose sources by projective depth between them, then quality (comparisons)");
  cmd->add_flag(
      "--all-triangles", args->all_triangles,
      "let every triangle of a source compete for a pixel by depth, not only its topmost");
  cmd->add_option("--depth-tolerance", args->depth_tolerance,
                  "px of parallax within which two surfaces count as one (comparisons)");
  cmd->add_option("--distrust", args->distrust,
                  "px of parallax a photo-inconsistent triangle is put back by (comparisons)");
  cmd->add_option("--min-weight", args->min_weight,
                  "leave out triangles photo-consistency weighs below this (comparisons)");
  // Switches that turn a part of the pipeline off, for comparisons.
  const struct {
    const char* name;
    bool* flag;
    const char* what;
  } switches[] = {
      {"--no-fill", &args->no_fill, "leave disocclusion holes unfilled"},
      {"--keep-all-points", &args->keep_all_points,
       "keep the points only one source shows in its mesh, placed by a neighbouring plane"},
      {"--no-densify", &args->no_densify, "do not densify among the sources of each view"},
      {"--no-groups", &args->no_groups,
       "fill every triangle by its own map, not one homography per planar group"},
      {"--no-align", &args->no_align,
       "fill planar groups by the fit to their corners, not by their planes aligned on their "
       "pixels"},
      {"--no-decals", &args->no_decals,
       "leave out the points only one source shows even where two of their edges end on one "
       "planar group"},
      {"--no-helpers", &args->no_helpers,
       "leave out the points only one source shows even where a view that is neither a source "
       "nor the rendered one shows them too"},
  };
  for (const auto& s : switches)
    cmd->add_flag(s.name, *s.flag, std::string(s.what) + " (comparisons)");
  cmd->add_option("--replan-below", args->replan_below,
                  "plane selection: own consistency below which other planes are tried "
                  "(comparisons)");
  cmd->add_option("--replan-min", args->replan_min,
                  "plane selection: consistency another plane needs to be taken (comparisons)");
  cmd->add_option("--place-min", args->place_min,
                  "plane selection: consistency a triangle with a corner the transfer cannot "
                  "place needs to be drawn on a neighbouring plane (> 1: never; comparisons)");
  cmd->add_option("--blend-power", args->blend_power,
                  "blend: weights are quality^power (1 = proportional; comparisons)")
      ->capture_default_str();
  cmd->add_option("--composition", args->composition,
                  "how sources combine: blend (default), best, priority (comparisons)")
      ->capture_default_str();
  auto* filter =
      cmd->add_option("--filter", args->filter,
                      "texture filter: auto, bilinear, trilinear, anisotropic (comparisons)")
          ->capture_default_str();
  cmd->add_flag("--interactive", args->interactive,
                "score the interactive request mode (no MSAA, bilinear; its PSNR cost)")
      ->excludes(msaa)
      ->excludes(filter);
  cmd->add_option("--gl", args->gl, "GL backend: auto (EGL, then OSMesa), egl or osmesa")
      ->capture_default_str();
  cmd->callback([args] { RunEval(*args); });
}

}  // namespace sv::cli
