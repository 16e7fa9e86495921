#include "server/http/service.h"

#include <filesystem>
#include <set>

#include "core/util/error.h"
#include "core/util/strings.h"
#include "server/http/handler_support.h"
#include "server/http/log.h"
#include "server/viewer/viewer_page.h"

namespace sv::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::string> Segments(const std::string& path) {
  std::vector<std::string> out;
  size_t pos = 1;                                       // Paths start with '/'.
  if (path.empty() || path[0] != '/') return {"\x01"};  // Matches nothing.
  while (pos <= path.size()) {
    size_t slash = path.find('/', pos);
    if (slash == std::string::npos) slash = path.size();
    out.push_back(path.substr(pos, slash - pos));
    pos = slash + 1;
  }
  return out;
}

bool MatchPattern(const std::string& pattern, const std::vector<std::string>& segs,
                  std::map<std::string, std::string>* params) {
  const std::vector<std::string> pat = Segments(pattern);
  if (pat.size() != segs.size()) return false;
  std::map<std::string, std::string> p;
  for (size_t i = 0; i < pat.size(); ++i) {
    if (pat[i].size() > 2 && pat[i].front() == '{' && pat[i].back() == '}') {
      if (segs[i].empty()) return false;
      p[pat[i].substr(1, pat[i].size() - 2)] = segs[i];
    } else if (pat[i] != segs[i]) {
      return false;
    }
  }
  if (params) *params = std::move(p);
  return true;
}

std::string MediaType(std::string_view content_type) {
  std::string t(content_type.substr(0, content_type.find(';')));
  while (!t.empty() && t.back() == ' ')
    t.pop_back();
  return AsciiLower(std::move(t));
}

// A photo body (image/*) on a route that takes JSON or a photo (POST .../seeds).
bool IsImageBody(const Request& req) {
  return MediaType(req.Header("content-type")).rfind("image/", 0) == 0;
}

void RequireValidName(const std::string& name) {
  if (!IsValidSceneName(name))
    throw ApiError(400, "invalid_name",
                   "invalid scene name \"" + name.substr(0, 80) +
                       "\" (accepted: 1-64 characters of A-Z a-z 0-9 . _ -, starting with a letter "
                       "or digit)",
                   "name");
}

}  // namespace

Response ErrorFromException(std::exception_ptr e) {
  try {
    std::rethrow_exception(e);
  } catch (const ApiError& err) {
    return ErrorResponse(err);
  } catch (const TarError& err) {
    return ErrorResponse(400, "invalid_tar", err.what(), err.field());
  } catch (const GeometryError& err) {
    return ErrorResponse(422, "geometry_refused", err.what(), err.field());
  } catch (const InputError& err) {
    return ErrorResponse(400, "invalid_input", err.what(), err.field());
  } catch (const EngineUnavailable& err) {
    return ErrorResponse(503, "engine_unavailable", err.what());
  } catch (const std::exception& err) {
    return ErrorResponse(500, "internal", err.what());
  } catch (...) {
    return ErrorResponse(500, "internal", "unknown error");
  }
}

TempFile::~TempFile() {
  if (!path.empty()) {
    std::error_code ec;
    fs::remove(path, ec);
  }
}

