// Fuzz target: COLMAP sparse models in the text form (cameras.txt, images.txt, points3D.txt)
// (core/colmap ReadModel), the input of `sparseview import colmap`. One input holds the three
// files, separated by lines "=====" (fuzz_support.h SplitParts). A model that reads must write and
// read back to the same counts.
#include <cstddef>
#include <cstdint>

#include "fuzz/colmap_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return sv::fuzz::FuzzColmapModel(data, size, sv::colmap::Format::kText, ".txt",
                                   &sv::colmap::WriteModelText);
}
