// `sparseview info SCENE_DIR [--residuals [N]] [--json]`: load and validate a scene, print its
// summary; with --residuals also the pairwise epipolar geometry computed at load (paper section 4,
// stage 1: "the average distance of each point to its correspondent epipolar line is displayed"):
// per pair the fit, its RMS and noise estimate, whether a homography explains it as well
// (degenerate), and the N points farthest from their epipolar lines, for the operator to check.
// Always the self-calibration (core/views): the focal length of every view and the reprojection
// RMS of the metric reconstruction.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>

#include "core/pipeline/novel_view.h"
#include "core/scene/scene_io.h"
#include "core/transfer/scene_geometry.h"
#include "core/views/self_calibration.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct InfoArgs {
  std::string scene_dir;
  bool json = false;
  int residuals = -1;  // -1: not asked; else how many worst points per pair.
};

nlohmann::json Residuals(const SceneGeometry& g, int worst) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairGeometry* pp : g.Pairs()) {
    const PairGeometry& p = *pp;
    nlohmann::json e = {{"views", {p.view_a, p.view_b}},
                        {"shared_points", p.points.size()},
                        {"has_fundamental", p.has_fundamental}};
    if (p.has_fundamental) {
      e["inliers"] = p.num_inliers;
      e["rms_epipolar_px"] = p.rms_epipolar_px;
      e["sigma_px"] = p.sigma_px;
      e["robust"] = p.robust_used;
      e["degenerate"] = p.degenerate;
      std::vector<const PairPoint*> order;
      for (const PairPoint& q : p.points)
        order.push_back(&q);
      std::sort(order.begin(), order.end(), [](const PairPoint* x, const PairPoint* y) {
        return x->residual.Max() > y->residual.Max();
      });
      nlohmann::json w = nlohmann::json::array();
      for (size_t k = 0; k < order.size() && int(k) < worst; ++k)
        w.push_back({{"id", order[k]->id},
                     {"in_a_px", order[k]->residual.in_a},
                     {"in_b_px", order[k]->residual.in_b},
                     {"inlier", order[k]->inlier}});
      e["worst_points"] = std::move(w);
    }
    pairs.push_back(std::move(e));
  }
  return {{"pairs", pairs}, {"warnings", g.Warnings()}, {"compute_ms", g.compute_ms}};
}

void PrintResiduals(const nlohmann::json& r) {
  std::printf("  epipolar geometry (%.1f ms):\n", r["compute_ms"].get<double>());
  for (const auto& p : r["pairs"]) {
    std::printf("    %d-%d: %d shared", p["views"][0].get<int>(), p["views"][1].get<int>(),
                p["shared_points"].get<int>());
    if (!p["has_fundamental"].get<bool>()) {
      std::printf(", no fundamental matrix (fewer than 8 shared points or the fit failed)\n");
      continue;
    }
    std::printf(", %d inliers, RMS distance to the epipolar lines %.3f px, noise %.3f px%s%s\n",
                p["inliers"].get<int>(), p["rms_epipolar_px"].get<double>(),
                p["sigma_px"].get<double>(), p["robust"].get<bool>() ? ", outliers removed" : "",
                p["degenerate"].get<bool>() ? ", DEGENERATE (a homography explains it)" : "");
    for (const auto& w : p["worst_points"])
      std::printf("        point %6lld: %8.3f px in view %d, %8.3f px in view %d%s\n",
                  w["id"].get<long long>(), w["in_a_px"].get<double>(), p["views"][0].get<int>(),
                  w["in_b_px"].get<double>(), p["views"][1].get<int>(),
                  w["inlier"].get<bool>() ? "" : "  (outlier)");
  }
  for (const auto& w : r["warnings"])
    std::printf("  warning: %s\n", w.get<std::string>().c_str());
}

nlohmann::json Summary(const Scene& scene) {
  nlohmann::json s;
  s["name"] = scene.name;
  s["dir"] = scene.dir.string();
  std::map<PointId, int> seen_in;
  nlohmann::json views = nlohmann::json::array();
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const auto& v = scene.views[i];
    for (const auto& p : v.points)
      ++seen_in[p.id];
    views.push_back({{"index", i},
                     {"image", v.image},
                     {"width", v.width},
                     {"height", v.height},
                     {"points", v.points.size()},
                     {"edges", v.edges.size()}});
  }
  s["views"] = views;
  nlohmann::json by_count = nlohmann::json::object();
  for (const auto& [id, n] : seen_in) {
    const std::string k = std::to_string(n);
    by_count[k] = by_count.value(k, 0) + 1;
  }
  s["points"] = {{"total", seen_in.size()}, {"by_views_seen", by_count}};
  nlohmann::json pairs = nlohmann::json::array();
  const std::vector<int> shared = scene.SharedPointCounts();
  for (size_t i = 0; i < scene.views.size(); ++i)
    for (size_t j = i + 1; j < scene.views.size(); ++j)
      pairs.push_back({{"views", {i, j}}, {"shared_points", shared[i * scene.views.size() + j]}});
  s["pairs"] = pairs;
  return s;
}

