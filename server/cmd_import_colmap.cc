// `sparseview import colmap MODEL_DIR --images DIR --out SCENE_DIR`: a scene from a COLMAP sparse
// model (core/colmap/colmap_import.h states the contract), written atomically.
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "core/colmap/colmap_import.h"
#include "core/scene/scene_dir_writer.h"
#include "core/util/error.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct ImportColmapArgs {
  std::string model;
  std::string images;
  std::string out;
  std::string name;
  std::string format = "auto";
  bool force = false;
  bool no_edges = false;
};

void RunImportColmap(const ImportColmapArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const SceneDirWriteOptions write_options{.force = args.force};
  CheckSceneDirTarget(args.out, write_options);
  colmap::ImportOptions options;
  options.name = args.name;
  options.edges = !args.no_edges;
  if (args.format == "text")
    options.format = colmap::Format::kText;
  else if (args.format == "binary")
    options.format = colmap::Format::kBinary;
  else if (args.format != "auto")
    throw InputError("--format: \"" + args.format + "\" is not accepted (auto, text, binary)",
                     "format");
  colmap::ImportedScene imported = colmap::ImportModel(args.model, args.images, options);
  std::cout << "imported " << colmap::FormatImportReport(imported.report);
  WriteSceneDirAtomic(imported.scene, imported.image_sources, args.out, write_options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "wrote scene \"" << imported.scene.name << "\" to " << args.out << " in "
            << FormatValue(std::round(seconds * 1000.0) / 1000.0) << " s\n";
}

}  // namespace

void AddImportColmapCommand(CLI::App& import) {
  auto args = std::make_shared<ImportColmapArgs>();
  CLI::App* cmd = import.add_subcommand(
      "colmap",
      "Import a COLMAP sparse model (cameras, images, points3D as .txt or .bin): scene point id = "
      "POINT3D_ID, observations moved from COLMAP's (0.5, 0.5) pixel-centre convention to "
      "sparseview's (0, 0), images found by NAME under --images. Poses and 3-D points are not "
      "used.");
  cmd->add_option("MODEL_DIR", args->model, "COLMAP model folder (e.g. sparse/0)")->required();
  cmd->add_option("--images", args->images, "folder the model's image NAMEs are relative to")
      ->required();
  cmd->add_option("--out", args->out, "scene directory to write (must not exist or be empty)")
      ->required();
  cmd->add_option("--name", args->name, "scene name (default: the project folder's name)");
  cmd->add_option("--format", args->format,
                  "auto (binary when all three .bin files exist), text or binary")
      ->capture_default_str();
  cmd->add_flag("--no-edges", args->no_edges,
                "no edges from line segments (by default segments joining the same two points in "
                "two or more images become edges)");
  cmd->add_flag("--force", args->force, "replace an existing scene directory at --out");
  cmd->callback([args] { RunImportColmap(*args); });
}

}  // namespace sv::cli
