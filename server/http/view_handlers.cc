// Handlers of the view-specification routes (proto/openapi.yaml): POST /v1/scenes/{name}/seeds
// turns a view specification (proto/view.schema.json) into the seeds document with its validity
// report; POST /v1/scenes/{name}/movie renders a camera path into an MP4 (H.264, faststart). Both
// run on the render queue like transfers and renders. A movie is parsed and its size checked
// before it is queued: one above the limit (ServiceOptions::movie) is refused with 413 at once
// rather than holding a render worker for minutes.
#include "core/util/error.h"
#include "server/http/handler_support.h"
#include "server/http/service.h"

namespace sv::server {

void Service::ComputeView(const Request& req, const std::string& name, bool movie,
                          std::function<void(Response)> done) {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  auto body = std::make_shared<nlohmann::json>(ParseJsonObject(
      req.body, movie ? "a camera path {\"width\", \"height\", \"fps\", \"keyframes\"}"
                      : "a view request {\"width\", \"height\", \"view\"}"));
  const MovieLimitOptions limits = options_.movie;
  if (movie) {
    try {
      Engine::CheckMovie(v->meta(), *body, limits);
    } catch (const RequestTooLarge& e) {
      throw ApiError(413, "movie_too_large", e.what(), e.field());
    }
  }
  RunOnRenderQueue(
      v, name,
      [this, body, movie, limits, name](WorkerState* worker, const LoadedScene& scene, Response& r,
                                        StageTimes& timing) {
        if (movie) {
          if (!worker) throw EngineUnavailable("render worker without engine state");
          MovieOutput out;
          try {
            out = engine_.Movie(*worker, scene, *body, limits);
          } catch (const RequestTooLarge& e) {
            throw ApiError(413, "movie_too_large", e.what(), e.field());
          }
          r.status = 200;
          r.body = std::move(out.bytes);
          r.content_type = "video/mp4";
          for (auto& s : out.timing_ms)
            if (s.first != "total") timing.push_back(s);
          std::string sources;
          for (const int view : out.sources)
            sources += (sources.empty() ? "" : ", ") + std::to_string(view);
          r.headers.push_back({"X-Sparseview-Sources", sources});
          r.headers.push_back({"X-Sparseview-Frames", std::to_string(out.frames)});
          r.headers.push_back(
              {"Content-Disposition", "attachment; filename=\"" + name + "-flyby.mp4\""});
        } else {
          const auto t1 = HandlerClock::now();
          r = JsonResponse(200, engine_.Seeds(scene, *body));
          timing.push_back({"seeds", MsSince(t1)});
        }
      },
      std::move(done));
}

}  // namespace sv::server
