// COLMAP sparse models (Schoenberger and Frahm 2016; the format of colmap doc/format.rst): the
// text form (cameras.txt, images.txt, points3D.txt) and the binary form (cameras.bin, images.bin,
// points3D.bin), read strictly and written back. sparseview imports the 2-D observations and the
// tracks (import.h); poses, intrinsics and 3-D points are kept here only to validate the model and
// to write it.
//
// Pixel convention: COLMAP's, the centre of the top-left pixel at (0.5, 0.5). The importer
// converts to scene.h's (0, 0); nothing in this file converts.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace sv::colmap {

inline constexpr std::int64_t kInvalidPoint3D = -1;  // Text "-1"; binary UINT64_MAX.

struct Camera {
  std::uint32_t id = 0;
  std::string model;  // "SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "OPENCV", ...
  std::uint64_t width = 0, height = 0;
  std::vector<double> params;
};

struct Point2D {
  double x = 0, y = 0;  // COLMAP pixels: top-left pixel centre (0.5, 0.5).
  std::int64_t point3D_id = kInvalidPoint3D;
};

struct Image {
  std::uint32_t id = 0;
  Eigen::Vector4d qvec = {1, 0, 0, 0};  // Hamilton (w, x, y, z), world-to-camera rotation.
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  std::uint32_t camera_id = 0;
  std::string name;
  std::vector<Point2D> points2D;
};

struct TrackElement {
  std::uint32_t image_id = 0;
  std::uint32_t point2D_idx = 0;  // 0-based into that image's points2D.
};

struct Point3D {
  std::uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::uint8_t r = 0, g = 0, b = 0;
  double error = 0.0;
  std::vector<TrackElement> track;
};

struct Model {
  std::map<std::uint32_t, Camera> cameras;
  std::map<std::uint32_t, Image> images;
  std::map<std::uint64_t, Point3D> points3D;
  // Where each item was read ("images.txt:12", "images.bin: image 3 (id 7)"), for messages.
  std::map<std::uint32_t, std::string> image_where;
  std::map<std::uint64_t, std::string> point_where;
};

// Number of parameters of a camera model name; -1 for an unknown model.
int NumParams(const std::string& model);
// Binary model id <-> name (colmap/sensor/models.h); empty / -1 when unknown.
std::string ModelName(int model_id);
int ModelId(const std::string& model);

enum class Format { kAuto, kText, kBinary };

// Reads the model in `dir`: kAuto takes the binary files when all three exist, else the text
// ones. Throws InputError naming the file and line (text) or the record (binary) and what is
// accepted: missing files, malformed numbers, unknown camera models, wrong parameter counts,
// duplicate ids, an image naming an unknown camera, a track naming an unknown image or an
// observation out of range or pointing elsewhere, truncated binary files.
Model ReadModel(const std::filesystem::path& dir, Format format = Format::kAuto,
                Format* used = nullptr);

// Writes the model (numbers with 17 significant digits: a round trip is exact).
void WriteModelText(const Model& model, const std::filesystem::path& dir);
void WriteModelBinary(const Model& model, const std::filesystem::path& dir);

}  // namespace sv::colmap
