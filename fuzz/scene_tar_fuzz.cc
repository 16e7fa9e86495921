// Fuzz target: scene tar archives (server/http/tar_reader ExtractTar), the body of
// PUT /v1/scenes/{name}. Each input is extracted into a fresh scratch directory with small limits
// (so that a declared size cannot make one input write a gigabyte); every refusal must be a
// TarError, and nothing may be written outside the directory.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>

#include "fuzz/fuzz_support.h"
#include "server/http/tar_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path dest = sv::fuzz::FreshDir("tar/dest");
  std::istringstream in(std::string(sv::fuzz::AsText(data, size)));
  sv::server::TarLimits limits;
  limits.max_member_bytes = 1 << 20;
  limits.max_total_bytes = 4 << 20;
  limits.max_members = 64;
  try {
    const sv::server::TarStats stats = sv::server::ExtractTar(in, dest, limits);
    (void)stats;
  } catch (const sv::server::TarError& e) {
    sv::fuzz::Refused(e);
  }
  // The archive may only ever create entries below dest: the scratch directory's other entries
  // are just "tar".
  for (const auto& e : std::filesystem::directory_iterator(sv::fuzz::ScratchDir()))
    if (e.path().filename() != "tar") __builtin_trap();
  for (const auto& e : std::filesystem::directory_iterator(dest.parent_path()))
    if (e.path().filename() != "dest") __builtin_trap();
  return 0;
}
