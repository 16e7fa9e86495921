#include "server/http/service.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/fs.h"
#include "server/http/handler_support.h"
#include "server/http/jobs.h"
#include "server/http/log.h"
#include "server/viewer/viewer_page.h"

namespace sv::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = HandlerClock;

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
  for (char& c : t)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return t;
}

// A photo body (image/*) on a route that takes JSON or a photo (POST .../seeds).
bool IsImageBody(const Request& req) {
  return MediaType(req.Header("content-type")).rfind("image/", 0) == 0;
}

std::string ImageContentType(const std::string& file) {
  std::string ext = fs::path(file).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".pgm") return "image/x-portable-graymap";
  if (ext == ".ppm") return "image/x-portable-pixmap";
  return "application/octet-stream";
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

RenderOptions ParseRenderOptions(const json& body) {
  RenderOptions o;
  if (auto it = body.find("format"); it != body.end()) {
    if (!it->is_string() || (*it != "png" && *it != "jpeg"))
      throw ApiError(400, "invalid_field", "format must be \"png\" or \"jpeg\", got " + it->dump(),
                     "format");
    o.format = it->get<std::string>();
  }
  if (auto it = body.find("quality"); it != body.end()) {
    const bool integral =
        it->is_number_integer() || (it->is_number_float() && std::isfinite(it->get<double>()) &&
                                    it->get<double>() == std::floor(it->get<double>()));
    if (!integral || it->get<double>() < 1 || it->get<double>() > 100)
      throw ApiError(400, "invalid_field",
                     "quality must be an integer in [1, 100], got " + it->dump(), "quality");
    o.quality = static_cast<int>(it->get<double>());
  }
  if (auto it = body.find("interactive"); it != body.end()) {
    if (!it->is_boolean())
      throw ApiError(400, "invalid_field", "interactive must be true or false, got " + it->dump(),
                     "interactive");
    o.interactive = it->get<bool>();
  }
  if (auto it = body.find("overlay"); it != body.end()) {
    static const std::set<std::string> known = {"triangles", "gaps", "uncertainty", "epipolar"};
    std::vector<std::string> items;
    if (it->is_string()) {
      std::stringstream ss(it->get<std::string>());
      std::string item;
      while (std::getline(ss, item, ','))
        if (!item.empty()) items.push_back(item);
    } else if (it->is_array()) {
      for (size_t i = 0; i < it->size(); ++i) {
        if (!(*it)[i].is_string())
          throw ApiError(400, "invalid_field", "overlay entries must be strings",
                         "overlay[" + std::to_string(i) + "]");
        items.push_back((*it)[i].get<std::string>());
      }
    } else {
      throw ApiError(400, "invalid_field",
                     "overlay must be an array of strings or a comma-separated string", "overlay");
    }
    for (const auto& item : items)
      if (!known.count(item))
        throw ApiError(400, "invalid_field",
                       "unknown overlay \"" + item +
                           "\" (accepted: triangles, gaps, uncertainty, "
                           "epipolar)",
                       "overlay");
    o.overlay = items;
  }
  if (auto it = body.find("background"); it != body.end()) {
    const std::string bad = "background must be \"#rrggbb\" or [r, g, b] with 0..255 each, got " +
                            it->dump().substr(0, 60);
    if (it->is_string()) {
      const std::string s = it->get<std::string>();
      if (s.size() != 7 || s[0] != '#' ||
          s.find_first_not_of("0123456789abcdefABCDEF", 1) != std::string::npos)
        throw ApiError(400, "invalid_field", bad, "background");
      for (int c = 0; c < 3; ++c)
        o.background[c] = std::stoi(s.substr(1 + 2 * c, 2), nullptr, 16);
    } else if (it->is_array() && it->size() == 3) {
      for (int c = 0; c < 3; ++c) {
        const json& v = (*it)[c];
        if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 255)
          throw ApiError(400, "invalid_field", bad, "background");
        o.background[c] = v.get<int>();
      }
    } else {
      throw ApiError(400, "invalid_field", bad, "background");
    }
  }
  return o;
}