const std::vector<RouteSpec>& Routes() {
  static const std::vector<RouteSpec> routes = {
      {"GET", "/", "viewer", BodyKind::kNone, false, {200}},
      {"GET", "/healthz", "healthz", BodyKind::kNone, false, {200}},
      {"GET", "/readyz", "readyz", BodyKind::kNone, false, {200, 503}},
      {"GET", "/metrics", "metrics", BodyKind::kNone, false, {200}},
      {"GET", "/v1/scenes", "listScenes", BodyKind::kNone, false, {200}},
      {"GET", "/v1/scenes/{name}", "getScene", BodyKind::kNone, false, {200, 400, 404}},
      {"PUT",
       "/v1/scenes/{name}",
       "putScene",
       BodyKind::kUpload,
       true,
       {200, 201, 202, 400, 401, 413, 415, 422, 503}},
      {"DELETE", "/v1/scenes/{name}", "deleteScene", BodyKind::kNone, true, {204, 400, 401, 404}},
      {"GET",
       "/v1/scenes/{name}/views/{i}/image",
       "getViewImage",
       BodyKind::kNone,
       false,
       {200, 400, 404}},
      {"GET",
       "/v1/scenes/{name}/views/{i}/seeds",
       "getViewSeeds",
       BodyKind::kNone,
       false,
       {200, 400, 404}},
      {"POST",
       "/v1/scenes/{name}/transfer",
       "transfer",
       BodyKind::kJson,
       false,
       {200, 400, 404, 413, 415, 422, 503}},
      {"POST",
       "/v1/scenes/{name}/render",
       "render",
       BodyKind::kJson,
       false,
       {200, 304, 400, 404, 413, 415, 422, 503}},
      // A view specification's seeds (application/json; server/http/view_handlers.cc) or the
      // seeds of a photo that is not in the scene (image/*; server/http/service_seeds.cc).
      {"POST",
       "/v1/scenes/{name}/seeds",
       "postSeeds",
       BodyKind::kJsonOrImage,
       false,
       {200, 400, 404, 413, 415, 422, 503}},
      {"POST",
       "/v1/scenes/{name}/movie",
       "postMovie",
       BodyKind::kJson,
       false,
       {200, 400, 404, 413, 415, 422, 503}},
      // Background jobs: photo imports started by PUT (server/http/service_jobs.cc).
      {"GET", "/v1/jobs/{id}", "getJob", BodyKind::kNone, false, {200, 400, 404}},
  };
  return routes;
}

const std::vector<int>& AnyRouteStatuses() {
  static const std::vector<int> s = {404, 405, 408, 413, 431, 500};
  return s;
}

RouteMatch MatchRoute(const std::string& method, const std::string& path) {
  RouteMatch m;
  const auto segs = Segments(path);
  std::set<std::string> allowed;
  for (const RouteSpec& r : Routes()) {
    std::map<std::string, std::string> params;
    if (!MatchPattern(r.pattern, segs, &params)) continue;
    m.path_known = true;
    allowed.insert(r.method);
    if (method == r.method && !m.route) {
      m.route = &r;
      m.params = std::move(params);
    }
  }
  for (const auto& a : allowed)
    m.allow += (m.allow.empty() ? "" : ", ") + a;
  return m;
}

bool ConstantTimeEquals(const std::string& given, const std::string& secret) {
  volatile unsigned char diff = given.size() == secret.size() ? 0 : 1;
  for (size_t i = 0; i < secret.size(); ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff = static_cast<unsigned char>(diff | (g ^ static_cast<unsigned char>(secret[i])));
  }
  return diff == 0 && !secret.empty();
}

Service::Service(ServiceOptions options, SceneStore& store, const Engine& engine,
                 WorkQueue& render_queue, WorkQueue& upload_queue, Metrics& metrics, Logger& log)
    : options_(std::move(options)),
      store_(store),
      engine_(engine),
      render_queue_(render_queue),
      upload_queue_(upload_queue),
      metrics_(metrics),
      log_(log),
      render_cache_(options_.render_cache_bytes) {}

std::size_t Service::BodyLimit(const RouteMatch& m, const Request& head) const {
  if (m.route && m.route->body == BodyKind::kUpload) return options_.upload_limit;
  if (m.route && m.route->body == BodyKind::kJsonOrImage && IsImageBody(head))
    return options_.image_body_limit;
  return options_.json_body_limit;
}

bool Service::SpoolsToFile(const RouteMatch& m) {
  return m.route && m.route->body == BodyKind::kUpload;
}

