// Writes a scene directory atomically from a Scene whose images already exist as files (an
// importer's source images), copying them byte for byte so JPEGs are never re-encoded.
//
// The directory is built under a temporary name next to the target (same file system), its
// scene.json written last, the result validated with sv::LoadScene, and only then renamed into
// place. A failure at any step removes the temporary directory and leaves the target as it was;
// so a reader never sees a partial scene. Used by the importers (core/vgg); WriteScene
// (scene_io.h) writes decoded pixels instead, file by file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace sv {

struct SceneDirWriteOptions {
  // Replace an existing scene directory (one holding scene.json). Even with force, a non-empty
  // directory without scene.json is refused: it is not ours to delete.
  bool force = false;
};

// Throws InputError when `out` cannot receive a scene: it exists and is not a directory, or is a
// non-empty directory and force is off (or it holds no scene.json). Call it before expensive work.
void CheckSceneDirTarget(const std::filesystem::path& out, const SceneDirWriteOptions& options);

// Copies image_sources[i] to out/scene.views[i].image, writes scene.json (sv::SceneToJson),
// validates with sv::LoadScene and renames into place (replacing an old scene with force: old one
// renamed away, new one renamed in, old one removed). Creates missing parents of `out`.
void WriteSceneDirAtomic(const Scene& scene,
                         const std::vector<std::filesystem::path>& image_sources,
                         const std::filesystem::path& out, const SceneDirWriteOptions& options);

// The image of one view: a file copied byte for byte, or (when `file` is empty) encoded bytes an
// importer made (a photo turned upright from its EXIF orientation).
struct SceneImageSource {
  std::filesystem::path file;
  std::string bytes;
};
void WriteSceneDirAtomic(const Scene& scene, const std::vector<SceneImageSource>& images,
                         const std::filesystem::path& out, const SceneDirWriteOptions& options);

}  // namespace sv
