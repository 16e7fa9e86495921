// Fuzz target: scene.json (core/scene/scene_io ParseSceneJson), the document every scene
// directory and every uploaded scene tar carries. Bytes -> JSON as LoadScene parses them
// (ParseJsonText: a syntax error is the loader's InputError) -> ParseSceneJson, which must refuse
// anything malformed with an InputError.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parsed = sv::fuzz::ParseJsonInput(data, size);
  if (!parsed) return 0;
  const nlohmann::json& doc = *parsed;
  try {
    const sv::Scene scene = sv::ParseSceneJson(doc, "scene.json");
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  return 0;
}