std::optional<Response> Service::CheckHead(const Request& head,
                                           std::optional<std::uint64_t> length) const {
  const RouteMatch m = MatchRoute(head.method, head.Path());
  Response r;
  if (head.method == "OPTIONS" && m.path_known) return std::nullopt;  // Preflight: Handle.
  if (!m.route) {
    if (m.path_known) {
      r = ErrorResponse(
          405, "method_not_allowed",
          head.method + " is not allowed on " + head.Path() + " (allowed: " + m.allow + ")");
      r.headers.push_back({"Allow", m.allow});
    } else {
      r = ErrorResponse(404, "not_found", "no such endpoint: " + head.Path().substr(0, 200));
    }
    return r;
  }
  r.route = m.route->pattern;
  if (m.route->needs_token && !options_.token.empty()) {
    const std::string_view auth = head.Header("authorization");
    const std::string_view scheme = "Bearer ";
    if (auth.empty()) {
      r = ErrorResponse(401, "unauthorized",
                        std::string(m.route->method) + " needs \"Authorization: Bearer <token>\"");
      r.headers.push_back({"WWW-Authenticate", "Bearer realm=\"sparseview\""});
      return r;
    }
    if (auth.size() < scheme.size() || auth.substr(0, scheme.size()) != scheme ||
        !ConstantTimeEquals(std::string(auth.substr(scheme.size())), options_.token)) {
      r = ErrorResponse(401, "unauthorized", "the bearer token is not valid");
      r.headers.push_back(
          {"WWW-Authenticate", "Bearer realm=\"sparseview\", error=\"invalid_token\""});
      return r;
    }
  }
  if (m.route->body == BodyKind::kUpload) {
    const std::string t = MediaType(head.Header("content-type"));
    if (t != "application/x-tar" && t != "application/tar")
      return ErrorResponse(415, "unsupported_media_type",
                           "the body must be a tar archive with Content-Type: application/x-tar "
                           "(got \"" +
                               std::string(head.Header("content-type")).substr(0, 80) +
                               "\"); make it with: tar -C SCENE_DIR -cf - .",
                           "content-type");
  } else if (m.route->body == BodyKind::kJsonOrImage) {
    const std::string t = MediaType(head.Header("content-type"));
    if (!t.empty() && t != "application/json" && t.rfind("image/", 0) != 0)
      return ErrorResponse(415, "unsupported_media_type",
                           "the body must be a view specification (Content-Type: "
                           "application/json) or a photo of the scene (image/jpeg, image/png or "
                           "image/x-portable-graymap), got \"" +
                               std::string(head.Header("content-type")).substr(0, 80) + "\"",
                           "content-type");
  } else if (m.route->body == BodyKind::kJson) {
    const std::string t = MediaType(head.Header("content-type"));
    if (!t.empty() && t != "application/json")
      return ErrorResponse(415, "unsupported_media_type",
                           "the body must be JSON (Content-Type: application/json), got \"" +
                               std::string(head.Header("content-type")).substr(0, 80) + "\"",
                           "content-type");
  }
  if (length && *length > BodyLimit(m, head))
    return ErrorResponse(413, "payload_too_large",
                         "the body has " + std::to_string(*length) + " bytes; this route accepts " +
                             std::to_string(BodyLimit(m, head)) + " at most",
                         "body");
  return std::nullopt;
}

void Service::Handle(Request req, std::function<void(Response)> done) {
  // A spooled upload is removed when this guard goes: at the end of Handle when the request is
  // refused, or when the upload job that took it over is done.
  std::shared_ptr<TempFile> upload;
  if (!req.body_file.empty()) {
    upload = std::make_shared<TempFile>();  // Not from a temporary: its destructor deletes.
    upload->path = req.body_file;
  }
  const RouteMatch m = MatchRoute(req.method, req.Path());
  Request head = req;  // What Finish needs, without the body.
  head.body.clear();
  auto finish = [this, head = std::move(head), done,
                 route = m.route ? m.route->pattern : "unmatched"](Response r) {
    if (r.route == "unmatched") r.route = route;
    Finish(head, r);
    done(std::move(r));
  };
  if (req.method == "OPTIONS" && m.path_known) {  // CORS preflight (or a plain OPTIONS).
    Response r;
    r.status = 204;
    r.content_type.clear();
    r.route = "preflight";
    r.headers.push_back({"Allow", m.allow});
    finish(std::move(r));
    return;
  }
  const std::uint64_t length =
      req.body_file.empty() ? req.body.size()
                            : static_cast<std::uint64_t>(std::filesystem::file_size(req.body_file));
  if (auto refused = CheckHead(req, length)) {
    upload.reset();  // Removed before the reply goes out.
    finish(std::move(*refused));
    return;
  }
  bool deferred = false;
  Response r;
  try {
    r = Dispatch(req, m, upload, finish, &deferred);
  } catch (...) {
    r = ErrorFromException(std::current_exception());
  }
  if (!deferred) {
    upload.reset();  // Refused: removed before the reply goes out (a queued job holds its own).
    finish(std::move(r));
  }
}

