// Leave-one-out evaluation of a scene (`sparseview eval`; the project's quality figures come from
// it): every view that can be rendered from the others is, and the render is compared with that
// view's own photograph (image_metrics.h: PSNR, SSIM, coverage and gross-error share over the
// hull of the points it shares with the sources, nothing masked).
//
// What view k may use: only its sources. The seeds are a seeded `seed_fraction` of the points k
// shares with them (points that at least two sources see, so that they can be transferred; with
// adjacent sources, both), given at their positions in k, as a user picking points in a real view
// would (paper section 6, method 3). Everything else about k - its image, its other points, its
// pairs with the sources - takes no part: the transfer, the meshes, photo-consistency and
// densification are computed among the sources only (the pipeline keys them by the set of views a
// request uses).
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/eval/image_metrics.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"

namespace sv::eval {

enum class SourceChoice {
  kOthers,    // Every other view.
  kAdjacent,  // Views k - step and k + step (views at the ends are skipped).
};
// "others" | "adjacent"; InputError naming `field` otherwise.
SourceChoice ParseSourceChoice(const std::string& text, const std::string& field = "--sources");

struct LeaveOneOutOptions {
  SourceChoice sources = SourceChoice::kOthers;
  int step = 1;                // kAdjacent: k - step and k + step.
  double seed_fraction = 0.5;  // Of the points k shares with its sources.
  int min_seeds = 8;           // At least this many seeds (all shared points when fewer).
  std::uint64_t seed = 1;      // Seed selection: view k uses seed + k.
  int gross_grey = kDefaultGrossGrey;
  std::vector<int> views;  // Views to evaluate; empty = every view that has its sources.
  NovelViewOptions novel;  // Transfer method etc.; sources are set per view.
  NovelViewOutputOptions output;
};

struct ViewEvaluation {
  int view = -1;
  std::vector<int> sources;
  int shared_points = 0;          // Points of the view that its sources can transfer.
  nlohmann::json seeds_document;  // The seeds it was rendered from (`sparseview render --seeds`).
  int NumSeeds() const {
    return seeds_document.contains("seeds") ? int(seeds_document["seeds"].size()) : 0;
  }
  ImageScore score;
  TriangleCounts triangles;
  double request_ms = 0.0;  // transfer + plan + draw + readback.
  std::string error;        // Non-empty: the request was refused (the message); not scored.
  std::vector<std::string> warnings;
  cv::Mat render;  // CV_8UC4 as drawn.
  cv::Mat hull;    // CV_8U mask of the scored region.
};

struct LeaveOneOutSummary {
  int views = 0;    // Scored views.
  int refused = 0;  // Views whose request was refused.
  double mean_psnr_db = 0.0, min_psnr_db = 0.0;
  double mean_ssim = 0.0;
  double mean_coverage = 0.0, min_coverage = 0.0;
  double mean_gross = 0.0, max_gross = 0.0;
};

struct LeaveOneOutReport {
  std::string scene;
  LeaveOneOutOptions options;
  std::vector<ViewEvaluation> views;
  LeaveOneOutSummary summary;
};

// The seeds document of view `view` rendered from `sources` (as described above), with `view`
// withheld; `shared` gets the number of points the sources can transfer. InputError when fewer than 3 are shared.
nlohmann::json LeaveOneOutSeeds(const Scene& scene, int view, const std::vector<int>& sources,
                                double fraction, int min_seeds, std::uint64_t seed,
                                int* shared = nullptr);

// The sources of `view` under `options`, or empty when it has none (an end view with kAdjacent).
std::vector<int> LeaveOneOutSources(int num_views, int view, const LeaveOneOutOptions& options);

// CV_8U mask of the region view `view` is scored over when rendered from `sources`: the hull of
// the points it shares with them (what EvaluateLeaveOneOut scores; benchmarks score the same).
cv::Mat LeaveOneOutHull(const Scene& scene, int view, const std::vector<int>& sources);

using ProgressFn = std::function<void(const ViewEvaluation& done, int index, int count)>;

// Renders and scores every chosen view. A refused request (GeometryError: too few seeds, a
// degenerate configuration) is recorded in ViewEvaluation::error and the rest goes on; InputError
// for options that make no sense (a view that does not exist, a fraction outside (0, 1]).
LeaveOneOutReport EvaluateLeaveOneOut(const Scene& scene, const ScenePrecomputation& pre,
                                      render::Renderer& renderer,
                                      const render::SceneTextures& textures,
                                      const LeaveOneOutOptions& options,
                                      const ProgressFn& progress = {});

// {"format": "sparseview-eval", "scene", "sources", "seed_fraction", "views": [{"view",
// "sources", "seeds", "psnr_db", "ssim", "coverage", "gross", ...}], "summary": {...}}.
nlohmann::json ReportToJson(const LeaveOneOutReport& report);

// One row per scored view: render (holes checkered) | truth | error heat map, each panel scaled
// to `panel_width` pixels wide, with the view's figures written above it; BGR.
cv::Mat ContactSheet(const Scene& scene, const LeaveOneOutReport& report, int panel_width = 400);

}  // namespace sv::eval
