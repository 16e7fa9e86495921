#include "tests/server/server_testing.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>

#include "core/scene/scene.h"
#include "core/scene/scene_io.h"

namespace sv::testing {

nlohmann::json TooFewSeeds() {
  return {{"width", 64},
          {"height", 48},
          {"seeds",
           {{{"id", 0}, {"x", 10.0}, {"y", 10.0}},
            {{"id", 1}, {"x", 30.0}, {"y", 12.0}},
            {{"id", 2}, {"x", 20.0}, {"y", 30.0}}}}};
}

void WriteTestScene(const std::filesystem::path& dir, const TestSceneSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> ux(0.0, spec.width - 1.0), uy(0.0, spec.height - 1.0);
  Scene scene;
  scene.name = spec.name;
  for (int v = 0; v < spec.views; ++v) {
    SceneView view;
    view.image = "images/" + std::to_string(v) + spec.extension;
    view.width = spec.width;
    view.height = spec.height;
    view.pixels = cv::Mat(spec.height, spec.width, CV_8UC3);
    if (spec.smooth) {
      for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x)
          view.pixels.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x * 255 / spec.width),
                                                      static_cast<uchar>(y * 255 / spec.height),
                                                      static_cast<uchar>((x + y + v) & 255));
    } else {
      cv::theRNG().state = spec.seed * 31 + static_cast<std::uint64_t>(v);
      cv::randu(view.pixels, cv::Scalar::all(0), cv::Scalar::all(255));
    }
    for (int p = 0; p < spec.points; ++p)
      view.points.push_back({p, ux(rng), uy(rng)});
    view.edges.push_back({0, 1});
    scene.views.push_back(std::move(view));
  }
  WriteScene(scene, dir);
}

namespace {

void PutOctal(char* field, size_t width, std::uint64_t v) {
  std::snprintf(field, width, "%0*llo", static_cast<int>(width - 1),
                static_cast<unsigned long long>(v));
}

}  // namespace

std::string MakeTar(const std::vector<TarMember>& members, bool end_marker) {
  std::string out;
  for (const TarMember& m : members) {
    char h[512];
    std::memset(h, 0, sizeof h);
    std::memcpy(h, m.name.data(), std::min<size_t>(m.name.size(), 100));
    PutOctal(h + 100, 8, m.type == '5' ? 0755 : 0644);
    PutOctal(h + 108, 8, 0);
    PutOctal(h + 116, 8, 0);
    const std::uint64_t size = m.declared_size != UINT64_MAX ? m.declared_size : m.data.size();
    PutOctal(h + 124, 12, size);
    PutOctal(h + 136, 12, 1700000000);
    h[156] = m.type;
    std::memcpy(h + 157, m.linkname.data(), std::min<size_t>(m.linkname.size(), 100));
    if (m.gnu_magic) {
      std::memcpy(h + 257, "ustar  ", 8);
    } else {
      std::memcpy(h + 257, "ustar", 6);
      std::memcpy(h + 263, "00", 2);
      std::memcpy(h + 345, m.prefix.data(), std::min<size_t>(m.prefix.size(), 155));
    }
    std::memset(h + 148, ' ', 8);
    unsigned sum = 0;
    for (unsigned char c : h)
      sum += c;
    std::snprintf(h + 148, 8, "%06o", sum);
    h[155] = ' ';
    out.append(h, 512);
    out += m.data;
    out.append((512 - m.data.size() % 512) % 512, '\0');
  }
  if (end_marker) out.append(1024, '\0');
  return out;
}

std::vector<std::string> ListTree(const std::filesystem::path& root) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(root, ec);
       it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
    out.push_back(it->path().lexically_relative(root).string());  // Links are not followed.
  std::sort(out.begin(), out.end());
  return out;
}

std::string ReadBinary(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string TarOfDirectory(const std::filesystem::path& dir) {
  std::vector<TarMember> members;
  for (const std::string& rel : ListTree(dir))
    if (std::filesystem::is_regular_file(dir / rel))
      members.push_back({rel, ReadBinary(dir / rel)});
  return MakeTar(members);
}

}  // namespace sv::testing

namespace sv::testing {

std::filesystem::path ProtoDir() {
  return std::filesystem::path(SV_SOURCE_DIR) / "proto";
}

OpenApiDoc ReadOpenApi(const std::filesystem::path& file) {
  std::istringstream in(ReadBinary(file));
  if (in.str().empty()) throw std::runtime_error("cannot read " + file.string());
  OpenApiDoc doc;
  std::string line, path, method;
  bool in_paths = false, in_responses = false;
  int lineno = 0;
  auto fail = [&](const std::string& why) {
    throw std::runtime_error(file.string() + ":" + std::to_string(lineno) + ": " + why + ": " +
                             line);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (auto p = line.find("$ref: "); p != std::string::npos) {
      std::string ref = line.substr(p + 6);
      if (ref.find(".schema.json") != std::string::npos) doc.schema_files.insert(ref);
    }
    const size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos || line[indent] == '#') continue;
    const std::string key = line.substr(indent);
    if (indent == 0) {
      in_paths = key == "paths:";
      if (key.rfind("x-sparseview-any-route-statuses:", 0) == 0) {
        std::string list = key.substr(key.find('[') + 1);
        std::stringstream ss(list);
        std::string item;
        while (std::getline(ss, item, ','))
          doc.any_route_statuses.insert(std::stoi(item));
      }
      continue;
    }
    if (!in_paths) continue;
    if (indent % 2 != 0) fail("odd indentation under paths");
    if (indent == 2) {
      if (key.size() < 2 || key[0] != '/' || key.back() != ':') fail("expected a path");
      path = key.substr(0, key.size() - 1);
      method.clear();
    } else if (indent == 4) {
      static const std::set<std::string> methods = {
          "get:", "put:", "post:", "delete:", "patch:", "head:", "options:"};
      if (methods.count(key)) {
        method = key.substr(0, key.size() - 1);
        for (char& c : method)
          c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        doc.operations[{method, path}];
      } else if (key == "parameters:") {
        method.clear();
      } else if (key.rfind("- ", 0) != 0) {
        fail("unexpected key at operation level");
      }
      in_responses = false;
    } else if (indent == 6 && !method.empty()) {
      in_responses = key == "responses:";
    } else if (indent == 8 && in_responses) {
      if (key.size() != 6 || key[0] != '\'' || key[4] != '\'' || key[5] != ':')
        fail("expected a quoted status code");
      doc.operations[{method, path}].insert(std::stoi(key.substr(1, 3)));
    }
  }
  return doc;
}

}  // namespace sv::testing