void PrintCalibration(const nlohmann::json& c) {
  if (!c.value("ok", false)) {
    std::printf("  self-calibration: none (%s)\n", c.value("reason", std::string("?")).c_str());
    return;
  }
  std::printf(
      "  self-calibration (principal point at the centre, square pixels; %s focal "
      "length, %.0f ms): reprojection RMS %.3f px over %d observations (%d outliers "
      "dropped), %d points\n",
      c["focal_model"].get<std::string>().c_str(), c["compute_ms"].get<double>(),
      c["rms_px"].get<double>(), c["observations"].get<int>(), c["outliers"].get<int>(),
      c["points"].get<int>());
  for (const auto& v : c["views"])
    std::printf("    [%d] focal %8.1f px, RMS %.3f px over %d observations\n", v["view"].get<int>(),
                v["focal_px"].get<double>(), v["rms_px"].get<double>(),
                v["observations"].get<int>());
  for (const auto& w : c["warnings"])
    std::printf("  warning: %s\n", w.get<std::string>().c_str());
}

void PrintText(const nlohmann::json& s) {
  std::printf("scene \"%s\" (%s)\n", s["name"].get<std::string>().c_str(),
              s["dir"].get<std::string>().c_str());
  std::printf("  %zu views:\n", s["views"].size());
  for (const auto& v : s["views"])
    std::printf("    [%d] %-24s %5dx%-5d %5d points %5d edges\n", v["index"].get<int>(),
                v["image"].get<std::string>().c_str(), v["width"].get<int>(),
                v["height"].get<int>(), v["points"].get<int>(), v["edges"].get<int>());
  std::printf("  %d scene points;", s["points"]["total"].get<int>());
  for (const auto& [k, n] : s["points"]["by_views_seen"].items())
    std::printf(" %d seen in %s view%s;", n.get<int>(), k.c_str(), k == "1" ? "" : "s");
  std::printf("\n  shared points per pair:\n");
  for (const auto& p : s["pairs"])
    std::printf("    %d-%d: %d\n", p["views"][0].get<int>(), p["views"][1].get<int>(),
                p["shared_points"].get<int>());
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd =
      app.add_subcommand("info", "Load and validate a scene directory, print a summary");
  cmd->add_option("SCENE_DIR", args->scene_dir, "Scene directory (holding scene.json)")->required();
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  cmd->add_option("--residuals", args->residuals,
                  "Also compute the pairwise epipolar geometry and list the N points farthest "
                  "from their epipolar lines per pair")
      ->expected(0, 1)
      ->default_str("10")
      ->check(CLI::Range(0, 100000));
  cmd->callback([args, cmd] {
    const Scene scene = LoadScene(args->scene_dir);  // Images decoded: validated completely.
    nlohmann::json s = Summary(scene);
    const bool residuals = cmd->count("--residuals") > 0;
    // A bundle adjustment over every view (and, with --residuals, every pair's fit): seconds for
    // a house, a minute or more for 50 views of thousands of points. Say so before the wait.
    if (!PrecomputeWhole(scene))
      std::fprintf(stderr,
                   "info: the self-calibration of %zu views (%zu point observations)%s...\n",
                   scene.views.size(), scene.NumObservations(),
                   residuals ? " and every pair's epipolar geometry" : "");
    // Without --residuals only the pairs the self-calibration uses are fitted.
    const SceneGeometry g = ComputeSceneGeometry(scene, {.eager = residuals});
    if (residuals) s["epipolar"] = Residuals(g, args->residuals < 0 ? 10 : args->residuals);
    s["self_calibration"] = views::SelfCalibrationToJson(views::SelfCalibrate(scene, g));
    if (args->json) {
      std::cout << s.dump(2) << "\n";
    } else {
      PrintText(s);
      PrintCalibration(s["self_calibration"]);
      if (residuals) PrintResiduals(s["epipolar"]);
    }
  });
}

}  // namespace sv::cli
