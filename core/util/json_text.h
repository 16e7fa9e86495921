// JSON text from outside the process (request bodies, scene.json, seeds documents, view and
// camera-path files) parsed with a nesting limit. nlohmann::json::parse accepts any depth, but
// everything that walks the result recursively does not: dump() in an error message ("got ...")
// overflowed the stack on a 400 KB body of nested brackets and crashed the server (found with
// fuzz/request_body and fuzz/scene_json, issue 19). No sparseview document nests deeper than 6.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace sv {

inline constexpr int kMaxJsonDepth = 64;

// As nlohmann::json::parse(text), except that everything wrong with the text throws
// nlohmann::json::parse_error (what() says which): a syntax error, arrays and objects nested
// deeper than kMaxJsonDepth, a number that overflows a double (nlohmann: out_of_range).
inline nlohmann::json ParseJsonText(std::string_view text) {
  using json = nlohmann::json;
  // The nesting limit by a scan of the text (brackets outside strings), then a plain parse:
  // nlohmann's parse with a callback removes each discarded value by a linear search of its
  // parent, which made every array of objects quadratic (a 22 MB scene.json of 50 views took
  // 5.5 s to parse instead of 0.3 s).
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (depth >= kMaxJsonDepth)
        throw json::parse_error::create(
            101, i + 1,
            "arrays and objects nested more than " + std::to_string(kMaxJsonDepth) +
                " levels deep at byte " + std::to_string(i + 1) + " (accepted: at most " +
                std::to_string(kMaxJsonDepth) + ")",
            static_cast<const json*>(nullptr));
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  try {
    return json::parse(text);
  } catch (const json::out_of_range& e) {
    // A number literal beyond double's range ("1e999": out_of_range 406) is bad text like a
    // syntax error; callers catching parse_error reported it as an internal error (found with
    // fuzz/view_spec).
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what.erase(0, at + 2);
    throw json::parse_error::create(101, 0, what, static_cast<const json*>(nullptr));
  }
}

}  // namespace sv
