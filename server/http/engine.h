// The one place where the HTTP service calls the rendering engine (core/pipeline: pair geometry,
// transfer, tessellation, render plan, GL rendering and encoding). Everything else in server/http
// depends only on this header. When no GL context can be created (no EGL or OSMesa driver),
// the service still stores scenes and answers /transfer, while /render answers 503
// "engine_unavailable" with the reason and /readyz says not ready (never a made-up image).
//
// Threads: Prepare runs on the upload worker (PUT) or on whichever thread first needs an evicted
// scene; Transfer and Render run on render workers, each of which owns a WorkerState (its GL
// context, created on that thread).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/scene/scene.h"

namespace sv::server {

struct EngineOptions {
  std::string gl = "auto";  // auto | egl | osmesa (--gl, else $SPARSEVIEW_GL).
};

// Per-scene state that the engine computes once at load (pair geometry, tessellations, order
// graphs, T-junction candidates, GL textures), defined in engine.cc so that the store and the
// handlers do not depend on the engine's modules.
struct EngineSceneState;

struct MemoryEstimate {
  std::size_t cpu_bytes = 0;  // Decoded pixels, points, precomputation.
  std::size_t gpu_bytes = 0;  // Textures (driver memory estimate).
  std::size_t total() const { return cpu_bytes + gpu_bytes; }
};

// A scene ready to serve: immutable once built, shared by every request that uses it (requests
// hold a shared_ptr snapshot, so replacing or deleting the scene never pulls it from under them).
struct LoadedScene {
  Scene scene;                                     // Validated by LoadScene, pixels decoded.
  std::shared_ptr<const EngineSceneState> engine;  // Set by Engine::Prepare.
  MemoryEstimate memory;
  // What the engine adds to the scene summary (GET /v1/scenes/{name}): "pairs" with F residuals,
  // "triangles" per view.
  nlohmann::json engine_summary = nlohmann::json::object();
};

// Output options of POST /render that the server validates (proto/render_request.schema.json).
struct RenderOptions {
  std::string format = "png";  // png | jpeg
  int quality = 0;  // JPEG quality 1..100; 0 = the mode's default (90 still, 75 interactive).
  // The interactive mode (UseInteractiveSettings in core/pipeline/render_novel_view.h): a frame
  // shown while the user moves.
  bool interactive = false;
  std::vector<std::string> overlay;  // triangles, gaps, uncertainty, epipolar.
  // Uncovered pixels of a JPEG (PNG leaves them transparent), RGB.
  std::array<int, 3> background = {0, 0, 0};
};

struct RenderOutput {
  std::string bytes;         // Encoded image.
  std::string content_type;  // image/png or image/jpeg.
  // Stage name -> milliseconds, in pipeline order (transfer, plan, draw, readback, encode, ...);
  // becomes the Server-Timing header.
  std::vector<std::pair<std::string, double>> timing_ms;
  // The plan's triangle counts (the names of `render --report`'s "triangles", by name) and the
  // source views drawn: the X-Sparseview-Triangles and X-Sparseview-Sources headers.
  std::vector<std::pair<std::string, int>> triangles;
  std::vector<int> sources;
};

// A movie above the server's limits (--movie-limit, --movie-max-frames): HTTP 413.
class RequestTooLarge : public std::runtime_error {
 public:
  RequestTooLarge(const std::string& message, std::string field)
      : std::runtime_error(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

struct MovieLimitOptions {
  double max_megapixels = 400.0;  // frames x width x height / 1e6
  int max_frames = 3000;
};

struct MovieOutput {
  std::string bytes;  // video/mp4
  int frames = 0;
  int width = 0;
  int height = 0;
  double fps = 0.0;
  std::vector<int> sources;
  std::vector<std::pair<std::string, double>> timing_ms;
};

// The engine is not part of this build, or could not start (no GL context): HTTP 503.
class EngineUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// State of one render worker: its GL context and per-context renderer. Defined in engine.cc.
class WorkerState {
 public:
  virtual ~WorkerState() = default;
};

class Engine {
 public:
  explicit Engine(EngineOptions options);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // Whether transfers / renders can run (renders: the GL share group was created).
  static bool TransferBuilt() { return true; }
  bool RenderAvailable() const;

  // What, besides the scene and the request, decides a render's bytes (render_cache.h): the
  // binary's build id and the GL renderer and version.
  std::string RendererIdentity() const;

  // Readiness for GET /readyz: {"ok": bool, "detail": "..."}; checks the GL share group when
  // rendering is built.
  nlohmann::json Readiness() const;

  // Called on each render worker's thread once, before its first job. Never throws: a worker
  // whose GL context fails gets a state whose renders throw EngineUnavailable with the reason.
  std::unique_ptr<WorkerState> CreateWorkerState() const;

  // Everything computed once per scene at load (pair geometry, tessellations, textures) and the
  // memory estimate. Throws GeometryError for a scene the geometry refuses (HTTP 422 on PUT).
  std::shared_ptr<const LoadedScene> Prepare(Scene scene) const;
  // The memory `scene` holds now: what Prepare counted plus what requests have added since (the
  // meshes of new sets of source views, densified subsets, photo-consistency's grey images). The
  // store re-counts a scene with it after every request, so the budget bounds what is really held.
  MemoryEstimate Measure(const LoadedScene& scene) const;

  // POST /transfer: `seeds` is the seeds document ({"width","height","seeds",["sources"]}); returns
  // the transfer report. Throws InputError (400), GeometryError (422), EngineUnavailable (503).
  nlohmann::json Transfer(const LoadedScene& scene, const nlohmann::json& seeds) const;

  // POST /render on a worker: the seeds document, or a view request with "view" instead of
  // "seeds" (core/views), plus the render options. Same exceptions as Transfer.
  RenderOutput Render(WorkerState& worker, const LoadedScene& scene, const nlohmann::json& seeds,
                      const RenderOptions& options) const;

  // POST /seeds: a view request ({"width", "height", "view", "sources", "method"}, core/views)
  // -> the seeds document with its validity report under "report". Same exceptions as Transfer.
  nlohmann::json Seeds(const LoadedScene& scene, const nlohmann::json& body) const;

  // POST /movie before it is queued: the body parsed against the scene's views and its size
  // checked (RequestTooLarge), so a refused movie costs no render worker.
  static void CheckMovie(const Scene& meta, const nlohmann::json& body,
                         const MovieLimitOptions& limits);
  // POST /movie on a worker: every frame rendered and encoded (H.264 in MP4, faststart).
  MovieOutput Movie(WorkerState& worker, const LoadedScene& scene, const nlohmann::json& body,
                    const MovieLimitOptions& limits) const;

  // Writes the built-in demo scene (core/synth, house with an occluding box) into `dir` (an
  // empty directory); returns true.
  static bool WriteDemoScene(const std::filesystem::path& dir);

  struct Impl;

 private:
  EngineOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sv::server
