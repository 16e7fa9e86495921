// `sparseview import photos DIR --out SCENE_DIR`: a scene from plain photographs (core/photos:
// SIFT seed geometry, corners matched along epipolar lines, tracks and edges), written
// atomically. Progress goes to stderr, the per-view and per-pair report to stdout.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "core/photos/photo_import.h"
#include "core/scene/scene_dir_writer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct ImportPhotosArgs {
  std::string dir;
  std::string out;
  std::string name;
  std::string report;
  bool force = false;
  bool quiet = false;
};

void RunImportPhotos(const ImportPhotosArgs& args) {
  const SceneDirWriteOptions write_options{.force = args.force};
  CheckSceneDirTarget(args.out, write_options);  // Fail before the expensive part.
  photos::PhotoImportOptions options;
  options.name = args.name;
  const auto progress = [&](const std::string& stage, double fraction, const std::string& msg) {
    if (args.quiet) return;
    std::fprintf(stderr, "[photos %3d%%] %s: %s\n", int(std::lround(100.0 * fraction)),
                 stage.c_str(), msg.c_str());
  };
  photos::ImportedPhotos imported = photos::ImportPhotoDirectory(args.dir, options, progress);
  std::cout << "imported " << photos::FormatPhotoImportReport(imported.report);
  WriteSceneDirAtomic(imported.scene, imported.images, args.out, write_options);
  if (!args.report.empty())
    WriteFileAtomic(args.report, photos::PhotoImportReportToJson(imported.report).dump(1) + "\n");
  std::cout << "wrote scene \"" << imported.scene.name << "\" to " << args.out << " in "
            << FormatValue(std::round(imported.report.seconds * 10.0) / 10.0) << " s\n";
}

}  // namespace

void AddImportPhotosCommand(CLI::App& import) {
  auto args = std::make_shared<ImportPhotosArgs>();
  CLI::App* cmd = import.add_subcommand(
      "photos",
      "Make a scene from 2 to 20 plain photos (jpg, png, pgm; views in file-name order, EXIF "
      "orientation applied): SIFT matches and F per pair, corners matched along epipolar lines, "
      "tracks (scene points) and edges (line segments joining the same points in two or more "
      "views). No hand-made corners or lines are needed.");
  cmd->add_option("DIR", args->dir, "directory of photos")->required();
  cmd->add_option("--out", args->out, "scene directory to write (must not exist or be empty)")
      ->required();
  cmd->add_option("--name", args->name, "scene name (default: the name of DIR)");
  cmd->add_option("--report", args->report,
                  "also write the import report (views, pairs, tracks, edges) as JSON");
  cmd->add_flag("--force", args->force, "replace an existing scene directory at --out");
  cmd->add_flag("--quiet", args->quiet, "no progress lines on stderr");
  cmd->callback([args] { RunImportPhotos(*args); });
}

}  // namespace sv::cli
