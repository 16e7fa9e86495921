// Fly-by movies (the paper's section 6, Fig. 12: "four frames extracted from an mpeg movie
// produced by interpolating three views"): every frame of a camera path (core/views/
// camera_path.h) turned into seeds, rendered by the pipeline like any other request, and encoded
// as H.264 in MP4 (mp4.h). One set of sources for the whole movie, so frames do not jump between
// source views. Used by `sparseview movie` and POST /v1/scenes/{name}/movie alike.
//
// Size limit: frames x width x height at most MovieLimits::max_megapixels (default 400: 900
// frames at 768x576, 190 at 1920x1080) and at most max_frames frames; a larger movie is refused
// before any work with MovieTooLarge (HTTP 413), since it would hold a render worker for minutes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/renderer.h"
#include "core/render/scene_textures.h"
#include "core/util/error.h"
#include "core/views/camera_path.h"
#include "core/views/self_calibration.h"

namespace sv::movie {

inline constexpr double kDefaultMaxMegapixels = 400.0;
inline constexpr int kDefaultMaxFrames = 3000;

struct MovieLimits {
  double max_megapixels = kDefaultMaxMegapixels;  // frames x width x height / 1e6
  int max_frames = kDefaultMaxFrames;
};

// A movie above the limits: InputError so the command line exits 2; the server answers 413.
class MovieTooLarge : public InputError {
 public:
  using InputError::InputError;
};

struct MovieRequest {
  views::CameraPath path;
  int crf = 20;
  std::array<std::uint8_t, 3> background = {0, 0, 0};  // RGB of uncovered pixels
};

// The camera path plus "crf" (0..51) and "background" ("#rrggbb" or [r, g, b]); strict.
MovieRequest ParseMovieRequest(const nlohmann::json& doc, const std::string& source, int num_views);

// MovieTooLarge naming the limit and the request's figures.
void CheckMovieLimits(const MovieRequest& request, int width, int height,
                      const MovieLimits& limits);

struct MovieResult {
  int frames = 0;
  int width = 0;
  int height = 0;
  double fps = 0.0;
  std::vector<int> sources;
  std::vector<std::string> warnings;  // Distinct warnings of the frames' requests.
  TimingList timing_ms;               // "seeds", "plan", "draw", "encode", "total" (sums)
  std::uintmax_t bytes = 0;
};

using MovieProgress = std::function<void(int done, int total)>;

// Renders `request` into `out` (written completely, or removed on failure). Throws what the
// view requests throw (GeometryError naming the frame), MovieTooLarge, std::runtime_error from
// the encoder.
MovieResult RenderMovie(const Scene& scene, const ScenePrecomputation& pre,
                        const views::CalibrationCache& calibrations, render::Renderer& renderer,
                        const render::SceneTextures& textures, const MovieRequest& request,
                        const MovieLimits& limits, const std::filesystem::path& out,
                        const MovieProgress& progress = {});

}  // namespace sv::movie
