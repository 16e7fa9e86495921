// `sparseview import colmap MODEL_DIR --images DIR --out SCENE` (issue 15): a scene from a COLMAP
// sparse model (colmap_model.h), for users whose SfM tool already made the tracks:
//  - views: the registered images, in NAME order (digit runs by value, like the other
//    importers), each found in the images directory by its NAME (which may hold a sub-folder);
//  - scene point id = POINT3D_ID; a view's points are its observations with a 3-D point;
//  - positions: COLMAP puts the centre of the top-left pixel at (0.5, 0.5), sparseview at (0, 0):
//    x - 0.5, y - 0.5;
//  - edges (optional, on by default): LSD segments of each image snapped to its points and
//    joined in two or more views (core/photos/edges.h), since a COLMAP model has no lines.
// The 3-D points, poses and intrinsics take no part (sparseview is uncalibrated); a camera model
// with lens distortion is reported, since the pipeline assumes straight lines stay straight.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/colmap/colmap_model.h"
#include "core/scene/scene.h"

namespace sv::colmap {

struct ImportOptions {
  std::string name;  // Scene name; empty: the images directory's parent name or "colmap".
  Format format = Format::kAuto;
  bool edges = true;
  long long max_image_pixels = 100'000'000;
};

struct ImportReport {
  Format format = Format::kText;
  int images = 0, cameras = 0, points = 0;
  std::vector<int> points_by_views;  // [n]: points seen in n views.
  int observations = 0;
  int edges = 0;
  std::vector<std::string> warnings;  // Distortion, images without observations, ...
};

struct ImportedScene {
  Scene scene;
  std::vector<std::filesystem::path> image_sources;
  ImportReport report;
};

// Throws InputError (file and line or record named) for a corrupt model, a missing image, an
// image whose size is not its camera's, or an observation outside its image.
ImportedScene ImportModel(const std::filesystem::path& model_dir,
                          const std::filesystem::path& images_dir,
                          const ImportOptions& options = {});

std::string FormatImportReport(const ImportReport& report);

}  // namespace sv::colmap