Response Service::Dispatch(const Request& req, const RouteMatch& m,
                           const std::shared_ptr<TempFile>& upload,
                           const std::function<void(Response)>& done, bool* deferred) {
  const std::string id = m.route->operation_id;
  const auto param = [&](const char* k) { return m.params.at(k); };
  if (id == "viewer") {
    Response r;
    r.status = 200;
    r.body = std::string(ViewerPage());
    r.content_type = "text/html; charset=utf-8";
    return r;
  }
  if (id == "healthz")
    return JsonResponse(200, {{"status", "ok"}, {"scenes_loaded", store_.opened()}});
  if (id == "readyz") return Readyz();
  if (id == "metrics") return MetricsText();
  if (id == "listScenes") return ListScenes();
  if (id == "getJob") return GetJob(param("id"));
  RequireValidName(param("name"));
  if (id == "getScene") return SceneSummary(param("name"));
  if (id == "getViewImage") return ViewImage(param("name"), param("i"));
  if (id == "getViewSeeds") return ViewSeeds(param("name"), param("i"));
  if (id == "deleteScene") return DeleteScene(param("name"));
  // Queued: the worker answers through `done`. Until they return, these throw their refusals.
  if (id == "putScene") {
    PutScene(req, upload, param("name"), done);
  } else if (id == "postSeeds" && IsImageBody(req)) {
    PhotoSeeds(req, param("name"), done);
  } else if (id == "postSeeds" || id == "postMovie") {
    ComputeView(req, param("name"), id == "postMovie", done);
  } else {
    Compute(req, param("name"), id == "render", done);
  }
  *deferred = true;
  return {};
}

Response Service::Readyz() const {
  json checks = json::object();
  std::vector<std::string> failing;
  checks["scenes_loaded"] = store_.opened();
  if (!store_.opened()) failing.push_back("the scene store is still loading");
  const json engine = engine_.Readiness();
  checks["engine"] = engine;
  if (!engine.value("ok", false)) failing.push_back(engine.value("detail", "engine not ready"));
  checks["draining"] = draining();
  if (draining()) failing.push_back("the server is shutting down");
  if (failing.empty()) return JsonResponse(200, {{"ready", true}, {"checks", checks}});
  std::string msg = "not ready: ";
  for (size_t i = 0; i < failing.size(); ++i)
    msg += (i ? "; " : "") + failing[i];
  return ErrorResponse(503, "not_ready", msg);
}

