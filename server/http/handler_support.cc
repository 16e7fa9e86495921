#include "server/http/handler_support.h"

#include <sstream>

#include "core/util/json_text.h"

namespace sv::server {

std::string ServerTiming(const std::vector<std::pair<std::string, double>>& stages) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  for (size_t i = 0; i < stages.size(); ++i) {
    if (i) s << ", ";
    s << stages[i].first << ";dur=" << stages[i].second;
  }
  return s.str();
}

ApiError SceneNotFound(const std::string& name) {
  return ApiError(404, "scene_not_found",
                  "no scene named \"" + name + "\" (GET /v1/scenes lists them)", "name");
}

nlohmann::json ParseJsonObject(const std::string& body, const std::string& what) {
  nlohmann::json j;
  try {
    j = ParseJsonText(body);
  } catch (const nlohmann::json::exception& e) {
    throw ApiError(400, "invalid_json", std::string("the body is not valid JSON: ") + e.what(),
                   "body");
  }
  if (!j.is_object())
    throw ApiError(400, "invalid_json", "the body must be a JSON object (" + what + ")", "body");
  return j;
}

}  // namespace sv::server
