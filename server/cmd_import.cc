// `sparseview import vgg DIR --out SCENE_DIR`: imports an Oxford VGG multi-view data set
// (core/vgg/vgg_import.h states the contract) and writes it as a scene directory, atomically.
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "core/matching/guided_matching.h"
#include "core/scene/scene_dir_writer.h"
#include "core/util/error.h"
#include "core/vgg/vgg_import.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct ImportVggArgs {
  std::string dir;
  std::string out;
  std::string name;
  double snap_tolerance_px = vgg::kDefaultSnapTolerancePx;
  bool force = false;
  bool densify = false;
  std::vector<int> densify_views;
};

// Guided matching of every corner into the views that have no match for it (core/matching).
void Densify(vgg::ImportedScene* imported, const std::vector<int>& views) {
  Scene& scene = imported->scene;
  matching::GuidedMatchingOptions options;
  for (int v : views)
    if (v < 0 || v >= int(scene.views.size()))
      throw InputError("--densify-views: view " + std::to_string(v) +
                       " does not exist (accepted: 0.." + std::to_string(scene.views.size() - 1) +
                       ")");
  options.views = views;
  const matching::DensifyReport r =
      matching::DensifyScene(&scene, imported->unmatched_corners, options);
  std::cout << "densified: " << r.observations_added << " observations added by guided matching "
            << "along epipolar lines (" << r.points_added << " of them new points from unmatched "
            << "corners) in " << FormatValue(std::round(r.ms)) << " ms\n";
  for (const matching::DirectionStats& d : r.directions)
    std::cout << "  view " << d.from << " -> " << d.to << ": " << d.matched << " of "
              << d.candidates << " corners matched (" << d.new_points
              << " new points; rejected: " << d.outside
              << " outside the shared points or the image, " << d.flat << " flat, " << d.low_score
              << " low score, " << d.failed_back << " not matching back, " << d.ambiguous
              << " ambiguous, " << d.conflicts << " on another point)\n";
  for (SceneView& v : scene.views)
    v.pixels.release();
}

void RunImportVgg(const ImportVggArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const SceneDirWriteOptions write_options{.force = args.force};
  CheckSceneDirTarget(args.out, write_options);  // Fail before reading anything.
  vgg::ImportOptions options;
  options.name = args.name;
  options.snap_tolerance_px = args.snap_tolerance_px;
  const bool densify = args.densify || !args.densify_views.empty();
  options.keep_pixels = densify;  // The matcher reads the images the importer decodes anyway.
  vgg::ImportedScene imported = vgg::ReadVggDirectory(args.dir, options);
  std::cout << "imported " << vgg::FormatImportReport(imported.report);
  if (densify) Densify(&imported, args.densify_views);
  WriteSceneDirAtomic(imported.scene, imported.image_sources, args.out, write_options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "wrote scene \"" << imported.scene.name << "\" to " << args.out << " in "
            << FormatValue(std::round(seconds * 1000.0) / 1000.0) << " s\n";
}

}  // namespace

void AddImportCommand(CLI::App& app) {
  CLI::App* import = app.add_subcommand("import", "Import a scene from another data format");
  import->require_subcommand(1);

  auto args = std::make_shared<ImportVggArgs>();
  CLI::App* vgg = import->add_subcommand(
      "vgg",
      "Import an Oxford VGG multi-view data set (images/, 2D/*.corners, 2D/nview-corners, "
      "2D/*.lines). Scene point id k = row k of nview-corners; line segments whose ends snap to "
      "tracked corners become edges. Camera matrices and 3D/ are ground truth and are not "
      "imported.");
  vgg->add_option("DIR", args->dir, "VGG data set directory (holding images/ and 2D/)")->required();
  vgg->add_option("--out", args->out, "Scene directory to write (must not exist or be empty)")
      ->required();
  vgg->add_option("--name", args->name, "Scene name (default: the name of DIR)");
  vgg->add_option("--snap-tolerance", args->snap_tolerance_px,
                  "Max distance (px) from a segment endpoint to a tracked corner for the segment "
                  "to become an edge")
      ->capture_default_str();
  vgg->add_flag("--force", args->force, "Replace an existing scene directory at --out");
  vgg->add_flag("--densify", args->densify,
                "Match each corner (tracked or not) into the views that have no match for it, "
                "by correlation along its epipolar line (more corners for the meshes; recorded "
                "under \"densified\" in scene.json)");
  vgg->add_option("--densify-views", args->densify_views,
                  "Densify among these views only, e.g. 0,2 (implies --densify; evaluations keep "
                  "the view they render out of the matching)")
      ->delimiter(',');
  vgg->callback([args] { RunImportVgg(*args); });
  AddImportPhotosCommand(*import);
  AddImportColmapCommand(*import);
}

}  // namespace sv::cli
