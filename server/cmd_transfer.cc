// `sparseview transfer SCENE_DIR --seeds FILE [--sources 0,2] [--method all-seeds|paper|epipolar]
//  --out REPORT.json`: transfers every point seen in two used source views into the novel view the
// seeds specify and writes the transfer report (core/transfer/report.h). Refusals exit 2.
#include <cstdio>
#include <iostream>

#include "core/scene/scene_io.h"
#include "core/transfer/report.h"
#include "core/transfer/transfer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct TransferArgs {
  std::string scene_dir;
  std::string seeds;
  std::string out;
  std::vector<int> sources;
  std::string method;
};

void RunTransfer(const TransferArgs& a) {
  LoadSceneOptions lo;
  lo.decode_images = false;  // The transfer needs points only.
  const Scene scene = LoadScene(a.scene_dir, lo);
  // Only the pairs the request uses.
  const SceneGeometry geometry = ComputeSceneGeometry(scene, {.eager = false});
  nlohmann::json body;
  try {
    body = ParseJsonText(ReadFile(a.seeds));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(a.seeds + ": not valid JSON: " + e.what());
  }
  TransferOptions opt;
  if (!a.method.empty()) opt.method = ParseTransferMethod(a.method, "--method");
  if (!a.sources.empty()) {
    opt.sources = a.sources;
    body.erase("sources");  // The command line wins over the document.
  }
  if (!a.method.empty()) body.erase("method");
  nlohmann::json report = RunTransferRequest(scene, geometry, body, opt, a.seeds);
  report["timing_ms"]["scene_geometry"] = geometry.compute_ms;
  WriteFileAtomic(a.out, report.dump(2) + "\n");
  int valid = 0;
  for (const auto& p : report["points"])
    valid += !p["x"].is_null();
  std::printf(
      "transfer: %s method, views %s: %d of %zu points transferred (%.2f ms), %zu warning(s); "
      "report: %s\n",
      report["method"].get<std::string>().c_str(), report["views_used"].dump().c_str(), valid,
      report["points"].size(), report["timing_ms"]["total"].get<double>(),
      report["warnings"].size(), a.out.c_str());
  for (const auto& w : report["warnings"])
    std::fprintf(stderr, "sparseview: warning: %s\n", w.get<std::string>().c_str());
}

}  // namespace

void AddTransferCommand(CLI::App& app) {
  auto args = std::make_shared<TransferArgs>();
  CLI::App* cmd = app.add_subcommand(
      "transfer", "transfer the scene's points into a novel view given by seed points");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--seeds", args->seeds,
                  "seeds document {\"width\", \"height\", \"seeds\": [{\"id\", \"x\", \"y\"}]}")
      ->required();
  cmd->add_option("--out", args->out, "where to write the report JSON")->required();
  cmd->add_option("--sources", args->sources, "source view indices, e.g. 0,2 (default: automatic)")
      ->delimiter(',');
  cmd->add_option("--method", args->method, "all-seeds (default), paper or epipolar");
  cmd->callback([args] { RunTransfer(*args); });
}

}  // namespace sv::cli