json SummarizeScene(const SceneStore& store, const SceneSnapshot& v) {
  const Scene& s = v->meta();
  const auto info = store.Info(v);
  json views = json::array();
  for (size_t i = 0; i < s.views.size(); ++i) {
    const SceneView& sv = s.views[i];
    views.push_back(
        {{"index", i},
         {"image", sv.image},
         {"image_url", "/v1/scenes/" + v->name() + "/views/" + std::to_string(i) + "/image"},
         {"width", sv.width},
         {"height", sv.height},
         {"points", sv.points.size()},
         {"edges", sv.edges.size()}});
  }
  // Pairs from the metadata; the engine adds its pair geometry (F residuals) by "views".
  std::map<std::pair<int, int>, json> engine_pairs;
  if (auto it = info.engine_summary.find("pairs");
      it != info.engine_summary.end() && it->is_array())
    for (const json& p : *it)
      if (p.contains("views") && p["views"].is_array() && p["views"].size() == 2)
        engine_pairs[{p["views"][0].get<int>(), p["views"][1].get<int>()}] = p;
  json pairs = json::array();
  for (size_t i = 0; i < s.views.size(); ++i)
    for (size_t j = i + 1; j < s.views.size(); ++j) {
      json p = {{"views", {i, j}}, {"shared_points", s.SharedPoints(i, j).size()}};
      if (auto e = engine_pairs.find({static_cast<int>(i), static_cast<int>(j)});
          e != engine_pairs.end())
        for (auto it = e->second.begin(); it != e->second.end(); ++it)
          if (it.key() != "views") p[it.key()] = it.value();
      pairs.push_back(std::move(p));
    }
  json doc = {
      {"name", v->name()},
      {"version", v->version_id()},
      {"scene_name", s.name},
      {"views", std::move(views)},
      {"points", s.NumScenePoints()},
      {"pairs", std::move(pairs)},
      {"triangles", info.engine_summary.contains("triangles") ? info.engine_summary["triangles"]
                                                              : json(nullptr)},
      {"memory",
       {{"loaded", info.loaded},
        {"cpu_bytes", info.memory.cpu_bytes},
        {"gpu_bytes", info.memory.gpu_bytes}}},
      {"engine",
       {{"transfer", Engine::TransferBuilt()},
        {"render", info.engine_summary.value("render", false)}}}};
  if (auto it = info.engine_summary.find("precompute_ms"); it != info.engine_summary.end())
    doc["engine"]["precompute_ms"] = *it;
  if (auto it = info.engine_summary.find("self_calibration"); it != info.engine_summary.end())
    doc["self_calibration"] = *it;
  return doc;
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

Response Service::ListScenes() const {
  json scenes = json::array();
  for (const SceneSnapshot& v : store_.List()) {
    const auto info = store_.Info(v);
    scenes.push_back({{"name", v->name()},
                      {"version", v->version_id()},
                      {"views", v->meta().views.size()},
                      {"points", v->meta().NumScenePoints()},
                      {"loaded", info.loaded},
                      {"memory_bytes", info.memory.total()},
                      {"url", "/v1/scenes/" + v->name()}});
  }
  return JsonResponse(200, {{"scenes", std::move(scenes)}});
}

Response Service::SceneSummary(const std::string& name) const {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  Response r = JsonResponse(200, SummarizeScene(store_, v));
  r.scene = name;
  return r;
}

namespace {
// The view `index` names in the stored scene, or the 400 / 404 refusal.
const SceneView& ViewOf(const SceneSnapshot& v, const std::string& name, const std::string& index) {
  const size_t n = v->meta().views.size();
  if (index.empty() || index.size() > 6 ||
      index.find_first_not_of("0123456789") != std::string::npos)
    throw ApiError(400, "invalid_view",
                   "view index \"" + index.substr(0, 20) + "\" is not a non-negative integer", "i");
  const size_t i = std::stoul(index);
  if (i >= n)
    throw ApiError(404, "view_not_found",
                   "scene \"" + name + "\" has " + std::to_string(n) + " views (indices 0.." +
                       std::to_string(n - 1) + "), not " + index,
                   "i");
  return v->meta().views[i];
}
}  // namespace

Response Service::ViewImage(const std::string& name, const std::string& index) const {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  const SceneView& view = ViewOf(v, name, index);
  Response r;
  r.body = ReadFile(v->dir() / view.image);  // `v` keeps the directory alive while we read.
  r.content_type = ImageContentType(view.image);
  r.headers.push_back({"ETag", "\"" + v->version_id() + "-" +
                                   std::to_string(&view - v->meta().views.data()) + "\""});
  r.scene = name;
  return r;
}

Response Service::ViewSeeds(const std::string& name, const std::string& index) const {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  const SceneView& view = ViewOf(v, name, index);
  // The view's own points as the seeds of a novel view that IS this view, from the others: a
  // render to compare with the real image.
  json list = json::array();
  for (const ViewPoint& p : view.points)
    list.push_back({{"id", p.id}, {"x", p.x}, {"y", p.y}});
  json sources = json::array();
  for (size_t k = 0; k < v->meta().views.size(); ++k)
    if (&v->meta().views[k] != &view) sources.push_back(k);
  Response r = JsonResponse(200, {{"width", view.width},
                                  {"height", view.height},
                                  {"seeds", std::move(list)},
                                  {"sources", std::move(sources)}});
  r.scene = name;
  return r;
}

Response Service::DeleteScene(const std::string& name) {
  if (!store_.Remove(name)) throw SceneNotFound(name);
  log_.Info("scene deleted", {{"scene", name}});
  Response r;
  r.status = 204;
  r.content_type.clear();
  r.scene = name;
  return r;
}

void Service::PutScene(const Request& req, std::shared_ptr<TempFile> upload,
                       const std::string& name, std::function<void(Response)> done) {
  auto spooled = upload ? std::move(upload) : std::make_shared<TempFile>();
  auto body = std::make_shared<std::string>(req.body_file.empty() ? req.body : std::string());
  const auto queued = Clock::now();
  const bool ok = upload_queue_.TrySubmit([this, name, spooled, body, done, queued](WorkerState*) {
    Response r;
    const auto t0 = Clock::now();
    try {
      std::unique_ptr<std::istream> in;
      if (!spooled->path.empty()) {
        auto f = std::make_unique<std::ifstream>(spooled->path, std::ios::binary);
        if (!*f)
          throw std::runtime_error("cannot read the spooled upload " + spooled->path.string());
        in = std::move(f);
      } else {
        in = std::make_unique<std::istringstream>(*body);
      }
      TarStats tar;
      const fs::path staging = store_.Extract(*in, &tar);
      fs::path photos_dir;
      bool handed_over = false;
      try {
        if (PhotoImportJobs::IsPhotoUpload(staging, &photos_dir)) {
          // Plain photos: an import job (server/http/jobs.h) answers 202 and owns `staging`.
          if (!imports_)
            throw ApiError(400, "invalid_input",
                           "the archive holds photos but no scene.json, and this server does "
                           "not import photos",
                           "body");
          const Job job = imports_->Start(name, staging, photos_dir);
          handed_over = true;
          r = JsonResponse(202, job.ToJson());
          r.headers.push_back({"Location", "/v1/jobs/" + job.id});
          log_.Info(
              "photo import queued",
              {{"scene", name}, {"job", job.id}, {"photos", job.photos}, {"ms", MsSince(t0)}});
        } else {
          SceneStore::PutResult put = store_.Commit(name, staging);
          handed_over = true;
          r = JsonResponse(put.created ? 201 : 200, SummarizeScene(store_, put.version));
          r.headers.push_back({"Location", "/v1/scenes/" + name});
          log_.Info(put.created ? "scene created" : "scene replaced",
                    {{"scene", name},
                     {"version", put.version->version_id()},
                     {"files", tar.files},
                     {"bytes", tar.bytes},
                     {"ms", MsSince(t0)}});
        }
      } catch (...) {
        if (!handed_over) {
          std::error_code ec;
          fs::remove_all(staging, ec);
        }
        throw;
      }
    } catch (...) {
      r = ErrorFromException(std::current_exception());
    }
    r.headers.push_back(
        {"Server-Timing",
         ServerTiming({{"queue", std::chrono::duration<double, std::milli>(t0 - queued).count()},
                       {"store", MsSince(t0)}})});
    r.scene = name;
    // The spooled upload goes before the reply, so a client never sees it linger.
    if (!spooled->path.empty()) {
      std::error_code ec;
      std::filesystem::remove(spooled->path, ec);
    }
    done(std::move(r));
  });
  if (!ok)
    throw ApiError(503, "overloaded",
                   "too many scene uploads in progress (" +
                       std::to_string(upload_queue_.capacity()) + " waiting); retry later",
                   "", {{"Retry-After", std::to_string(kRetryAfterSeconds)}});
}

void Service::Compute(const Request& req, const std::string& name, bool render,
                      std::function<void(Response)> done) {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  auto body = std::make_shared<json>(ParseJsonObject(
      req.body, "the seeds document {\"width\", \"height\", \"seeds\": [{\"id\", \"x\", \"y\"}]}"));
  RenderOptions options;
  std::string etag;
  if (render) {
    options = ParseRenderOptions(*body);
    // A render is a pure function of the scene version, the request and the renderer: answer a
    // known one without a render worker (render_cache.h).
    const auto t0 = Clock::now();
    etag = RenderEntityTag(name, v->version_id(), engine_.RendererIdentity(), *body);
    if (IfNoneMatchMatches(req.Header("if-none-match"), etag)) {
      render_cache_.CountNotModified();
      Response r;
      r.status = 304;
      r.content_type.clear();
      r.headers = {{"ETag", etag},
                   {"Cache-Control", kRenderCacheControl},
                   {"Server-Timing", ServerTiming({{"etag", MsSince(t0)}})}};
      r.scene = name;
      done(std::move(r));
      return;
    }
    if (auto hit = render_cache_.Find(etag)) {
      Response r;
      r.body = hit->body;
      r.content_type = hit->content_type;
      r.headers = hit->headers;
      r.headers.push_back({"ETag", etag});
      r.headers.push_back({"Cache-Control", kRenderCacheControl});
      r.headers.push_back({"Server-Timing", ServerTiming({{"cache", MsSince(t0)}})});
      r.scene = name;
      done(std::move(r));
      return;
    }
  }
  RunOnRenderQueue(
      v, name,
      [this, body, options, render, etag](WorkerState* worker, const LoadedScene& scene,
                                          Response& r, StageTimes& timing) {
        if (render) {
          if (!worker) throw EngineUnavailable("render worker without engine state");
          RenderOutput out = engine_.Render(*worker, scene, *body, options);
          r.status = 200;
          r.body = std::move(out.bytes);
          r.content_type = out.content_type;
          for (auto& s : out.timing_ms)
            timing.push_back(s);
          // Structured-field dictionary and list (RFC 8941): "drawn=254, total=296, ...".
          std::string triangles, sources;
          for (const auto& [k, n] : out.triangles)
            triangles += (triangles.empty() ? "" : ", ") + k + "=" + std::to_string(n);
          for (const int view : out.sources)
            sources += (sources.empty() ? "" : ", ") + std::to_string(view);
          r.headers.push_back({"X-Sparseview-Triangles", triangles});
          r.headers.push_back({"X-Sparseview-Sources", sources});
          auto cached = std::make_shared<CachedRender>();
          cached->body = r.body;
          cached->content_type = r.content_type;
          cached->headers = r.headers;
          render_cache_.Insert(etag, std::move(cached));
          r.headers.push_back({"ETag", etag});
          r.headers.push_back({"Cache-Control", kRenderCacheControl});
        } else {
          json report = engine_.Transfer(scene, *body);
          if (auto it = report.find("timing_ms"); it != report.end() && it->is_object())
            for (auto s = it->begin(); s != it->end(); ++s)
              if (s.value().is_number() && s.key() != "total")
                timing.push_back({s.key(), s.value().get<double>()});
          r = JsonResponse(200, report);
        }
      },
      std::move(done));
}

void Service::RunOnRenderQueue(const SceneSnapshot& v, const std::string& name, SceneWork work,
                               std::function<void(Response)> done) {
  const auto queued = Clock::now();
  const bool ok = render_queue_.TrySubmit(
      [this, v, name, work = std::move(work), done = std::move(done), queued](WorkerState* worker) {
        const double queue_ms = MsSince(queued);
        const auto t0 = Clock::now();
        Response r;
        StageTimes timing = {{"queue", queue_ms}};
        try {
          std::shared_ptr<const LoadedScene> scene = store_.Acquire(v);
          timing.push_back({"load", MsSince(t0)});
          work(worker, *scene, r, timing);
          // The request may have grown the scene's caches (meshes, subsets): count them.
          store_.Remeasure(v, scene.get(), engine_.Measure(*scene));
          timing.push_back({"total", queue_ms + MsSince(t0)});
          for (const auto& [stage, ms] : timing)
            metrics_.ObserveStage(stage, ms / 1000.0);
          r.headers.push_back({"Server-Timing", ServerTiming(timing)});
        } catch (...) {
          r = ErrorFromException(std::current_exception());
        }
        r.scene = name;
        done(std::move(r));
      });
  if (!ok)
    throw ApiError(503, "overloaded",
                   std::string("the render queue is full (") +
                       std::to_string(render_queue_.capacity()) + " waiting); retry later",
                   "", {{"Retry-After", std::to_string(kRetryAfterSeconds)}});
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