Response Service::MetricsText() const {
  const StoreStats s = store_.Stats();
  std::vector<Sample> samples = {
      {"sparseview_scenes", "gauge", "Stored scenes, and how many are loaded in memory.",
       "state=\"stored\"", static_cast<double>(s.scenes)},
      {"sparseview_scenes", "gauge", "", "state=\"loaded\"", static_cast<double>(s.loaded)},
      {"sparseview_scene_memory_bytes", "gauge",
       "Estimated memory of the loaded scenes (pixels, precomputation, textures).", "",
       static_cast<double>(s.memory_bytes)},
      {"sparseview_scene_memory_budget_bytes", "gauge", "--max-scene-memory.", "",
       static_cast<double>(s.budget_bytes)},
      {"sparseview_scene_loads_total", "counter", "Scene loads from disk (start and reloads).", "",
       static_cast<double>(s.loads)},
      {"sparseview_scene_evictions_total", "counter", "Scenes evicted from memory (LRU).", "",
       static_cast<double>(s.evictions)},
      {"sparseview_scene_load_failures_total", "counter", "Stored scenes that failed to load.", "",
       static_cast<double>(s.load_failures)},
      {"sparseview_store_syncs_total", "counter",
       "Re-reads of the shared store after another replica changed it.", "",
       static_cast<double>(s.syncs)},
      // What the HorizontalPodAutoscaler scales on (deploy/k8s): the render and transfer work
      // this replica has accepted and not yet answered, running or waiting.
      {"sparseview_renders_in_flight", "gauge",
       "Renders and transfers running or waiting for a worker on this replica.", "",
       static_cast<double>(render_queue_.busy()) + static_cast<double>(render_queue_.depth())},
  };
  const RenderCacheStats c = render_cache_.Stats();
  samples.push_back({"sparseview_render_cache_requests_total", "counter",
                     "Render requests answered from the render cache (hit), rendered (miss), or "
                     "answered 304 to If-None-Match (not_modified).",
                     "result=\"hit\"", static_cast<double>(c.hits)});
  samples.push_back({"sparseview_render_cache_requests_total", "counter", "", "result=\"miss\"",
                     static_cast<double>(c.misses)});
  samples.push_back({"sparseview_render_cache_requests_total", "counter", "",
                     "result=\"not_modified\"", static_cast<double>(c.not_modified)});
  samples.push_back({"sparseview_render_cache_entries", "gauge", "Encoded renders kept.", "",
                     static_cast<double>(c.entries)});
  samples.push_back({"sparseview_render_cache_bytes", "gauge",
                     "Bytes the kept renders take (budget: --render-cache).", "",
                     static_cast<double>(c.bytes)});
  samples.push_back({"sparseview_render_cache_evictions_total", "counter",
                     "Renders dropped from the cache to keep it within its budget.", "",
                     static_cast<double>(c.evictions)});
  for (const WorkQueue* q : {&render_queue_, &upload_queue_}) {
    const std::string l = "queue=\"" + q->name() + "\"";
    samples.push_back({"sparseview_queue_depth", "gauge", "Jobs waiting for a worker.", l,
                       static_cast<double>(q->depth())});
  }
  for (const WorkQueue* q : {&render_queue_, &upload_queue_})
    samples.push_back({"sparseview_queue_busy_workers", "gauge", "Workers running a job.",
                       "queue=\"" + q->name() + "\"", static_cast<double>(q->busy())});
  for (const WorkQueue* q : {&render_queue_, &upload_queue_})
    samples.push_back({"sparseview_queue_capacity", "gauge", "Jobs that may wait.",
                       "queue=\"" + q->name() + "\"", static_cast<double>(q->capacity())});
  for (const WorkQueue* q : {&render_queue_, &upload_queue_})
    samples.push_back({"sparseview_queue_workers", "gauge", "Worker threads.",
                       "queue=\"" + q->name() + "\"", static_cast<double>(q->workers())});
  for (const WorkQueue* q : {&render_queue_, &upload_queue_})
    samples.push_back({"sparseview_queue_rejected_total", "counter",
                       "Jobs refused because the queue was full (503).",
                       "queue=\"" + q->name() + "\"", static_cast<double>(q->rejected())});
  Response r;
  r.content_type = "text/plain; version=0.0.4; charset=utf-8";
  r.body = metrics_.Render(samples);
  return r;
}

void Service::Finish(const Request& req, Response& r) const {
  if (!req.request_id.empty()) r.headers.push_back({"X-Request-Id", req.request_id});
  if (draining()) r.close = true;
  const std::string origin(req.Header("origin"));
  if (origin.empty() || options_.cors_origins.empty()) return;
  bool any = false, listed = false;
  for (const auto& o : options_.cors_origins) {
    any = any || o == "*";
    listed = listed || o == origin;
  }
  if (!any && !listed) return;
  r.headers.push_back({"Access-Control-Allow-Origin", listed ? origin : "*"});
  r.headers.push_back({"Vary", "Origin"});
  r.headers.push_back({"Access-Control-Expose-Headers",
                       "Server-Timing, Retry-After, Location, X-Request-Id, "
                       "X-Sparseview-Triangles, X-Sparseview-Sources, X-Sparseview-Replica, ETag"});
  if (req.method == "OPTIONS") {
    r.headers.push_back({"Access-Control-Allow-Methods", "GET, PUT, DELETE, POST, OPTIONS"});
    r.headers.push_back({"Access-Control-Allow-Headers",
                         "Authorization, Content-Type, X-Request-Id, If-None-Match"});
    r.headers.push_back({"Access-Control-Max-Age", "600"});
  }
}

void Service::Record(const Request& req, const Response& r, double seconds, std::uint64_t bytes_in,
                     std::uint64_t bytes_out) const {
  metrics_.ObserveRequest(r.route, req.method, r.status, seconds);
  json line = {{"method", req.method},
               {"path", req.Path().substr(0, 256)},
               {"route", r.route},
               {"status", r.status},
               {"ms", seconds * 1000.0},
               {"bytes_in", bytes_in},
               {"bytes_out", bytes_out},
               {"remote", req.remote},
               {"request_id", req.request_id}};
  if (!r.scene.empty()) line["scene"] = r.scene;
  if (!r.error_code.empty()) line["error"] = r.error_code;
  log_.Log(r.status >= 500 && r.status != 503 ? "error"
           : r.status == 503                  ? "warn"
                                              : "info",
           "request", line);
}

}  // namespace sv::server
