// Shared pieces of the fuzz targets (fuzz/*_fuzz.cc, issue 19): one libFuzzer entry point
// (LLVMFuzzerTestOneInput) per parser of untrusted input. Each target feeds the bytes to the
// parser exactly as the service or the CLI does and catches only the errors the parser documents
// for bad input (InputError, ApiError); anything else that escapes (a std::out_of_range, a
// nlohmann::json::type_error, ...) is a bug: it aborts and libFuzzer reports it as a crash. Built
// with clang and SPARSEVIEW_FUZZ they are libFuzzer executables; otherwise replay_main.cc turns
// each into a test that runs its committed corpus (ctest -L fuzz).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/util/json_text.h"

namespace sv::fuzz {

// With SV_FUZZ_VERBOSE set (replaying a corpus by hand), prints why an input was refused.
inline void Refused(const std::exception& e) {
  static const bool verbose = std::getenv("SV_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "  refused: %s\n", e.what());
}

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// The bytes as JSON, parsed as the loaders read text (ParseJsonText: nesting limit, a syntax
// error is the loaders' InputError); nullopt for text that is not JSON.
inline std::optional<nlohmann::json> ParseJsonInput(const std::uint8_t* data, std::size_t size) {
  try {
    return ParseJsonText(AsText(data, size));
  } catch (const nlohmann::json::parse_error&) {
    return std::nullopt;
  }
}

// A directory private to this process for the parsers that read files (VGG tables, COLMAP
// models, tar extraction, image headers): under /dev/shm when it exists (no disk I/O per input),
// removed at exit.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    std::filesystem::path base = "/dev/shm";
    if (!std::filesystem::is_directory(base, ec)) base = std::filesystem::temp_directory_path();
    auto d = base / ("sv-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d, ec);
    std::filesystem::create_directories(d);
    static const std::filesystem::path at_exit = d;
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(at_exit, ignored);
    });
    return d;
  }();
  return dir;
}

// An empty directory `name` under the scratch directory (emptied if it was there).
inline std::filesystem::path FreshDir(const std::string& name) {
  const auto d = ScratchDir() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline void WriteBytes(const std::filesystem::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Several files from one input: the parts between separator lines "\n=====\n" (the committed
// corpora use the same layout; missing parts are empty).
inline constexpr std::string_view kPartSeparator = "\n=====\n";
inline std::vector<std::string_view> SplitParts(std::string_view data, std::size_t n) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < n) {
    const std::size_t at = data.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(data.substr(0, at));
    data.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(data);
  parts.resize(n);
  return parts;
}

}  // namespace sv::fuzz
