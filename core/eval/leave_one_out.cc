#include "core/eval/leave_one_out.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/util/error.h"
#include "core/util/timing.h"

namespace sv::eval {

SourceChoice ParseSourceChoice(const std::string& text, const std::string& field) {
  if (text == "others") return SourceChoice::kOthers;
  if (text == "adjacent") return SourceChoice::kAdjacent;
  throw InputError(field + ": '" + text + "' is not one of others, adjacent", field);
}

std::vector<int> LeaveOneOutSources(int num_views, int view, const LeaveOneOutOptions& options) {
  std::vector<int> sources;
  if (options.sources == SourceChoice::kAdjacent) {
    if (view - options.step >= 0 && view + options.step < num_views)
      sources = {view - options.step, view + options.step};
  } else {
    for (int v = 0; v < num_views; ++v)
      if (v != view) sources.push_back(v);
  }
  return sources;
}

nlohmann::json LeaveOneOutSeeds(const Scene& scene, int view, const std::vector<int>& sources,
                                double fraction, int min_seeds, std::uint64_t seed, int* shared) {
  const SceneView& target = scene.views.at(size_t(view));
  // Transferable: seen by two sources at least (by every source when there are two).
  const int need = std::min<int>(2, int(sources.size()));
  std::vector<ViewPoint> pool;
  for (const ViewPoint& p : target.points) {
    int seen = 0;
    for (int s : sources)
      seen += scene.views[size_t(s)].FindPoint(p.id).has_value();
    if (seen >= need) pool.push_back(p);
  }
  if (shared) *shared = int(pool.size());
  if (pool.size() < 3)
    throw GeometryError("view " + std::to_string(view) + " shares " + std::to_string(pool.size()) +
                        " points with its sources " + nlohmann::json(sources).dump() +
                        "; it cannot be evaluated");
  std::sort(pool.begin(), pool.end(),
            [](const ViewPoint& a, const ViewPoint& b) { return a.id < b.id; });
  std::mt19937_64 rng(seed);
  std::shuffle(pool.begin(), pool.end(), rng);
  const size_t n =
      std::min(pool.size(), std::max<size_t>(size_t(std::max(0, min_seeds)),
                                             size_t(std::lround(fraction * pool.size()))));
  pool.resize(n);
  std::sort(pool.begin(), pool.end(),
            [](const ViewPoint& a, const ViewPoint& b) { return a.id < b.id; });
  nlohmann::json seeds = nlohmann::json::array();
  for (const ViewPoint& p : pool)
    seeds.push_back({{"id", p.id}, {"x", p.x}, {"y", p.y}});
  // Withheld: its own points take no part (they would place the points only one source shows).
  return {
      {"width", target.width}, {"height", target.height}, {"seeds", seeds}, {"withhold", {view}}};
}

namespace {

// The hull of the points `view` shares with its sources (the region a render should cover).
cv::Mat SharedHull(const Scene& scene, int view, const std::vector<int>& sources) {
  const SceneView& target = scene.views[size_t(view)];
  const int need = std::min<int>(2, int(sources.size()));
  std::vector<Eigen::Vector2d> xs;
  for (const ViewPoint& p : target.points) {
    int seen = 0;
    for (int s : sources)
      seen += scene.views[size_t(s)].FindPoint(p.id).has_value();
    if (seen >= need) xs.emplace_back(p.x, p.y);
  }
  return HullMask(xs, target.width, target.height);
}

void Summarize(LeaveOneOutReport* r) {
  LeaveOneOutSummary& s = r->summary;
  s = {};
  bool first = true;
  for (const ViewEvaluation& v : r->views) {
    if (!v.error.empty()) {
      ++s.refused;
      continue;
    }
    ++s.views;
    const ImageScore& q = v.score;
    s.mean_psnr_db += q.psnr_db;
    s.mean_ssim += q.ssim;
    s.mean_coverage += q.coverage;
    s.mean_gross += q.gross;
    s.min_psnr_db = first ? q.psnr_db : std::min(s.min_psnr_db, q.psnr_db);
    s.min_coverage = first ? q.coverage : std::min(s.min_coverage, q.coverage);
    s.max_gross = first ? q.gross : std::max(s.max_gross, q.gross);
    first = false;
  }
  if (s.views > 0) {
    s.mean_psnr_db /= s.views;
    s.mean_ssim /= s.views;
    s.mean_coverage /= s.views;
    s.mean_gross /= s.views;
  }
}

}  // namespace

LeaveOneOutReport EvaluateLeaveOneOut(const Scene& scene, const ScenePrecomputation& pre,
                                      render::Renderer& renderer,
                                      const render::SceneTextures& textures,
                                      const LeaveOneOutOptions& options,
                                      const ProgressFn& progress) {
  const int n = int(scene.views.size());
  if (!(options.seed_fraction > 0.0 && options.seed_fraction <= 1.0))
    throw InputError("--fraction " + FormatValue(options.seed_fraction) + " is not in (0, 1]",
                     "fraction");
  if (options.step < 1) throw InputError("--step " + std::to_string(options.step) + " is not >= 1");
  std::vector<int> views = options.views;
  for (int v : views)
    if (v < 0 || v >= n)
      throw InputError("--views: " + std::to_string(v) + " is not a view (the scene has views 0.." +
                           std::to_string(n - 1) + ")",
                       "views");
  if (views.empty())
    for (int v = 0; v < n; ++v)
      if (!LeaveOneOutSources(n, v, options).empty()) views.push_back(v);
  LeaveOneOutReport report;
  report.scene = scene.name;
  report.options = options;
  int index = 0;
  for (const int k : views) {
    ViewEvaluation e;
    e.view = k;
    e.sources = LeaveOneOutSources(n, k, options);
    if (e.sources.empty()) {
      e.error = "view " + std::to_string(k) + " has no view on both sides at step " +
                std::to_string(options.step);
    } else {
      try {
        e.seeds_document =
            LeaveOneOutSeeds(scene, k, e.sources, options.seed_fraction, options.min_seeds,
                             options.seed + std::uint64_t(k), &e.shared_points);
        NovelViewOptions nv = options.novel;
        nv.transfer.sources = e.sources;
        nv.width = nv.height = 0;
        const NovelViewPlan plan =
            PlanNovelView(scene, pre, e.seeds_document, nv, "view " + std::to_string(k) + " seeds");
        NovelViewOutputOptions out = options.output;
        out.encode_image = false;
        out.overlay = {};
        RenderedNovelView image = RenderNovelView(renderer, textures, plan, out);
        e.triangles = plan.plan.counts;
        e.warnings = plan.warnings;
        for (const auto& [stage, ms] : plan.timing_ms)
          e.request_ms += ms;
        for (const auto& [stage, ms] : image.timing_ms)
          e.request_ms += ms;
        e.render = image.bgra;
        e.hull = SharedHull(scene, k, e.sources);
        e.score = ScoreImage(e.render, scene.views[size_t(k)].pixels, e.hull, options.gross_grey);
      } catch (const GeometryError& err) {
        e.error = err.what();
      }
    }
    report.views.push_back(std::move(e));
    if (progress) progress(report.views.back(), index, int(views.size()));
    ++index;
  }
  Summarize(&report);
  return report;
}

cv::Mat LeaveOneOutHull(const Scene& scene, int view, const std::vector<int>& sources) {
  return SharedHull(scene, view, sources);
}

nlohmann::json ReportToJson(const LeaveOneOutReport& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const ViewEvaluation& v : r.views) {
    nlohmann::json j = {{"view", v.view}, {"sources", v.sources}};
    if (!v.error.empty()) {
      j["error"] = v.error;
    } else {
      j.update({{"shared_points", v.shared_points},
                {"seeds", v.NumSeeds()},
                {"psnr_db", v.score.psnr_db},
                {"ssim", v.score.ssim},
                {"coverage", v.score.coverage},
                {"gross", v.score.gross},
                {"mean_abs_grey", v.score.mean_abs_grey},
                {"hull_px", v.score.hull_px},
                {"request_ms", v.request_ms},
                {"triangles", TriangleCountsToJson(v.triangles)},
                {"warnings", v.warnings}});
    }
    views.push_back(std::move(j));
  }
  const LeaveOneOutSummary& s = r.summary;
  return {{"format", "sparseview-eval"},
          {"version", 1},
          {"scene", r.scene},
          {"sources", r.options.sources == SourceChoice::kAdjacent ? "adjacent" : "others"},
          {"step", r.options.step},
          {"seed_fraction", r.options.seed_fraction},
          {"gross_grey", r.options.gross_grey},
          {"views", views},
          {"summary",
           {{"views", s.views},
            {"refused", s.refused},
            {"mean_psnr_db", s.mean_psnr_db},
            {"min_psnr_db", s.min_psnr_db},
            {"mean_ssim", s.mean_ssim},
            {"mean_coverage", s.mean_coverage},
            {"min_coverage", s.min_coverage},
            {"mean_gross", s.mean_gross},
            {"max_gross", s.max_gross}}}};
}

