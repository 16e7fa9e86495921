// The render and transfer resources: POST /v1/scenes/{name}/render and .../transfer (the render
// options, the render queue).
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>

#include "server/http/handler_support.h"
#include "server/http/service.h"

namespace sv::server {
using nlohmann::json;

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
    const auto t0 = HandlerClock::now();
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
  const auto queued = HandlerClock::now();
  const bool ok = render_queue_.TrySubmit(
      [this, v, name, work = std::move(work), done = std::move(done), queued](WorkerState* worker) {
        const double queue_ms = MsSince(queued);
        const auto t0 = HandlerClock::now();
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

}  // namespace sv::server
