// Fuzz target: the JSON bodies of POST /v1/scenes/{name}/transfer and .../render as the service
// reads them (server/http service.cc, engine.cc): the body as a JSON object
// (ParseJsonObject), the render options (ParseRenderOptions), then either a view request
// (ParseViewRequest) or a seeds document (unknown fields refused, ParseSeedsDocument,
// ValidateSeedsAgainstScene against a small scene). Seeds documents are also the files of
// `sparseview transfer|render --seeds`.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "core/scene/scene_io.h"
#include "core/transfer/seeds.h"
#include "core/util/error.h"
#include "core/views/view_spec.h"
#include "fuzz/fuzz_support.h"
#include "server/http/handler_support.h"
#include "server/http/message.h"
#include "server/http/service.h"

namespace {

// Two 64x48 views sharing points 0..3; view 1 also sees point 7.
const sv::Scene& SmallScene() {
  static const sv::Scene scene = sv::ParseSceneJson(nlohmann::json::parse(R"({
    "format": "sparseview-scene", "version": 1, "name": "fuzz", "tracks": "complete",
    "views": [
      {"image": "images/000.png", "width": 64, "height": 48,
       "points": [{"id": 0, "x": 1, "y": 2}, {"id": 1, "x": 60, "y": 2},
                  {"id": 2, "x": 60, "y": 45}, {"id": 3, "x": 1, "y": 45}],
       "edges": [[0, 1], [1, 2], [2, 3], [3, 0]]},
      {"image": "images/001.png", "width": 64, "height": 48,
       "points": [{"id": 0, "x": 3, "y": 2}, {"id": 1, "x": 61, "y": 3},
                  {"id": 2, "x": 59, "y": 44}, {"id": 3, "x": 2, "y": 46},
                  {"id": 7, "x": 30, "y": 20}],
       "edges": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    ]})"),
                                                    "fuzz scene");
  return scene;
}

// engine.cc TransferFields() and RenderOptionFields().
const std::set<std::string>& BodyFields() {
  static const std::set<std::string> f = {"width",  "height", "seeds",   "sources", "method",
                                          "report", "format", "quality", "overlay", "background"};
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const sv::Scene& scene = SmallScene();
  nlohmann::json body;
  try {
    body = sv::server::ParseJsonObject(std::string(sv::fuzz::AsText(data, size)),
                                       "a transfer or render request");
    (void)sv::server::ParseRenderOptions(body);
  } catch (const sv::server::ApiError& e) {
    sv::fuzz::Refused(e);
    return 0;
  }
  try {
    if (body.contains("view")) {
      (void)sv::views::ParseViewRequest(body, "request body", int(scene.views.size()),
                                        {"format", "quality", "overlay", "background"});
    } else {
      sv::views::RejectUnknownFields(body, "", BodyFields(), "request body");
      const sv::SeedsDocument doc = sv::ParseSeedsDocument(body, "request body");
      sv::ValidateSeedsAgainstScene(doc, scene, "request body");
    }
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  return 0;
}