cv::Mat ContactSheet(const Scene& scene, const LeaveOneOutReport& report, int panel_width) {
  std::vector<cv::Mat> rows;
  const int band = 26;
  for (const ViewEvaluation& v : report.views) {
    if (!v.error.empty()) continue;
    const cv::Mat& truth = scene.views[size_t(v.view)].pixels;
    cv::Mat truth_bgr;
    if (truth.channels() == 1) {
      cv::cvtColor(truth, truth_bgr, cv::COLOR_GRAY2BGR);
    } else {
      truth_bgr = truth;
    }
    const double s = double(panel_width) / truth.cols;
    const cv::Size size(panel_width, std::max(1, int(std::lround(truth.rows * s))));
    std::vector<cv::Mat> panels = {DisplayRender(v.render), truth_bgr,
                                   ErrorImage(v.render, truth, v.hull)};
    for (cv::Mat& p : panels)
      cv::resize(p, p, size, 0, 0, cv::INTER_AREA);
    cv::Mat row;
    cv::hconcat(panels, row);
    cv::Mat labelled(row.rows + band, row.cols, CV_8UC3, cv::Scalar(40, 40, 40));
    row.copyTo(labelled(cv::Rect(0, band, row.cols, row.rows)));
    char text[256];
    std::string srcs;
    for (size_t i = 0; i < v.sources.size(); ++i)
      srcs += (i ? "," : "") + std::to_string(v.sources[i]);
    std::snprintf(text, sizeof(text),
                  "view %d from %s: PSNR %.2f dB  SSIM %.3f  coverage %.1f%%  gross %.2f%%   "
                  "(render | photo | error x3)",
                  v.view, srcs.c_str(), v.score.psnr_db, v.score.ssim, 100 * v.score.coverage,
                  100 * v.score.gross);
    cv::putText(labelled, text, {6, band - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    rows.push_back(labelled);
  }
  if (rows.empty()) return {};
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  return sheet;
}

}  // namespace sv::eval
