// `sparseview seeds SCENE_DIR --view I [--sources 0,2] [--fraction 0.5] [--seed 1] --out FILE`:
// writes the seeds document that makes view I the novel view, rendered from the other views (or
// --sources): the points of view I that every source sees, a random --fraction of them (the
// protocol of ../shared/data/README.md: half, or 5%), with "sources" set. Rendering it and
// comparing with view I's real image is the quickest check of a scene.
#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct SeedsArgs {
  std::string scene_dir;
  int view = -1;
  std::vector<int> sources;
  double fraction = 1.0;
  std::uint64_t seed = 1;
  std::string out;
};

void RunSeeds(const SeedsArgs& a) {
  LoadSceneOptions lo;
  lo.decode_images = false;
  const Scene scene = LoadScene(a.scene_dir, lo);
  const int n = int(scene.views.size());
  if (a.view < 0 || a.view >= n)
    throw InputError("--view " + std::to_string(a.view) + ": the scene has views 0.." +
                     std::to_string(n - 1));
  if (!(a.fraction > 0.0 && a.fraction <= 1.0))
    throw InputError("--fraction " + std::to_string(a.fraction) + " is not in (0, 1]");
  std::vector<int> sources = a.sources;
  if (sources.empty())
    for (int v = 0; v < n; ++v)
      if (v != a.view) sources.push_back(v);
  for (int s : sources)
    if (s < 0 || s >= n || s == a.view)
      throw InputError("--sources: " + std::to_string(s) +
                       " is not a view other than --view (views 0.." + std::to_string(n - 1) + ")");
  const SceneView& target = scene.views[size_t(a.view)];
  std::vector<ViewPoint> shared;
  for (const ViewPoint& p : target.points) {
    bool all = true;
    for (int s : sources)
      all = all && scene.views[size_t(s)].FindPoint(p.id).has_value();
    if (all) shared.push_back(p);
  }
  std::mt19937_64 rng(a.seed);
  std::shuffle(shared.begin(), shared.end(), rng);
  const size_t k = std::max<size_t>(1, size_t(std::lround(a.fraction * double(shared.size()))));
  if (shared.empty())
    throw InputError("view " + std::to_string(a.view) + " shares no point with every source " +
                     nlohmann::json(sources).dump());
  shared.resize(std::min(k, shared.size()));
  std::sort(shared.begin(), shared.end(),
            [](const ViewPoint& x, const ViewPoint& y) { return x.id < y.id; });
  nlohmann::json seeds = nlohmann::json::array();
  for (const ViewPoint& p : shared)
    seeds.push_back({{"id", p.id}, {"x", p.x}, {"y", p.y}});
  const nlohmann::json doc = {
      {"width", target.width}, {"height", target.height}, {"seeds", seeds}, {"sources", sources}};
  WriteFileAtomic(a.out, doc.dump(1) + "\n");
  std::printf("seeds: view %d from views %s: %zu seeds written to %s\n", a.view,
              nlohmann::json(sources).dump().c_str(), shared.size(), a.out.c_str());
}

}  // namespace

void AddSeedsCommand(CLI::App& app) {
  auto args = std::make_shared<SeedsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "seeds", "write the seeds document that renders a source view from the other views");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--view", args->view, "the view to make novel")->required();
  cmd->add_option("--sources", args->sources, "source views (default: every other view)")
      ->delimiter(',');
  cmd->add_option("--fraction", args->fraction,
                  "share of the points seen by every source to use as seeds")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed of the selection")->capture_default_str();
  cmd->add_option("--out", args->out, "seeds document to write")->required();
  cmd->callback([args] { RunSeeds(*args); });
}

}  // namespace sv::cli
