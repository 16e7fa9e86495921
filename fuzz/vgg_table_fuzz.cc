// Fuzz target: the number tables of an Oxford VGG multi-view directory (core/vgg/vgg_text
// ReadNumberTable): 2D/*.corners ("x y"), 2D/*.lines ("x0 y0 x1 y1") and 2D/*.P (a 3x4 camera
// matrix, core/transfer/eval). The first byte picks the layout (modulo 3), the rest is the file.
#include <cstddef>
#include <cstdint>

#include "core/util/error.h"
#include "core/vgg/vgg_text.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const struct {
    const char* name;
    std::size_t columns;
    const char* layout;
  } kLayouts[] = {{"001.corners", 2, "x y"},
                  {"001.lines", 4, "x0 y0 x1 y1"},
                  {"001.P", 4, "a 3x4 camera matrix"}};
  const auto& layout = kLayouts[data[0] % 3];
  const auto file = sv::fuzz::ScratchDir() / layout.name;
  sv::fuzz::WriteBytes(file, sv::fuzz::AsText(data + 1, size - 1));
  try {
    const sv::vgg::NumberTable t = sv::vgg::ReadNumberTable(file, layout.columns, layout.layout);
    if (t.rows.size() != t.line_numbers.size()) __builtin_trap();
    for (const auto& row : t.rows)
      if (row.size() != t.columns || row.size() < layout.columns) __builtin_trap();
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  return 0;
}
