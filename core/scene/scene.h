// The in-memory scene: source views with their matched points and edges (scene format v1,
// proto/scene.md). Pure data; loading and validation live in scene_io.h.
//
// Pixel convention, used everywhere in sparseview: x to the right, y down, the CENTRE of the
// top-left pixel is (0, 0) (the VGG convention), so an image W x H covers [-0.5, W-0.5] x
// [-0.5, H-0.5]. OpenGL window coordinates differ by +0.5; the renderer converts in one place.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sv {

inline constexpr int kSceneFormatVersion = 1;
inline constexpr const char* kSceneFormatName = "sparseview-scene";
// How far (px) a point may lie outside its image and still be accepted (corner detectors can
// report sub-pixel positions just past the border).
inline constexpr double kPointOutsideTolerancePx = 1.0;

using PointId = std::int64_t;

struct ViewPoint {
  PointId id = 0;
  double x = 0.0;
  double y = 0.0;
  // Found by guided matching along its epipolar line (core/matching), not detected and matched:
  // it lies on the epipolar line of the fundamental matrix that placed it by construction, so
  // it takes no part in estimating that geometry (scene.json: "guided": true).
  bool guided = false;
};

struct ViewEdge {
  PointId a = 0;
  PointId b = 0;
};

struct SceneView {
  std::string image;  // Path relative to the scene directory.
  int width = 0;
  int height = 0;
  std::vector<ViewPoint> points;
  std::vector<ViewEdge> edges;
  nlohmann::json extra = nlohmann::json::object();  // Fields this version does not interpret.
  cv::Mat pixels;  // Decoded image (8-bit, 1 or 3 channels BGR), filled by LoadScene.

  // Index of the point with `id` in `points`, or nullopt.
  std::optional<size_t> FindPoint(PointId id) const;
};

struct Scene {
  std::string name;
  std::vector<SceneView> views;
  nlohmann::json extra = nlohmann::json::object();  // Top-level fields not interpreted by v1.
  std::filesystem::path dir;  // Where it was loaded from (empty for an in-memory scene).

  // Number of distinct point ids over all views.
  size_t NumScenePoints() const;
  // Points summed over the views (a point seen in k views counts k times).
  size_t NumObservations() const;
  // Ids seen in both views i and j, ascending.
  std::vector<PointId> SharedPoints(size_t i, size_t j) const;
  // How many ids each pair of views shares: element i * n + j (i < j; n views), all pairs in one
  // pass over the points (a scene summary lists every pair).
  std::vector<int> SharedPointCounts() const;
};

}  // namespace sv
