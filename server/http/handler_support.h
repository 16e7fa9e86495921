// Small pieces every group of API handlers shares (server/http/service.cc: scenes, views and
// renders; server/http/view_handlers.cc: seeds of view specifications and movies): the stage
// timing header, the 404 of an unknown scene and the JSON body of a POST.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "server/http/message.h"

namespace sv::server {

using HandlerClock = std::chrono::steady_clock;

inline double MsSince(HandlerClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(HandlerClock::now() - t0).count();
}

// "queue;dur=0.012, load;dur=1.500, ..." (Server-Timing, milliseconds).
std::string ServerTiming(const std::vector<std::pair<std::string, double>>& stages);

ApiError SceneNotFound(const std::string& name);

// The body as a JSON object, or ApiError 400 invalid_json; `what` says what the body should be.
nlohmann::json ParseJsonObject(const std::string& body, const std::string& what);

}  // namespace sv::server
