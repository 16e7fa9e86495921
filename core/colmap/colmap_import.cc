#include "core/colmap/colmap_import.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/photos/edges.h"
#include "core/photos/photo_io.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/strings.h"

namespace sv::colmap {
namespace fs = std::filesystem;
namespace {

// COLMAP: centre of the top-left pixel at (0.5, 0.5); scene.h: at (0, 0).
constexpr double kColmapToScene = -0.5;

bool HasDistortion(const Camera& c) {
  // Parameters after the focal lengths and the principal point are distortion coefficients.
  const int intrinsic =
      (c.model == "SIMPLE_PINHOLE" || c.model == "SIMPLE_RADIAL" || c.model == "RADIAL" ||
       c.model == "SIMPLE_RADIAL_FISHEYE" || c.model == "RADIAL_FISHEYE")
          ? 3
          : 4;
  if (c.model.find("FISHEYE") != std::string::npos) return true;
  for (size_t k = size_t(intrinsic); k < c.params.size(); ++k)
    if (c.params[k] != 0.0) return true;
  return false;
}

}  // namespace

ImportedScene ImportModel(const fs::path& model_dir, const fs::path& images_dir,
                          const ImportOptions& options) {
  ImportedScene out;
  ImportReport& report = out.report;
  const Model model = ReadModel(model_dir, options.format, &report.format);
  std::error_code ec;
  if (!fs::is_directory(images_dir, ec))
    throw InputError(images_dir.string() +
                     ": not a directory (--images: the folder holding the "
                     "images the model's NAMEs are relative to)");
  report.images = int(model.images.size());
  report.cameras = int(model.cameras.size());
  report.points = int(model.points3D.size());
  std::vector<const Image*> order;
  for (const auto& [id, im] : model.images)
    order.push_back(&im);
  std::sort(order.begin(), order.end(), [](const Image* a, const Image* b) {
    return NaturalLess(a->name, b->name) || (a->name == b->name && a->id < b->id);
  });
  if (order.size() < 2)
    throw InputError(model_dir.string() + ": the model has " + std::to_string(order.size()) +
                     " registered image" + (order.size() == 1 ? "" : "s") +
                     "; a scene needs at least two views");
  for (const auto& [id, c] : model.cameras)
    if (HasDistortion(c))
      report.warnings.push_back("camera " + std::to_string(id) + " (" + c.model +
                                ") has lens distortion: sparseview assumes straight lines stay "
                                "straight; for best results undistort first (colmap "
                                "image_undistorter) and import the undistorted model");

  Scene& scene = out.scene;
  nlohmann::json images_json = nlohmann::json::array();
  for (size_t v = 0; v < order.size(); ++v) {
    const Image& im = *order[v];
    const Camera& cam = model.cameras.at(im.camera_id);
    const std::string& where = model.image_where.at(im.id);
    if (!IsRelativeInside(im.name))
      throw InputError(where + ": NAME \"" + im.name +
                       "\" is not a relative path inside the images directory");
    const fs::path file = images_dir / im.name;
    if (!fs::is_regular_file(file, ec))
      throw InputError(where + ": image " + std::to_string(im.id) + " \"" + im.name +
                       "\" not found: " + file.string() +
                       " does not exist (--images must be the "
                       "folder the model's NAMEs are relative to)");
    int w = 0, h = 0;
    if (!ReadImageSize(file, &w, &h))
      throw InputError(file.string() + " (image " + std::to_string(im.id) +
                       "): not a PNG, JPEG or PGM/PPM image (accepted formats)");
    if (std::uint64_t(w) != cam.width || std::uint64_t(h) != cam.height)
      throw InputError(file.string() + " (image " + std::to_string(im.id) + ") is " +
                       std::to_string(w) + "x" + std::to_string(h) + " but its camera " +
                       std::to_string(cam.id) + " is " + std::to_string(cam.width) + "x" +
                       std::to_string(cam.height) + " (is --images the right folder?)");
    const std::string bytes = ReadFile(file);
    if (const int o = photos::ExifOrientation(bytes); o != 1)
      throw InputError(
          file.string() + " (image " + std::to_string(im.id) + ") has EXIF orientation " +
          std::to_string(o) +
          ": COLMAP's coordinates are of the pixels as stored, which a viewer (and the "
          "scene loader) turns; re-save the image upright and rerun COLMAP");
    SceneView view;
    view.width = w;
    view.height = h;
    std::string ext = AsciiLower(fs::path(im.name).extension().string());
    if (ext == ".jpeg") ext = ".jpg";
    char name[32];
    std::snprintf(name, sizeof(name), "%03zu", v);
    view.image = name + ext;
    const double tol = kPointOutsideTolerancePx;
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const Point2D& p = im.points2D[k];
      if (p.point3D_id == kInvalidPoint3D) continue;
      const double x = p.x + kColmapToScene, y = p.y + kColmapToScene;
      if (x < -0.5 - tol || y < -0.5 - tol || x > w - 0.5 + tol || y > h - 0.5 + tol)
        throw InputError(where + ": observation " + std::to_string(k) + " at (" + FormatValue(p.x) +
                         ", " + FormatValue(p.y) + ") lies outside the " + std::to_string(w) + "x" +
                         std::to_string(h) + " image (COLMAP coordinates: [0, " +
                         std::to_string(w) + "] x [0, " + std::to_string(h) + "])");
      view.points.push_back({PointId(p.point3D_id), x, y});
    }
    std::sort(view.points.begin(), view.points.end(),
              [](const ViewPoint& a, const ViewPoint& b) { return a.id < b.id; });
    if (view.points.empty())
      report.warnings.push_back("image " + std::to_string(im.id) + " (" + im.name +
                                ") observes no 3-D point");
    report.observations += int(view.points.size());
    images_json.push_back({{"image_id", im.id}, {"name", im.name}, {"camera_id", im.camera_id}});
    scene.views.push_back(std::move(view));
    out.image_sources.push_back(file);
  }
  std::map<PointId, int> views_of;
  for (const SceneView& v : scene.views)
    for (const ViewPoint& p : v.points)
      ++views_of[p.id];
  report.points_by_views.assign(scene.views.size() + 1, 0);
  for (const auto& [id, k] : views_of)
    ++report.points_by_views[size_t(k)];

