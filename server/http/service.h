// The API v1 request handlers (proto/openapi.yaml): a route table, the checks made on a request's
// header before its body is read, and Handle, a plain function from a complete Request to one
// Response, so tests drive every route without sockets. Scene uploads run on the upload queue,
// transfers and renders on the render queue (each worker with its GL context); a full queue is
// answered 503 with Retry-After at once.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "server/http/engine.h"
#include "server/http/message.h"
#include "server/http/metrics.h"
#include "server/http/render_cache.h"
#include "server/http/scene_store.h"
#include "server/http/work_queue.h"

namespace sv::server {

class Logger;
class PhotoImportJobs;

// A spooled upload file, deleted when the last holder is done with it.
struct TempFile {
  std::filesystem::path path;
  TempFile() = default;
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile();
};

inline constexpr std::size_t kDefaultJsonBodyLimit = 1u << 20;  // transfer, render: 1 MiB.
inline constexpr std::size_t kDefaultUploadLimit = 256u << 20;  // PUT scene: 256 MiB.
inline constexpr int kRetryAfterSeconds = 1;
// POST .../seeds with a photo: 32 MiB.
inline constexpr std::size_t kDefaultImageBodyLimit = 32u << 20;
inline constexpr std::size_t kDefaultRenderCacheBytes = 64u << 20;

struct ServiceOptions {
  std::string token;                      // Bearer token for PUT and DELETE; empty: open.
  std::vector<std::string> cors_origins;  // Allowed browser origins ("*": any); empty: CORS off.
  std::size_t json_body_limit = kDefaultJsonBodyLimit;
  std::size_t upload_limit = kDefaultUploadLimit;
  MovieLimitOptions movie;  // POST /movie: larger movies are refused with 413.
  // X-Sparseview-Replica on every response: which replica answered (behind a load balancer).
  std::string replica;
  std::size_t image_body_limit = kDefaultImageBodyLimit;
  // Encoded render answers kept for repeated requests (server/http/render_cache.h); 0: none.
  std::size_t render_cache_bytes = kDefaultRenderCacheBytes;
};

// kJsonOrImage: JSON or a photo (image/*, read into memory), by Content-Type (POST .../seeds: a
// view specification, or a photo that is not in the scene).
enum class BodyKind { kNone, kJson, kUpload, kJsonOrImage };

struct RouteSpec {
  const char* method;
  const char* pattern;  // "/v1/scenes/{name}"; {x} matches one path segment.
  const char* operation_id;
  BodyKind body;
  bool needs_token;
  std::vector<int> statuses;  // Every status this route answers; proto/openapi.yaml lists the same.
};

// The API v1 routes, in proto/openapi.yaml order.
const std::vector<RouteSpec>& Routes();
// Statuses any request can get besides its route's: unknown path (404), wrong method (405), a body
// above the route's limit (413), a read or request timeout (408), headers above the limit (431),
// an internal error (500). proto/openapi.yaml lists them as x-sparseview-any-route-statuses.
const std::vector<int>& AnyRouteStatuses();

struct RouteMatch {
  const RouteSpec* route = nullptr;  // null: no route for this method and path.
  std::map<std::string, std::string> params;
  bool path_known = false;  // Some route has this path (with another method): 405.
  std::string allow;        // The methods that path accepts, for the Allow header.
};
RouteMatch MatchRoute(const std::string& method, const std::string& path);

// Constant-time comparison (time depends only on the length of `secret`).
bool ConstantTimeEquals(const std::string& given, const std::string& secret);

// The render options of a POST /render body (format, quality, overlay, background); throws
// ApiError 400 naming the field.
RenderOptions ParseRenderOptions(const nlohmann::json& body);

class Service {
 public:
  Service(ServiceOptions options, SceneStore& store, const Engine& engine, WorkQueue& render_queue,
          WorkQueue& upload_queue, Metrics& metrics, Logger& log);

  // Checks that need only the header (route, method, token, content type, declared length), made
  // before the body is read so that a refused upload is not read at all. An error response means:
  // send it and close the connection.
  std::optional<Response> CheckHead(const Request& head, std::optional<std::uint64_t> length) const;
  // Bytes the body of a request to this route may have, and whether it is spooled to a file.
  // `head` (its Content-Type) picks the limit where a route takes JSON or a photo.
  std::size_t BodyLimit(const RouteMatch& match, const Request& head) const;
  static bool SpoolsToFile(const RouteMatch& match);

