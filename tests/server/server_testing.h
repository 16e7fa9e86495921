// Test support for the HTTP service: scene directories with random content, a ustar writer that can
// also write the hostile members the reader must refuse, and synchronous calls into the Service.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace sv::testing {

struct TestSceneSpec {
  int views = 2;
  int width = 64;
  int height = 48;
  int points = 12;
  std::uint64_t seed = 1;
  std::string name = "test-scene";
  std::string extension = ".png";
  bool smooth = false;  // Gradients instead of noise: large images that compress to small files.
};

// Writes a valid scene (scene format v1) with noise images into `dir` via sv::WriteScene.
void WriteTestScene(const std::filesystem::path& dir, const TestSceneSpec& spec);

// A seeds document for a TestSceneSpec scene: valid JSON naming three known points, too few for
// any transfer method (422 from the engine, 503 engine_unavailable where it is not built).
nlohmann::json TooFewSeeds();

// One tar member as the writer emits it; `type` is the ustar typeflag.
struct TarMember {
  std::string name;
  std::string data;
  char type = '0';
  std::string linkname;
  bool gnu_magic = false;                    // "ustar  \0" instead of POSIX "ustar\0" "00".
  std::string prefix;                        // POSIX prefix field.
  std::uint64_t declared_size = UINT64_MAX;  // Size field when it must differ from data.size().
};

// A ustar archive of `members`, with the two zero blocks at the end when `end_marker`.
std::string MakeTar(const std::vector<TarMember>& members, bool end_marker = true);
// Every regular file under `dir` (relative names, sorted), as a POSIX ustar archive.
std::string TarOfDirectory(const std::filesystem::path& dir);

// Every path under `root` (relative, sorted), directories included.
std::vector<std::string> ListTree(const std::filesystem::path& root);

std::string ReadBinary(const std::filesystem::path& path);

}  // namespace sv::testing

namespace sv::testing {

// The operations of proto/openapi.yaml: (METHOD, path template) -> documented statuses, read with
// a line parser that relies on the file's two-space indentation (and fails loudly when a line
// under `paths:` does not fit it), plus x-sparseview-any-route-statuses and the schema files
// referenced with $ref.
struct OpenApiDoc {
  std::map<std::pair<std::string, std::string>, std::set<int>> operations;
  std::set<int> any_route_statuses;
  std::set<std::string> schema_files;
};
OpenApiDoc ReadOpenApi(const std::filesystem::path& file);
// The project's proto/ directory.
std::filesystem::path ProtoDir();

}  // namespace sv::testing
