// Reading and writing scene directories (scene format v1, proto/scene.md). LoadScene is the one
// loader every entry point uses: it validates everything and throws InputError with a message
// that names the file, the view, the field and the offending value.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "core/scene/scene.h"

namespace sv {

struct LoadSceneOptions {
  bool decode_images = true;  // Decode pixels into SceneView::pixels (and check the size).
  // Refuse images whose header declares more pixels than this before decoding (pixel bombs).
  long long max_image_pixels = 100'000'000;
};

// Loads `dir`/scene.json and its images. Throws InputError on any invalid input.
Scene LoadScene(const std::filesystem::path& dir, const LoadSceneOptions& options = {});

// Parses and validates an already-read scene.json document; `source` names it in messages.
// Does not touch images.
Scene ParseSceneJson(const nlohmann::json& doc, const std::string& source);

// Parses and validates scene.json's text (LoadScene's first step; images untouched): the same
// scene, or the same InputError, as ParseSceneJson of ParseJsonText(text) (a JSON error reads
// "SOURCE: not valid JSON: ..."), with a large scene's views parsed on a few threads.
Scene ParseSceneText(std::string_view text, const std::string& source);

// Serializes a scene to its scene.json document (pixels are not included).
nlohmann::json SceneToJson(const Scene& scene);

// Writes `scene` into `dir` (created if needed): every view's `pixels` as its `image` file, then
// scene.json last, atomically, so a failure never leaves a partial scene.json.
void WriteScene(const Scene& scene, const std::filesystem::path& dir);

// Reads only the size from an image file header, without decoding pixels. Returns false when the
// format is not recognized.
bool ReadImageSize(const std::filesystem::path& path, int* width, int* height);

// The same from an image already in memory.
bool ImageSizeFromBytes(const std::string& bytes, int* width, int* height);

// A JPEG cut short still "decodes" (libjpeg warns and fills grey): true when an end-of-image
// marker follows the last start-of-scan (entropy-coded data stuff every 0xFF with 0x00, so neither
// marker occurs inside a scan). False for data that hold no scan at all.
bool JpegLooksComplete(const std::string& bytes);

}  // namespace sv
