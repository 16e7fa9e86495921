// Wall-clock stage timing in milliseconds (steady clock), for the timing_ms fields of reports and
// the Server-Timing header.
#pragma once

#include <chrono>

namespace sv {

using SteadyClock = std::chrono::steady_clock;

inline double MsBetween(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
inline double MsSince(SteadyClock::time_point a) {
  return MsBetween(a, SteadyClock::now());
}

}  // namespace sv
