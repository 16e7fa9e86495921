// The logger the in-process service tests hand to the store, jobs and service: errors only, no
// access log (the test output stays readable).
#pragma once

#include "server/http/log.h"

namespace sv::server {

inline Logger& QuietLog() {
  static Logger log(2, false);
  return log;
}

}  // namespace sv::server
