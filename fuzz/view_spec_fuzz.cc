// Fuzz target: view specifications (core/views view_spec ParseViewRequest, camera_path
// ParseCameraPath; proto/view.schema.json): the bodies of POST .../seeds, .../render with
// "view", the --view-spec files of `sparseview seeds|render` and the camera paths of movies.
// Both parsers see every document, with a 4-view scene bounding the view indices.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/views/camera_path.h"
#include "core/views/view_spec.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parsed = sv::fuzz::ParseJsonInput(data, size);
  if (!parsed) return 0;
  const nlohmann::json& doc = *parsed;
  constexpr int kViews = 4;
  try {
    const auto request = sv::views::ParseViewRequest(doc, "view request", kViews);
    (void)sv::views::ViewSpecToJson(request.view);
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  try {
    // The movie request's own fields (core/movie/movie.cc).
    const auto path = sv::views::ParseCameraPath(doc, "camera path", kViews, {"crf", "background"});
    if (path.keyframes.size() >= 2) {
      const int frames = sv::views::FrameCount(path);
      if (frames > 0) (void)sv::views::FrameTime(path, frames - 1);
    }
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  return 0;
}
