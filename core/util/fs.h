// File-system helpers: crash-safe writes (temporary name, fsync, rename) and whole-file reads.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace sv {

// Writes `data` to `path` so that a crash at any moment leaves either the old file or the new one:
// writes a temporary file in the same directory, fsyncs it, renames it over `path`, fsyncs the
// directory. Throws std::runtime_error naming the path on failure (and removes the temporary).
void WriteFileAtomic(const std::filesystem::path& path, std::string_view data);

// Reads a whole file. Throws InputError naming the path when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

// A name no other call, thread or process makes (hex: nanoseconds since the epoch, a random
// number, a per-process counter), for temporary files, version directories and job ids.
std::string UniqueName();

// fsyncs a directory so that renames inside it are durable.
void SyncDirectory(const std::filesystem::path& dir);

// True when `child` (after lexical normalization) stays inside `root`: no "..", not absolute.
bool IsRelativeInside(const std::filesystem::path& child);

// File-name order with digit runs compared by value: "2" < "10", and plain order for zero-padded
// names such as "001" < "002" (the order of the importers' views).
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace sv
