// Speed against error (issue 17; run through bench/speed_vs_error.sh): every transfer method and
// render setting of sparseview and its peers on the same leave-one-out request, timed over
// repeated requests in one process and scored against ground truth, one JSON row each.
//
// The request: view K of a scene (default the middle one) rendered from the other views, seeded
// by half of the points it shares with them exactly as `sparseview eval` seeds it
// (eval::LeaveOneOutSeeds), scored like `sparseview eval` (eval::ScoreImage over the hull of the
// shared points, nothing masked). The point-transfer error is that of the held-out shared points
// (those that are not seeds) against their exact projection (synthetic: groundtruth.json) or
// their measured position (real data).
//
// Rows:
//  * "render <method>": the whole request chain (PlanNovelView + RenderNovelView, no encoding)
//    for the transfer methods all-seeds, paper, epipolar intersection and resection DLT, and the
//    settings still / interactive, densified or not, 1..N sources drawn, 768x576 / 1920x1080.
//    Interactive: the interactive request mode (UseInteractiveSettings: no MSAA, bilinear).
//  * "transfer <method>" and "oracle (true cameras)": the transfer alone (sv::Transfer, or the
//    oracle: triangulate with the true cameras, project with the true novel camera).
//  * Peers on the same plan and image: "opencv piecewise-affine" (cv::warpAffine of each of one
//    source's plan triangles onto its transferred corners, in the plan's painter's order) and
//    "global homography" (one homography per source fitted to all seeds, the best-fitting
//    source warped with cv::warpPerspective).
// Every render of a scene is scored at one size, the smallest of the photograph's and the output
// sizes (768x576 for the 768x576 synthetic views and the 1024x768 Merton photographs), each
// image resampled to it with INTER_AREA: the rows of a scene are comparable, and a 1920x1080
// request is scored on what it draws, not on detail the photograph does not have.
//
//   build/bin/sv_speed_vs_error --scene LABEL=SCENE_DIR [--truth LABEL=PATH] [--view LABEL=K]
//       [--runs 15] [--quick] [--gl auto] --out rows.json
// PATH: a groundtruth.json (sparseview synth; default SCENE_DIR/groundtruth.json when present)
// or an Oxford VGG directory (its 2D/00N.P cameras). Progress goes to stderr.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/opencv_peer.h"
#include "core/eval/image_metrics.h"
#include "core/eval/leave_one_out.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/transfer/eval/evaluation.h"
#include "core/transfer/seeds.h"
#include "core/transfer/transfer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/timing.h"

