// Camera paths for fly-by movies (the paper's section 6: "four frames extracted from an mpeg
// movie produced by interpolating three views"): keyframes, each a view specification at a time in
// seconds, and the view of every frame between them. Frames interpolate what their keyframes are:
// t of two views of the same pair and method (a rectified morph stays physically valid), the
// weights of two blends, the parameters of two orbits from the same view (arcs about the scene
// centre), the poses of two cameras (centre linearly, rotation along the geodesic, focal length
// geometrically); anything else, the seed positions of the points both keyframes' seeds share.
//
// {"width", "height", "fps", "keyframes": [{"time": s, "view": {...}}, ...], "sources", "method"}
// (the body of POST /v1/scenes/{name}/movie, the file of `sparseview movie --path`). Frame k is at
// time t_0 + k / fps, k = 0 .. round((t_last - t_0) fps): the last keyframe's view ends the movie.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/views/view_seeds.h"
#include "core/views/view_spec.h"

namespace sv::views {

inline constexpr double kMaxFps = 120.0;
inline constexpr int kMaxKeyframes = 1000;

struct Keyframe {
  double time = 0.0;
  ViewSpec view;
};

struct CameraPath {
  std::optional<int> width;  // Absent: the first keyframe's reference view's size.
  std::optional<int> height;
  double fps = 24.0;
  std::vector<Keyframe> keyframes;  // At least two, strictly increasing times.
  std::optional<std::vector<int>> sources;
  std::optional<std::string> method;
};

// Strict (unknown fields refused, naming them); `extra_fields`: what the caller parses itself.
CameraPath ParseCameraPath(const nlohmann::json& doc, const std::string& source, int num_views,
                           const std::set<std::string>& extra_fields = {});

int FrameCount(const CameraPath& path);
double FrameTime(const CameraPath& path, int frame);

// The novel size of the path (given, or the first keyframe's reference view's).
std::pair<int, int> PathSize(const Scene& scene, const CameraPath& path);

// The sources every frame uses, so that the movie does not jump between source sets: the given
// ones, else those each keyframe's view picks, in order of first use, at most four.
std::vector<int> PathSources(const ViewContext& context, const CameraPath& path);

// The seeds of frame `frame` from `sources`. Throws what SeedsForView throws, the message naming
// the frame and its time.
ViewSeeds SeedsForFrame(const ViewContext& context, const CameraPath& path, int frame,
                        const std::vector<int>& sources);

}  // namespace sv::views
