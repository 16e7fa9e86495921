// Fuzz target: the track tables of an Oxford VGG multi-view directory (core/vgg/vgg_text
// ReadMatchTable): 2D/nview-corners and 2D/nview-lines, one column per view holding a row index
// into that view's file or "*".
#include <cstddef>
#include <cstdint>

#include "core/util/error.h"
#include "core/vgg/vgg_text.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = sv::fuzz::ScratchDir() / "nview-corners";
  sv::fuzz::WriteBytes(file, sv::fuzz::AsText(data, size));
  try {
    const sv::vgg::MatchTable t = sv::vgg::ReadMatchTable(file, "corner");
    if (t.rows.size() != t.line_numbers.size()) __builtin_trap();
    for (const auto& row : t.rows) {
      if (row.size() != t.columns) __builtin_trap();
      for (const auto& idx : row)
        if (idx && *idx < 0) __builtin_trap();
    }
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  return 0;
}
