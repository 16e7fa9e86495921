// `sparseview seeds SCENE_DIR --view I [--sources 0,2] [--fraction 0.5] [--seed 1] --out FILE`:
// writes the seeds document that makes view I the novel view, rendered from the other views (or
// --sources): the points of view I that every source sees, a random --fraction of them (the
// protocol of ../shared/data/README.md: half, or 5%), with "sources" set. Rendering it and
// comparing with view I's real image is the quickest check of a scene.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/scene/scene_io.h"
#include "core/transfer/seeds.h"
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
  const nlohmann::json doc = SeedsFromView(scene, a.view, a.sources, a.fraction, a.seed);
  WriteFileAtomic(a.out, doc.dump(1) + "\n");
  std::printf("seeds: view %d from views %s: %zu seeds written to %s\n", a.view,
              doc["sources"].dump().c_str(), doc["seeds"].size(), a.out.c_str());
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
