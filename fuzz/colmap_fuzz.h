// The body of both COLMAP fuzz targets (colmap_text_fuzz.cc, colmap_binary_fuzz.cc): the input's
// three parts (fuzz_support.h SplitParts) written as cameras, images and points3D files with
// `extension`, read as `format`; a model that reads must write (`write`) and read back to the
// same counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/colmap/colmap_model.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

namespace sv::fuzz {

inline int FuzzColmapModel(const std::uint8_t* data, std::size_t size, colmap::Format format,
                           const std::string& extension,
                           void (*write)(const colmap::Model&, const std::filesystem::path&)) {
  const auto parts = SplitParts(AsText(data, size), 3);
  const auto dir = FreshDir("model");
  WriteBytes(dir / ("cameras" + extension), parts[0]);
  WriteBytes(dir / ("images" + extension), parts[1]);
  WriteBytes(dir / ("points3D" + extension), parts[2]);
  colmap::Model model;
  try {
    model = colmap::ReadModel(dir, format);
  } catch (const InputError& e) {
    Refused(e);
    return 0;
  }
  const auto again = FreshDir("again");
  write(model, again);
  const colmap::Model back = colmap::ReadModel(again, format);
  if (back.cameras.size() != model.cameras.size() || back.images.size() != model.images.size() ||
      back.points3D.size() != model.points3D.size())
    __builtin_trap();
  return 0;
}

}  // namespace sv::fuzz
