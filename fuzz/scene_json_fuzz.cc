// Fuzz target: scene.json (core/scene/scene_io), the document every scene directory and every
// uploaded scene tar carries. The bytes go through ParseSceneText as LoadScene reads them (the
// views of a well-formed text parsed apart on a few threads) and through the whole-document
// path (ParseJsonText, then ParseSceneJson); both must refuse anything malformed with an
// InputError, and they must agree: the same scene, or the same message.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = sv::fuzz::AsText(data, size);
  std::string split, whole;
  try {
    split = sv::SceneToJson(sv::ParseSceneText(text, "scene.json")).dump();
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
    split = std::string("refused: ") + e.what();
  }
  try {
    whole = sv::SceneToJson(sv::ParseSceneJson(sv::ParseJsonText(text), "scene.json")).dump();
  } catch (const nlohmann::json::exception& e) {
    whole = std::string("refused: scene.json: not valid JSON: ") + e.what();
  } catch (const sv::InputError& e) {
    whole = std::string("refused: ") + e.what();
  }
  if (split != whole) {
    std::fprintf(stderr, "ParseSceneText and the whole-document parse differ:\n  %s\n  %s\n",
                 split.substr(0, 400).c_str(), whole.substr(0, 400).c_str());
    std::abort();
  }
  return 0;
}
