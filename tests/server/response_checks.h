// Checks on the service's answers shared by the in-process server tests: the error body and a
// header's value.
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "server/http/service.h"

namespace sv::server {

// The error body of `r`: {"error": {"code", "message", "field"}} with status `status` and `code`
// (and `field` when it is not empty); returns the parsed body.
inline nlohmann::json ExpectError(const Response& r, int status, const std::string& code,
                                  const std::string& field = "") {
  EXPECT_EQ(r.status, status) << r.body;
  EXPECT_EQ(r.content_type, "application/json");
  nlohmann::json j = nlohmann::json::parse(r.body);
  EXPECT_TRUE(j.contains("error")) << r.body;
  const nlohmann::json& e = j["error"];
  EXPECT_EQ(e.value("code", ""), code) << r.body;
  EXPECT_FALSE(e.value("message", "").empty()) << r.body;
  EXPECT_TRUE(e.contains("field") && e["field"].is_string()) << r.body;
  if (!field.empty()) {
    EXPECT_EQ(e.value("field", ""), field) << r.body;
  }
  EXPECT_EQ(r.error_code, code);
  return j;
}

// The value of header `name` in `r` ("" when absent).
inline std::string HeaderOf(const Response& r, const std::string& name) {
  for (const auto& [k, v] : r.headers)
    if (k == name) return v;
  return "";
}

}  // namespace sv::server