namespace {

using namespace sv;
using nlohmann::json;

// What is true about a scene beyond its files: cameras and exact projections, when known.
struct Truth {
  std::string kind = "measured";  // "synthetic" (groundtruth.json), "vgg" (P files), "measured"
  std::vector<Matrix34d> P;       // Per view; empty when unknown.
  std::vector<std::map<PointId, Eigen::Vector2d>> exact;  // Per view; empty: use the measured.
};

Matrix34d MatrixFromJson(const json& j, const std::string& where) {
  Matrix34d P;
  if (!j.is_array() || j.size() != 3) throw InputError(where + ": P is not a 3x4 array");
  for (int r = 0; r < 3; ++r) {
    if (!j[r].is_array() || j[r].size() != 4) throw InputError(where + ": P is not a 3x4 array");
    for (int c = 0; c < 4; ++c)
      P(r, c) = j[r][c].get<double>();
  }
  return P;
}

Truth LoadTruth(const std::filesystem::path& path, size_t num_views) {
  Truth t;
  if (std::filesystem::is_directory(path)) {
    t.kind = "vgg";
    t.P = eval::LoadVggEvaluationSet(path).P_true;
  } else {
    std::ifstream in(path);
    if (!in) throw InputError(path.string() + ": cannot be read");
    const json g = json::parse(in, nullptr, false);
    if (g.is_discarded() || !g.contains("views"))
      throw InputError(path.string() + ": not a sparseview-synth groundtruth.json");
    t.kind = "synthetic";
    for (const json& v : g["views"]) {
      t.P.push_back(MatrixFromJson(v.at("camera").at("P"), path.string()));
      std::map<PointId, Eigen::Vector2d> ex;
      for (const json& p : v.at("points_exact"))
        ex[p.at("id").get<PointId>()] = {p.at("x").get<double>(), p.at("y").get<double>()};
      t.exact.push_back(std::move(ex));
    }
  }
  if (t.P.size() != num_views)
    throw InputError(path.string() + ": " + std::to_string(t.P.size()) +
                     " cameras for a scene of " + std::to_string(num_views) + " views");
  return t;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t lo = size_t(std::floor(pos)), hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

// Wall and process CPU time (every thread: llvmpipe draws on its own) of one request. Under load
// from other processes the wall time grows, the CPU time much less.
struct Stopwatch {
  SteadyClock::time_point wall = SteadyClock::now();
  std::clock_t cpu = std::clock();
};

struct Times {
  std::vector<double> wall, cpu;
  void Add(const Stopwatch& w) {
    wall.push_back(MsSince(w.wall));
    cpu.push_back(1000.0 * double(std::clock() - w.cpu) / CLOCKS_PER_SEC);
  }
};

// One leave-one-out request and everything it is scored against.
struct Case {
  std::string label;
  Scene scene;
  Truth truth;
  int view = -1;
  std::vector<int> sources;  // Best-fitting (global homography) first.
  json seeds;
  SeedsDocument doc;
  std::vector<PointId> held_out;                // Shared with the sources, not seeds.
  std::map<PointId, Eigen::Vector2d> truth_px;  // Their true position in the view.
  cv::Mat hull;                                 // The scored region (native size).
  cv::Mat score_truth, score_hull;              // Photograph and hull at the score size.
  std::vector<cv::Mat> bgra;                    // Source images as BGRA (the peers' textures).
  int shared = 0;
};

// Point-transfer error statistics of positions (nullopt = not placed) of the held-out points.
struct PointErrors {
  double median = 0, p90 = 0;
  int scored = 0, placed = 0;
};

template <typename PositionFn>
PointErrors ScorePoints(const Case& c, PositionFn position) {
  std::vector<double> e;
  PointErrors r;
  for (PointId id : c.held_out) {
    ++r.scored;
    if (const std::optional<Eigen::Vector2d> x = position(id)) {
      ++r.placed;
      e.push_back((*x - c.truth_px.at(id)).norm());
    }
  }
  r.median = Percentile(e, 0.5);
  r.p90 = Percentile(e, 0.9);
  return r;
}

PointErrors ScoreTransfer(const Case& c, const TransferResult& t) {
  return ScorePoints(c, [&](PointId id) -> std::optional<Eigen::Vector2d> {
    const TransferredPoint* p = t.Find(id);
    if (p && p->valid) return p->x;
    return std::nullopt;
  });
}

// Homographies src -> novel (document pixels) fitted by least squares to all seeds each source
// sees, with their RMS residual.
struct SourceHomography {
  int view = -1;
  cv::Mat H;  // CV_64F 3x3; empty when the source sees fewer than 4 seeds.
  double rms_px = 1e300;
};

std::vector<SourceHomography> FitHomographies(const Case& c) {
  std::vector<SourceHomography> out;
  for (int s : c.sources) {
    SourceHomography h;
    h.view = s;
    std::vector<cv::Point2d> a, b;
    const SceneView& v = c.scene.views[size_t(s)];
    for (const Seed& seed : c.doc.seeds)
      if (const auto i = v.FindPoint(seed.id)) {
        a.emplace_back(v.points[*i].x, v.points[*i].y);
        b.emplace_back(seed.x, seed.y);
      }
    if (a.size() >= 4) {
      h.H = cv::findHomography(a, b, 0);
      if (!h.H.empty()) {
        std::vector<cv::Point2d> m;
        cv::perspectiveTransform(a, m, h.H);
        double ss = 0;
        for (size_t k = 0; k < a.size(); ++k)
          ss += (m[k].x - b[k].x) * (m[k].x - b[k].x) + (m[k].y - b[k].y) * (m[k].y - b[k].y);
        h.rms_px = std::sqrt(ss / double(a.size()));
      }
    }
    out.push_back(h);
  }
  return out;
}

// Every render of a case is scored at the case's score size (see the header): the photograph
// and the hull resampled to it once (MakeCase), the render here. Uncovered pixels are
// (0, 0, 0, 0), so an area average of the render is premultiplied: divided by its alpha.
eval::ImageScore ScoreRender(const Case& c, const cv::Mat& render_bgra) {
  if (render_bgra.size() == c.score_truth.size())
    return eval::ScoreImage(render_bgra, c.score_truth, c.score_hull);
  cv::Mat small;
  cv::resize(render_bgra, small, c.score_truth.size(), 0, 0, cv::INTER_AREA);
  for (int y = 0; y < small.rows; ++y)
    for (auto *p = small.ptr<cv::Vec4b>(y), *e = p + small.cols; p != e; ++p) {
      const int a = (*p)[3];
      if (a == 0) continue;
      for (int k = 0; k < 3; ++k)
        (*p)[k] = cv::saturate_cast<uchar>((*p)[k] * 255.0 / a);
      (*p)[3] = a >= 128 ? 255 : 0;
    }
  return eval::ScoreImage(small, c.score_truth, c.score_hull);
}

// A render setting of the request chain.
struct Setting {
  std::string method;  // Row method name.
  TransferMethod transfer = TransferMethod::kAllSeeds;
  bool refine = true;
  bool interactive = false;
  bool densify = true;
  int sources_drawn = 0;  // 0 = all.
  int width = 768, height = 576;
};

// The interactive setting: the interactive request mode of issue 16 (`"interactive": true`,
// render/eval --interactive: no MSAA, bilinear lookups).
void ApplyInteractive(bool interactive, NovelViewOutputOptions* out) {
  if (interactive) UseInteractiveSettings(out);
}
const char* kInteractiveName = "interactive";

std::string Size(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

std::string ConfigName(const Setting& s, int all_sources) {
  const int n = s.sources_drawn > 0 ? s.sources_drawn : all_sources;
  return std::string(s.interactive ? kInteractiveName : "still (MSAA 4)") + ", " +
         (s.densify ? "densified" : "not densified") + ", " + std::to_string(n) + " source" +
         (n > 1 ? "s" : "") + ", " + Size(s.width, s.height);
}

struct Runner {
  render::Renderer* renderer = nullptr;
  int runs = 15;
  json rows = json::array();

  static json Timing(const Times& t) {
    return {{"ms_p50", Percentile(t.wall, 0.5)},
            {"ms_p90", Percentile(t.wall, 0.9)},
            {"cpu_ms_p50", Percentile(t.cpu, 0.5)}};
  }

  void Add(json row) {
    std::fprintf(stderr, "  %-34s %-58s %8.2f ms", row["method"].get<std::string>().c_str(),
                 row["config"].get<std::string>().c_str(), row["ms_p50"].get<double>());
    if (row.contains("psnr_db")) std::fprintf(stderr, "  %6.2f dB", row["psnr_db"].get<double>());
    std::fprintf(stderr, "  %8.3f px\n", row["error_px_median"].get<double>());
    rows.push_back(std::move(row));
  }

  static void PutPoints(json* row, const PointErrors& e) {
    (*row)["error_px_median"] = e.median;
    (*row)["error_px_p90"] = e.p90;
    (*row)["points_scored"] = e.scored;
    (*row)["points_placed"] = e.placed;
  }
  static void PutImage(json* row, const eval::ImageScore& s) {
    (*row)["psnr_db"] = s.psnr_db;
    (*row)["coverage"] = s.coverage;
    (*row)["ssim"] = s.ssim;
    (*row)["gross"] = s.gross;
  }

  // The whole request chain under `s`; returns the last plan (the peers reuse it).
  NovelViewPlan Render(const Case& c, const ScenePrecomputation& pre,
                       const render::SceneTextures& textures, const Setting& s) {
    NovelViewOptions nv;
    nv.transfer.method = s.transfer;
    nv.transfer.refine = s.refine;
    nv.transfer.sources = c.sources;
    std::sort(nv.transfer.sources.begin(), nv.transfer.sources.end());
    nv.densify = s.densify;
    nv.width = s.width;
    nv.height = s.height;
    if (s.sources_drawn > 0)
      nv.draw_sources.assign(c.sources.begin(), c.sources.begin() + s.sources_drawn);
    NovelViewOutputOptions out;
    out.encode_image = false;
    ApplyInteractive(s.interactive, &out);
    Times ms;
    std::map<std::string, std::vector<double>> stages;
    std::optional<NovelViewPlan> plan;
    RenderedNovelView image;
    for (int r = 0; r <= runs; ++r) {  // The first request warms the caches (densify, meshes).
      const Stopwatch sw;
      plan = PlanNovelView(c.scene, pre, c.seeds, nv, c.label + " seeds");
      image = RenderNovelView(*renderer, textures, *plan, out);
      if (r == 0) continue;
      ms.Add(sw);
      for (const auto& [k, v] : plan->timing_ms)
        stages[k].push_back(v);
      for (const auto& [k, v] : image.timing_ms)
        stages[k].push_back(v);
    }
    json row = {{"scene", c.label},
                {"method", s.method},
                {"config", ConfigName(s, int(c.sources.size()))},
                {"kind", "render"},
                {"runs", runs}};
    row.update(Timing(ms));
    json st = json::object();
    for (const auto& [k, v] : stages)
      st[k] = Percentile(v, 0.5);
    row["stage_ms_p50"] = st;
    row["triangles_drawn"] = plan->plan.counts.drawn;
    PutImage(&row, ScoreRender(c, image.bgra));
    PutPoints(&row, ScoreTransfer(c, plan->transfer));
    Add(std::move(row));
    return std::move(*plan);
  }

  // Peer: one cv::warpAffine per triangle of one source's plan, onto its transferred corners.
  void PiecewiseAffine(const Case& c, const ScenePrecomputation& pre, const Setting& s,
                       int source) {
    NovelViewOptions nv;
    nv.transfer.sources = c.sources;
    std::sort(nv.transfer.sources.begin(), nv.transfer.sources.end());
    nv.densify = s.densify;
    nv.width = s.width;
    nv.height = s.height;
    nv.draw_sources = {source};
    const int si = int(std::find(c.sources.begin(), c.sources.end(), source) - c.sources.begin());
    const cv::Mat& tex = c.bgra[size_t(si)];
    Times ms;
    cv::Mat out;
    std::optional<NovelViewPlan> plan;
    int warped = 0;
    for (int r = 0; r <= runs; ++r) {
      const Stopwatch sw;
      plan = PlanNovelView(c.scene, pre, c.seeds, nv, c.label + " seeds");
      out = cv::Mat(s.height, s.width, CV_8UC4, cv::Scalar::all(0));
      warped = 0;
      for (const SourcePlan& sp : plan->plan.sources)
        if (sp.view == source) warped += bench::PiecewiseAffineWarp(sp, tex, out);
      if (r > 0) ms.Add(sw);
    }
    json row = {{"scene", c.label},
                {"method", "opencv piecewise-affine"},
                {"config", "1 source (view " + std::to_string(source) + "), " +
                               (s.densify ? "densified" : "not densified") + " plan, " +
                               Size(s.width, s.height)},
                {"kind", "peer"},
                {"runs", runs},
                {"triangles_drawn", warped}};
    row.update(Timing(ms));
    PutImage(&row, ScoreRender(c, out));
    PutPoints(&row, ScoreTransfer(c, plan->transfer));  // Its corners are the transfer's.
    Add(std::move(row));
  }

  // Peer: one homography per source over all seeds; the best-fitting source warped.
  void GlobalHomography(const Case& c, int width, int height) {
    Times ms;
    cv::Mat out;
    SourceHomography best;
    size_t best_index = 0;
    const Eigen::Matrix3d S = ScaledFromOriginal(c.doc.width, c.doc.height, width, height);
    cv::Mat Sm(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k)
        Sm.at<double>(r, k) = S(r, k);
    for (int r = 0; r <= runs; ++r) {
      const Stopwatch sw;
      const std::vector<SourceHomography> hs = FitHomographies(c);
      best_index = 0;
      for (size_t k = 1; k < hs.size(); ++k)
        if (hs[k].rms_px < hs[best_index].rms_px) best_index = k;
      best = hs[best_index];
      if (best.H.empty()) throw GeometryError(c.label + ": no source sees 4 seeds");
      cv::warpPerspective(c.bgra[best_index], out, Sm * best.H, cv::Size(width, height),
                          cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      if (r > 0) ms.Add(sw);
    }
    const SceneView& src = c.scene.views[size_t(best.view)];
    const PointErrors e = ScorePoints(c, [&](PointId id) -> std::optional<Eigen::Vector2d> {
      const auto i = src.FindPoint(id);
      if (!i) return std::nullopt;
      std::vector<cv::Point2d> a = {{src.points[*i].x, src.points[*i].y}}, b;
      cv::perspectiveTransform(a, b, best.H);
      return Eigen::Vector2d(b[0].x, b[0].y);
    });
    char config[160];
    std::snprintf(config, sizeof config, "best of %zu sources (view %d, seed RMS %.2f px), %s",
                  c.sources.size(), best.view, best.rms_px, Size(width, height).c_str());
    json row = {{"scene", c.label},
                {"method", "global homography"},
                {"config", config},
                {"kind", "peer"},
                {"runs", runs}};
    row.update(Timing(ms));
    PutImage(&row, ScoreRender(c, out));
    PutPoints(&row, e);
    Add(std::move(row));
  }

  // The transfer alone, every method; and the oracle where true cameras exist.
  void TransferRows(const Case& c, const ScenePrecomputation& pre) {
    struct M {
      std::string name;
      TransferMethod m;
      bool refine;
    };
    const M methods[] = {{"transfer all-seeds", TransferMethod::kAllSeeds, true},
                         {"transfer paper basis", TransferMethod::kPaper, true},
                         {"transfer epipolar intersection", TransferMethod::kEpipolar, true},
                         {"transfer resection DLT", TransferMethod::kAllSeeds, false}};
    for (const M& m : methods) {
      TransferOptions o;
      o.method = m.m;
      o.refine = m.refine;
      o.sources = c.sources;
      std::sort(o.sources.begin(), o.sources.end());
      Times ms;
      TransferResult t;
      try {
        for (int r = 0; r <= runs; ++r) {
          const Stopwatch sw;
          t = Transfer(c.scene, pre.geometry, c.doc, o);
          if (r > 0) ms.Add(sw);
        }
      } catch (const GeometryError& e) {
        std::fprintf(stderr, "  %s refused: %s (no row)\n", m.name.c_str(), e.what());
        continue;
      }
      json row = {{"scene", c.label},
                  {"method", m.name},
                  {"config", std::to_string(c.sources.size()) + " sources, scene as loaded"},
                  {"kind", "transfer"},
                  {"runs", runs}};
      row.update(Timing(ms));
      PutPoints(&row, ScoreTransfer(c, t));
      Add(std::move(row));
    }
    if (c.truth.P.empty()) {
      std::fprintf(stderr, "  oracle: no true cameras for %s (no row)\n", c.label.c_str());
      return;
    }
    Times ms;
    std::map<PointId, Eigen::Vector2d> placed;
    for (int r = 0; r <= runs; ++r) {
      const Stopwatch sw;
      placed.clear();
      for (PointId id : c.held_out) {
        std::vector<Matrix34d> P;
        std::vector<Eigen::Vector2d> x;
        for (int s : c.sources)
          if (const auto i = c.scene.views[size_t(s)].FindPoint(id)) {
            P.push_back(c.truth.P[size_t(s)]);
            const ViewPoint& p = c.scene.views[size_t(s)].points[*i];
            x.emplace_back(p.x, p.y);
          }
        if (P.size() >= 2) placed[id] = eval::OracleTransfer(P, x, c.truth.P[size_t(c.view)]);
      }
      if (r > 0) ms.Add(sw);
    }
    json row = {{"scene", c.label},
                {"method", "oracle (true cameras)"},
                {"config", std::to_string(c.sources.size()) + " sources, " + c.truth.kind +
                               " cameras, held-out points only"},
                {"kind", "transfer"},
                {"runs", runs}};
    row.update(Timing(ms));
    PutPoints(&row, ScorePoints(c, [&](PointId id) -> std::optional<Eigen::Vector2d> {
      if (auto it = placed.find(id); it != placed.end()) return it->second;
      return std::nullopt;
    }));
    Add(std::move(row));
  }
};

Case MakeCase(const std::string& label, const std::filesystem::path& dir,
              const std::optional<std::filesystem::path>& truth_path, int view,
              const std::vector<std::pair<int, int>>& output_sizes) {
  Case c;
  c.label = label;
  c.scene = LoadScene(dir);
  const int n = int(c.scene.views.size());
  if (view < 0) view = (n - 1) / 2;
  if (view >= n)
    throw InputError("--view " + label + "=" + std::to_string(view) + ": the scene has views 0.." +
                     std::to_string(n - 1));
  c.view = view;
  if (truth_path) c.truth = LoadTruth(*truth_path, size_t(n));
  const eval::LeaveOneOutOptions loo;  // `sparseview eval`'s defaults: all others, half seeded.
  c.sources = eval::LeaveOneOutSources(n, view, loo);
  c.seeds = eval::LeaveOneOutSeeds(c.scene, view, c.sources, loo.seed_fraction, loo.min_seeds,
                                   loo.seed + std::uint64_t(view), &c.shared);
  c.doc = ParseSeedsDocument(c.seeds, label + " seeds");
  std::map<PointId, bool> is_seed;
  for (const Seed& s : c.doc.seeds)
    is_seed[s.id] = true;
  const SceneView& target = c.scene.views[size_t(view)];
  const int need = std::min<int>(2, int(c.sources.size()));
  for (const ViewPoint& p : target.points) {
    int seen = 0;
    for (int s : c.sources)
      seen += c.scene.views[size_t(s)].FindPoint(p.id).has_value();
    if (seen < need || is_seed.count(p.id)) continue;
    c.held_out.push_back(p.id);
    Eigen::Vector2d x(p.x, p.y);
    if (!c.truth.exact.empty()) {
      const auto& ex = c.truth.exact[size_t(view)];
      if (auto it = ex.find(p.id); it != ex.end()) x = it->second;
    }
    c.truth_px[p.id] = x;
  }
  c.hull = eval::LeaveOneOutHull(c.scene, view, c.sources);
  cv::Size score(c.scene.views[size_t(view)].width, c.scene.views[size_t(view)].height);
  for (const auto& [w, h] : output_sizes)
    if (double(w) * h < score.area()) score = cv::Size(w, h);
  const cv::Mat& truth = c.scene.views[size_t(view)].pixels;
  if (score == truth.size()) {
    c.score_truth = truth;
    c.score_hull = c.hull;
  } else {
    cv::resize(truth, c.score_truth, score, 0, 0, cv::INTER_AREA);
    cv::resize(c.hull, c.score_hull, score, 0, 0, cv::INTER_NEAREST);
  }
  // Sources best-fitting first (the peers' single source, and the order 1..N are drawn in).
  const std::vector<SourceHomography> hs = FitHomographies(c);
  std::vector<std::pair<double, int>> order;
  for (const SourceHomography& h : hs)
    order.emplace_back(h.rms_px, h.view);
  std::sort(order.begin(), order.end());
  c.sources.clear();
  for (const auto& [rms, v] : order)
    c.sources.push_back(v);
  for (int s : c.sources) {
    cv::Mat bgra;
    const cv::Mat& px = c.scene.views[size_t(s)].pixels;
    cv::cvtColor(px, bgra, px.channels() == 1 ? cv::COLOR_GRAY2BGRA : cv::COLOR_BGR2BGRA);
    c.bgra.push_back(bgra);
  }
  return c;
}

std::pair<std::string, std::string> SplitLabel(const std::string& s, const std::string& option) {
  const size_t eq = s.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
    throw InputError(option + " '" + s + "': expected LABEL=VALUE");
  return {s.substr(0, eq), s.substr(eq + 1)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sparseview speed against error: every method, setting and peer on one request"};
  std::vector<std::string> scene_args, truth_args, view_args;
  std::string out, gl = "auto";
  int runs = 15;
  bool quick = false;
  app.add_option("--scene", scene_args, "LABEL=SCENE_DIR (repeatable)")->required();
  app.add_option("--truth", truth_args,
                 "LABEL=PATH: groundtruth.json or an Oxford VGG directory (true cameras); "
                 "default SCENE_DIR/groundtruth.json when present");
  app.add_option("--view", view_args, "LABEL=K: the view rendered (default: the middle one)");
  app.add_option("--runs", runs, "timed requests per row (one warm-up before them)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_flag("--quick", quick,
               "the fewest rows that still hold every method and peer (CI): 768x576 only, no "
               "1..N-source sweep");
  app.add_option("--gl", gl, "GL backend: auto | egl | osmesa")->capture_default_str();
  app.add_option("--out", out, "rows JSON to write")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    std::map<std::string, std::string> truths, views;
    for (const auto& t : truth_args)
      truths.insert(SplitLabel(t, "--truth"));
    for (const auto& v : view_args)
      views.insert(SplitLabel(v, "--view"));
    render::GlContextOptions gl_options;
    gl_options.backend = render::ParseGlBackend(gl, "--gl");
    std::shared_ptr<render::GlShareGroup> group;
    try {
      group = render::GlShareGroup::Create(gl_options);
    } catch (const render::GlUnavailableError& e) {
      throw InputError(std::string("--gl ") + gl + ": no OpenGL context: " + e.what());
    }
    auto context = group->CreateContext();
    render::Renderer renderer(*context);
    Runner run;
    run.renderer = &renderer;
    run.runs = runs;
    json scenes = json::array();
    const std::vector<std::pair<int, int>> sizes =
        quick ? std::vector<std::pair<int, int>>{{768, 576}}
              : std::vector<std::pair<int, int>>{{768, 576}, {1920, 1080}};
    for (const std::string& arg : scene_args) {
      const auto [label, dir] = SplitLabel(arg, "--scene");
      std::optional<std::filesystem::path> truth;
      if (auto it = truths.find(label); it != truths.end())
        truth = it->second;
      else if (std::filesystem::exists(std::filesystem::path(dir) / "groundtruth.json"))
        truth = std::filesystem::path(dir) / "groundtruth.json";
      int view = -1;
      if (auto it = views.find(label); it != views.end()) {
        const std::string& v = it->second;
        if (v.empty() || v.size() > 6 || v.find_first_not_of("0123456789") != std::string::npos)
          throw InputError("--view " + label + "=" + v + ": not a view index (0, 1, ...)");
        view = std::stoi(v);
      }
      const auto t0 = SteadyClock::now();
      const Case c = MakeCase(label, dir, truth, view, sizes);
      const ScenePrecomputation pre = PrecomputeScene(c.scene);
      const auto textures = render::SceneTextures::Upload(group, c.scene);
      std::fprintf(stderr,
                   "speed_vs_error: %s: view %d from %s, %zu seeds, %zu held-out points (%s "
                   "truth), load and precomputation %.0f ms\n",
                   label.c_str(), c.view, json(c.sources).dump().c_str(), c.doc.seeds.size(),
                   c.held_out.size(), c.truth.kind.c_str(), MsSince(t0));
      scenes.push_back({{"scene", label},
                        {"dir", dir},
                        {"view", c.view},
                        {"sources", c.sources},
                        {"seeds", c.doc.seeds.size()},
                        {"held_out_points", c.held_out.size()},
                        {"truth", c.truth.kind},
                        {"width", c.doc.width},
                        {"height", c.doc.height},
                        {"score_size", Size(c.score_truth.cols, c.score_truth.rows)}});
      const int nsrc = int(c.sources.size());
      std::vector<Setting> settings;
      const Setting base{"render all-seeds"};
      auto with = [&](auto change) {
        Setting s = base;
        change(s);
        settings.push_back(s);
      };
      with([](Setting&) {});
      with([](Setting& s) { s.interactive = true; });
      with([](Setting& s) { s.densify = false; });
      with([](Setting& s) { s.interactive = true, s.densify = false; });
      if (!quick) {
        with([](Setting& s) { s.width = 1920, s.height = 1080; });
        with([](Setting& s) { s.width = 1920, s.height = 1080, s.interactive = true; });
        for (int k = 1; k < nsrc; ++k) {
          with([k](Setting& s) { s.sources_drawn = k; });
          with([k](Setting& s) { s.sources_drawn = k, s.interactive = true; });
        }
      }
      with(
          [](Setting& s) { s.method = "render paper basis", s.transfer = TransferMethod::kPaper; });
      with([](Setting& s) {
        s.method = "render epipolar intersection", s.transfer = TransferMethod::kEpipolar;
      });
      with([](Setting& s) { s.method = "render resection DLT", s.refine = false; });
      for (const Setting& s : settings) {
        try {
          run.Render(c, pre, *textures, s);
        } catch (const GeometryError& e) {
          std::fprintf(stderr, "  %s %s refused: %s (no row)\n", s.method.c_str(),
                       ConfigName(s, nsrc).c_str(), e.what());
        }
      }
      for (const auto& [w, h] : sizes) {
        Setting s = base;
        s.width = w, s.height = h;
        run.PiecewiseAffine(c, pre, s, c.sources.front());
        run.GlobalHomography(c, w, h);
      }
      run.TransferRows(c, pre);
    }
    const json doc = {{"format", "sparseview-speed-vs-error-rows"},
                      {"gl",
                       {{"platform", context->info().platform},
                        {"renderer", context->info().renderer},
                        {"version", context->info().version}}},
                      {"hardware_threads", std::thread::hardware_concurrency()},
                      {"runs", runs},
                      {"quick", quick},
                      {"interactive", kInteractiveName},
                      {"scenes", scenes},
                      {"rows", run.rows}};
    WriteFileAtomic(out, doc.dump(1) + "\n");
    std::fprintf(stderr, "speed_vs_error: %zu rows -> %s\n", run.rows.size(), out.c_str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "sv_speed_vs_error: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sv_speed_vs_error: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
