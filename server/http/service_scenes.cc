// The scene resource: /v1/scenes (list), /v1/scenes/{name} (summary, PUT, DELETE) and its views
// (/v1/scenes/{name}/views/{i}/image and .../seeds).
#include <chrono>
#include <fstream>

#include "core/util/fs.h"
#include "core/util/strings.h"
#include "server/http/handler_support.h"
#include "server/http/jobs.h"
#include "server/http/log.h"
#include "server/http/service.h"

namespace sv::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string ImageContentType(const std::string& file) {
  const std::string ext = AsciiLower(fs::path(file).extension().string());
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".pgm") return "image/x-portable-graymap";
  if (ext == ".ppm") return "image/x-portable-pixmap";
  return "application/octet-stream";
}

}  // namespace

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
  const std::vector<int> shared = s.SharedPointCounts();
  for (size_t i = 0; i < s.views.size(); ++i)
    for (size_t j = i + 1; j < s.views.size(); ++j) {
      json p = {{"views", {i, j}}, {"shared_points", shared[i * s.views.size() + j]}};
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
  const auto queued = HandlerClock::now();
  const bool ok = upload_queue_.TrySubmit([this, name, spooled, body, done, queued](WorkerState*) {
    Response r;
    const auto t0 = HandlerClock::now();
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

}  // namespace sv::server
