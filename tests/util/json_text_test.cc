// core/util/json_text.h: the nesting limit on JSON from outside (issue 19; the fuzzers found the
// stack overflow that deep nesting caused in the error messages that print a value).
#include "core/util/json_text.h"

#include <gtest/gtest.h>

#include <string>

namespace sv {
namespace {

std::string Nested(int depth, const std::string& inner = "") {
  return std::string(depth, '[') + inner + std::string(depth, ']');
}

TEST(JsonText, ParsesLikeNlohmann) {
  const auto j = ParseJsonText(R"({"a": {"b": [1, {"c": null}]}, "d": "x"})");
  EXPECT_EQ(j, nlohmann::json::parse(R"({"a": {"b": [1, {"c": null}]}, "d": "x"})"));
  EXPECT_THROW(ParseJsonText("{\"a\": [1, 2"), nlohmann::json::parse_error);
  EXPECT_THROW(ParseJsonText(""), nlohmann::json::parse_error);
}

TEST(JsonText, NumberOverflowIsAParseError) {
  // nlohmann throws out_of_range 406 for these; the CLI's parse_error handlers missed it and
  // reported "internal error" (fuzz/view_spec, issue 19).
  for (const char* text : {"1e999", "{\"t\": -4E4444444}", "[0, 1e400]"}) {
    SCOPED_TRACE(text);
    try {
      ParseJsonText(text);
      FAIL() << "accepted";
    } catch (const nlohmann::json::parse_error& e) {
      EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ParseJsonText("1e308").get<double>(), 1e308);
}

TEST(JsonText, AcceptsTheLimitAndRefusesOneLevelMore) {
  EXPECT_EQ(ParseJsonText(Nested(kMaxJsonDepth, "7")).dump(), Nested(kMaxJsonDepth, "7"));
  try {
    ParseJsonText(Nested(kMaxJsonDepth + 1));
    FAIL() << "accepted " << kMaxJsonDepth + 1 << " levels";
  } catch (const nlohmann::json::parse_error& e) {
    EXPECT_NE(std::string(e.what()).find("nested more than 64 levels"), std::string::npos)
        << e.what();
  }
  // Objects count as levels too.
  std::string objects;
  for (int i = 0; i <= kMaxJsonDepth; ++i)
    objects += "{\"k\":";
  objects += "1" + std::string(kMaxJsonDepth + 1, '}');
  EXPECT_THROW(ParseJsonText(objects), nlohmann::json::parse_error);
}

TEST(JsonText, BracketsInStringsAreNoLevels) {
  // The limit scans the text: brackets inside strings (escaped quotes and backslashes among them)
  // do not count, and the byte where the limit is passed is named.
  const std::string deep_text = "\"" + Nested(100) + "\\\"{{{\\\\\"";
  const std::string doc =
      "{\"name\": " + deep_text + ", \"list\": " + Nested(kMaxJsonDepth - 1) + "}";
  EXPECT_EQ(ParseJsonText(doc)["name"].get<std::string>(), Nested(100) + "\"{{{\\");
  try {
    ParseJsonText("{\"a\": \"]]]]\", \"b\": " + Nested(kMaxJsonDepth) + "}");
    FAIL() << "accepted";
  } catch (const nlohmann::json::parse_error& e) {
    EXPECT_NE(std::string(e.what()).find("levels deep at byte 83"), std::string::npos) << e.what();
  }
}

TEST(JsonText, RefusesDeepNestingWithoutOverflowingTheStack) {
  // 200000 levels parse (nlohmann's parser is not recursive) and then overflowed the stack in
  // dump(); the limit refuses them at the first level past 64.
  EXPECT_THROW(ParseJsonText("{\"format\": " + Nested(200000) + "}"), nlohmann::json::parse_error);
}

}  // namespace
}  // namespace sv
