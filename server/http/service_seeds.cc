// POST /v1/scenes/{name}/seeds with a photo (image/*) as the body: the seeds document that renders
// the viewpoint of that photo (core/photos/photo_seeds.h), ready to POST to .../render. Optional
// query: ?sources=0,2. Runs on the render queue (SIFT, matching: about a second per source).
#include <sstream>

#include "core/photos/photo_io.h"
#include "core/photos/photo_seeds.h"
#include "core/util/error.h"
#include "server/http/handler_support.h"
#include "server/http/service.h"

namespace sv::server {
namespace {

// ?sources=0,2 -> {0, 2}; any other query parameter is refused.
std::vector<int> ParseSeedsQuery(const std::string& target) {
  std::vector<int> sources;
  const size_t q = target.find('?');
  if (q == std::string::npos) return sources;
  std::stringstream params(target.substr(q + 1));
  std::string item;
  while (std::getline(params, item, '&')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    if (key != "sources")
      throw ApiError(
          400, "invalid_field",
          "unknown query parameter \"" + key.substr(0, 40) + "\" (accepted: sources=0,2)",
          key.substr(0, 40));
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    std::stringstream list(value);
    std::string v;
    while (std::getline(list, v, ',')) {
      if (v.empty() || v.size() > 6 || v.find_first_not_of("0123456789") != std::string::npos)
        throw ApiError(400, "invalid_field",
                       "sources: \"" + value.substr(0, 40) +
                           "\" is not a comma-separated list of view indices",
                       "sources");
      sources.push_back(std::stoi(v));
    }
    if (sources.empty())
      throw ApiError(400, "invalid_field", "sources: empty list (e.g. sources=0,2)", "sources");
  }
  return sources;
}

}  // namespace

void Service::PhotoSeeds(const Request& req, const std::string& name,
                         std::function<void(Response)> done) {
  SceneSnapshot v = store_.Find(name);
  if (!v) throw SceneNotFound(name);
  const std::vector<int> sources = ParseSeedsQuery(req.target);
  auto body = std::make_shared<std::string>(req.body);
  const long long max_pixels = store_.options().load.max_image_pixels;
  RunOnRenderQueue(
      v, name,
      [body, sources, max_pixels](WorkerState*, const LoadedScene& scene, Response& r,
                                  StageTimes& timing) {
        auto t = HandlerClock::now();
        const photos::Photo photo = photos::DecodePhoto(*body, "the request body", max_pixels);
        timing.push_back({"decode", MsSince(t)});
        t = HandlerClock::now();
        const photos::PhotoSeeds seeds = photos::SeedsFromPhoto(scene.scene, photo.bgr, sources);
        timing.push_back({"match", MsSince(t)});
        r = JsonResponse(200, seeds.document);
      },
      std::move(done));
}

}  // namespace sv::server
