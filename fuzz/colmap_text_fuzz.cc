// Fuzz target: COLMAP sparse models in the text form (cameras.txt, images.txt, points3D.txt)
// (core/colmap ReadModel), the input of `sparseview import colmap`. One input holds the three
// files, separated by lines "=====" (fuzz_support.h SplitParts). A model that reads must write and
// read back to the same counts.
#include <cstddef>
#include <cstdint>

#include "core/colmap/colmap_model.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = sv::fuzz::SplitParts(sv::fuzz::AsText(data, size), 3);
  const auto dir = sv::fuzz::FreshDir("model");
  sv::fuzz::WriteBytes(dir / "cameras.txt", parts[0]);
  sv::fuzz::WriteBytes(dir / "images.txt", parts[1]);
  sv::fuzz::WriteBytes(dir / "points3D.txt", parts[2]);
  sv::colmap::Model model;
  try {
    model = sv::colmap::ReadModel(dir, sv::colmap::Format::kText);
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
    return 0;
  }
  const auto again = sv::fuzz::FreshDir("again");
  sv::colmap::WriteModelText(model, again);
  const sv::colmap::Model back = sv::colmap::ReadModel(again, sv::colmap::Format::kText);
  if (back.cameras.size() != model.cameras.size() || back.images.size() != model.images.size() ||
      back.points3D.size() != model.points3D.size())
    __builtin_trap();
  return 0;
}