  if (options.edges) {
    std::vector<std::vector<photos::Segment>> segments;
    std::vector<std::vector<ViewPoint>> points;
    for (size_t v = 0; v < scene.views.size(); ++v) {
      const photos::Photo photo = photos::LoadPhoto(out.image_sources[v], options.max_image_pixels);
      cv::Mat grey;
      cv::cvtColor(photo.bgr, grey, cv::COLOR_BGR2GRAY);
      segments.push_back(photos::DetectSegments(grey, photos::CornerOptions{}.min_segment_px));
      points.push_back(scene.views[v].points);
    }
    const photos::EdgeResult edges = photos::BuildEdges(segments, points);
    for (size_t v = 0; v < scene.views.size(); ++v)
      scene.views[v].edges = edges.edges[v];
    report.edges = edges.stats.edges;
  }

  scene.name = options.name;
  if (scene.name.empty()) {
    fs::path base = fs::weakly_canonical(model_dir, ec);
    // sparse/0 -> the project folder above "sparse".
    while (!base.empty() &&
           (base.filename() == "0" || base.filename() == "sparse" || base.filename().empty()) &&
           base.has_parent_path() && base.parent_path() != base)
      base = base.parent_path();
    scene.name = base.filename().string();
    if (scene.name.empty()) scene.name = "colmap";
  }
  scene.extra["imported_from"] = {{"format", "colmap"},
                                  {"model", report.format == Format::kBinary ? "binary" : "text"},
                                  {"images", std::move(images_json)}};
  return out;
}

std::string FormatImportReport(const ImportReport& r) {
  std::ostringstream s;
  s << "COLMAP " << (r.format == Format::kBinary ? "binary" : "text") << " model: " << r.images
    << " images, " << r.cameras << " cameras, " << r.points << " 3-D points; " << r.observations
    << " observations";
  for (size_t k = 1; k < r.points_by_views.size(); ++k)
    if (r.points_by_views[k]) s << ", " << r.points_by_views[k] << " points in " << k << " views";
  s << "; " << r.edges << " edges from line segments\n";
  for (const std::string& w : r.warnings)
    s << "warning: " << w << "\n";
  return s.str();
}

}  // namespace sv::colmap