  // Answers a complete request: calls `done` exactly once, on this thread or on a worker thread.
  void Handle(Request request, std::function<void(Response)> done);

  // The request log line and the metrics, once the response is sent.
  void Record(const Request& request, const Response& response, double seconds,
              std::uint64_t bytes_in, std::uint64_t bytes_out) const;

  // While draining (SIGTERM), /readyz answers 503 and every response closes its connection.
  void SetDraining() { draining_ = true; }
  bool draining() const { return draining_.load(); }

  const ServiceOptions& options() const { return options_; }
  // Photo imports (PUT of a tar of plain photos, GET /v1/jobs/{id}); without it such an upload
  // is refused (400) and no job exists.
  void SetPhotoImports(PhotoImportJobs* imports) { imports_ = imports; }
  Metrics& metrics() const { return metrics_; }

 private:
  Response Dispatch(const Request& req, const RouteMatch& m,
                    const std::shared_ptr<TempFile>& upload,
                    const std::function<void(Response)>& done, bool* deferred);
  Response Readyz() const;
  Response MetricsText() const;
  Response ListScenes() const;
  Response SceneSummary(const std::string& name) const;
  Response ViewImage(const std::string& name, const std::string& index) const;
  // The seeds document that renders view `index` from the other views.
  Response ViewSeeds(const std::string& name, const std::string& index) const;
  Response DeleteScene(const std::string& name);
  void PutScene(const Request& req, std::shared_ptr<TempFile> upload, const std::string& name,
                std::function<void(Response)> done);
  void Compute(const Request& req, const std::string& name, bool render,
               std::function<void(Response)> done);
  // POST /seeds (a view specification's seeds and validity report) and POST /movie (an MP4 of a
  // camera path), on the render queue: server/http/view_handlers.cc.
  void ComputeView(const Request& req, const std::string& name, bool movie,
                   std::function<void(Response)> done);
  // GET /v1/jobs/{id} (server/http/service_jobs.cc).
  Response GetJob(const std::string& id) const;
  // POST /v1/scenes/{name}/seeds with a photo (server/http/service_seeds.cc): the seeds that
  // render that photo's viewpoint, computed on the render queue.
  void PhotoSeeds(const Request& req, const std::string& name, std::function<void(Response)> done);
  // The one way a handler runs scene work on the render queue: `work` gets the loaded scene
  // (queue wait and load timed into `timing`, which it extends); afterwards the scene's memory is
  // re-counted (a request may grow its caches), the stages go to the metrics and Server-Timing,
  // anything thrown is mapped by ErrorFromException, and `done` is called once. A full queue
  // throws 503 overloaded at once.
  using StageTimes = std::vector<std::pair<std::string, double>>;
  using SceneWork = std::function<void(WorkerState* worker, const LoadedScene& scene, Response& r,
                                       StageTimes& timing)>;
  void RunOnRenderQueue(const SceneSnapshot& v, const std::string& name, SceneWork work,
                        std::function<void(Response)> done);
  void Finish(const Request& req, Response& resp) const;  // CORS, request id, close.

  ServiceOptions options_;
  SceneStore& store_;
  const Engine& engine_;
  WorkQueue& render_queue_;
  WorkQueue& upload_queue_;
  Metrics& metrics_;
  Logger& log_;
  std::atomic<bool> draining_{false};
  PhotoImportJobs* imports_ = nullptr;
  RenderCache render_cache_;
};

// Maps what the engine and the store throw to API errors, in one place: ApiError as it is,
// TarError 400 invalid_tar, GeometryError 422 geometry_refused, InputError 400 invalid_input,
// EngineUnavailable 503 engine_unavailable, anything else 500 internal.
Response ErrorFromException(std::exception_ptr error);

// The scene summary document of GET /v1/scenes/{name} (proto/scene_summary.schema.json).
nlohmann::json SummarizeScene(const SceneStore& store, const SceneSnapshot& version);

}  // namespace sv::server
