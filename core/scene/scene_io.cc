#include "core/scene/scene_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/codec/image_file.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"
#include "core/util/parallel.h"

namespace sv {
namespace {

using nlohmann::json;

// Names a JSON value for messages: short, with its type when it is not a number.
std::string Describe(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  if (v.is_string()) return "the string " + s;
  if (v.is_boolean()) return "the boolean " + s;
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array " + s;
  if (v.is_object()) return "an object " + s;
  return s;
}

// Collects the context of a message: "<file>: views[1].points[3].x".
struct Where {
  const std::string& source;
  std::string path;

  Where operator[](const std::string& key) const {
    return {source, path.empty() ? key : path + "." + key};
  }
  Where operator[](size_t index) const {
    return {source, path + "[" + std::to_string(index) + "]"};
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(source + ": " + (path.empty() ? "" : path + ": ") + what, path);
  }
};

const json& Require(const json& obj, const char* key, const Where& w) {
  auto it = obj.find(key);
  if (it == obj.end()) w[key].Fail("missing (required)");
  return *it;
}

std::int64_t RequireInt(const json& v, const Where& w, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) {
    // 3.0 is accepted as 3: JSON writers differ on integral doubles.
    if (v.is_number_float()) {
      const double d = v.get<double>();
      if (std::isfinite(d) && d == std::floor(d) && d >= static_cast<double>(lo) &&
          d <= static_cast<double>(hi))
        return static_cast<std::int64_t>(d);
    }
    w.Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
           Describe(v));
  }
  const bool neg = v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() < 0;
  if (!neg && v.is_number_unsigned() &&
      v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    w.Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
           v.dump());
  const std::int64_t i = v.get<std::int64_t>();
  if (i < lo || i > hi)
    w.Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
           std::to_string(i));
  return i;
}

double RequireFinite(const json& v, const Where& w) {
  // nlohmann parses 1e999 as inf and writes NaN as null; both are refused here.
  if (!v.is_number()) w.Fail("expected a finite number, got " + Describe(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) w.Fail("expected a finite number, got " + FormatValue(d));
  return d;
}

std::string RequireString(const json& v, const Where& w) {
  if (!v.is_string()) w.Fail("expected a string, got " + Describe(v));
  return v.get<std::string>();
}

json ExtraFields(const json& obj, std::initializer_list<const char*> known) {
  json extra = json::object();
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool is_known = false;
    for (const char* k : known)
      is_known = is_known || it.key() == k;
    if (!is_known) extra[it.key()] = it.value();
  }
  return extra;
}

SceneView ParseView(const json& jv, const Where& w) {
  if (!jv.is_object()) w.Fail("expected an object (a view), got " + Describe(jv));
  SceneView view;
  view.image = RequireString(Require(jv, "image", w), w["image"]);
  if (!IsRelativeInside(view.image))
    w["image"].Fail("\"" + view.image +
                    "\" escapes the scene directory (accepted: a relative path inside it, "
                    "without \"..\" above the scene root)");
  constexpr std::int64_t kMaxSide = 1 << 16;
  view.width = static_cast<int>(RequireInt(Require(jv, "width", w), w["width"], 1, kMaxSide));
  view.height = static_cast<int>(RequireInt(Require(jv, "height", w), w["height"], 1, kMaxSide));

  const json& jpoints = Require(jv, "points", w);
  if (!jpoints.is_array())
    w["points"].Fail("expected an array of {id, x, y}, got " + Describe(jpoints));
  std::set<PointId> ids;
  const double tol = kPointOutsideTolerancePx;
  const double xmax = view.width - 0.5 + tol, ymax = view.height - 0.5 + tol, lo = -0.5 - tol;
  for (size_t i = 0; i < jpoints.size(); ++i) {
    const Where wp = w["points"][i];
    const json& jp = jpoints[i];
    if (!jp.is_object()) wp.Fail("expected an object {id, x, y}, got " + Describe(jp));
    ViewPoint p;
    p.id = RequireInt(Require(jp, "id", wp), wp["id"], 0, std::numeric_limits<std::int64_t>::max());
    p.x = RequireFinite(Require(jp, "x", wp), wp["x"]);
    p.y = RequireFinite(Require(jp, "y", wp), wp["y"]);
    if (auto g = jp.find("guided"); g != jp.end()) {
      if (!g->is_boolean()) wp["guided"].Fail("expected true or false, got " + Describe(*g));
      p.guided = g->get<bool>();
    }
    if (p.x < lo || p.x > xmax || p.y < lo || p.y > ymax) {
      std::ostringstream m;
      m << "point id " << p.id << " at (" << FormatValue(p.x) << ", " << FormatValue(p.y)
        << ") is outside the " << view.width << "x" << view.height << " image (accepted: x in ["
        << FormatValue(lo) << ", " << FormatValue(xmax) << "], y in [" << FormatValue(lo) << ", "
        << FormatValue(ymax) << "]; the top-left pixel centre is (0, 0))";
      wp.Fail(m.str());
    }
    if (!ids.insert(p.id).second)
      wp["id"].Fail("duplicate point id " + std::to_string(p.id) + " in this view");
    view.points.push_back(p);
  }

  if (auto it = jv.find("edges"); it != jv.end()) {
    const json& jedges = *it;
    if (!jedges.is_array())
      w["edges"].Fail("expected an array of [id, id] pairs, got " + Describe(jedges));
    std::set<std::pair<PointId, PointId>> seen;
    for (size_t i = 0; i < jedges.size(); ++i) {
      const Where we = w["edges"][i];
      const json& je = jedges[i];
      if (!je.is_array() || je.size() != 2)
        we.Fail("expected a pair [id, id], got " + Describe(je));
      ViewEdge e;
      e.a = RequireInt(je[0], we[0], 0, std::numeric_limits<std::int64_t>::max());
      e.b = RequireInt(je[1], we[1], 0, std::numeric_limits<std::int64_t>::max());
      if (e.a == e.b) we.Fail("edge connects point id " + std::to_string(e.a) + " to itself");
      for (PointId id : {e.a, e.b})
        if (!ids.count(id))
          we.Fail("edge names point id " + std::to_string(id) + ", which this view does not have");
      // Duplicates are harmless for triangulation; keep one.
      if (seen.insert({std::min(e.a, e.b), std::max(e.a, e.b)}).second) view.edges.push_back(e);
    }
  }
  view.extra = ExtraFields(jv, {"image", "width", "height", "points", "edges"});
  return view;
}

std::uint32_t Be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) |
         p[3];
}

bool SizeFromHeader(const std::string& bytes, int* width, int* height) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  // PNG: signature, then the IHDR chunk.
  if (n >= 24 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0 &&
      std::memcmp(b + 12, "IHDR", 4) == 0) {
    *width = static_cast<int>(std::min<std::uint32_t>(Be32(b + 16), 1u << 30));
    *height = static_cast<int>(std::min<std::uint32_t>(Be32(b + 20), 1u << 30));
    return true;
  }
  // JPEG: walk the markers to the first start-of-frame.
  if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    size_t i = 2;
    while (i + 9 < n) {
      if (b[i] != 0xFF) return false;
      const unsigned char m = b[i + 1];
      if (m == 0xFF) {
        ++i;
        continue;
      }
      if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
        i += 2;
        continue;
      }
      const size_t len = (size_t(b[i + 2]) << 8) | b[i + 3];
      const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
      if (sof) {
        *height = (b[i + 5] << 8) | b[i + 6];
        *width = (b[i + 7] << 8) | b[i + 8];
        return true;
      }
      if (len < 2) return false;
      i += 2 + len;
    }
    return false;
  }
  // PNM (P2, P3, P5, P6): magic, then width and height, comments allowed.
  if (n >= 2 && b[0] == 'P' && (b[1] == '2' || b[1] == '3' || b[1] == '5' || b[1] == '6')) {
    size_t i = 2;
    long long vals[2];
    for (long long& v : vals) {
      for (;;) {
        while (i < n && std::isspace(b[i]))
          ++i;
        if (i < n && b[i] == '#') {
          while (i < n && b[i] != '\n')
            ++i;
          continue;
        }
        break;
      }
      if (i >= n || !std::isdigit(b[i])) return false;
      v = 0;
      while (i < n && std::isdigit(b[i]) && v < (1ll << 31))
        v = v * 10 + (b[i++] - '0');
    }
    *width = static_cast<int>(std::min<long long>(vals[0], 1 << 30));
    *height = static_cast<int>(std::min<long long>(vals[1], 1 << 30));
    return true;
  }
  return false;
}

void LoadViewImage(SceneView& view, size_t index, const std::filesystem::path& dir,
                   const std::string& source, const LoadSceneOptions& options) {
  const Where w{source, "views[" + std::to_string(index) + "].image"};
  const std::filesystem::path path = dir / view.image;
  // A symlink inside the directory could still point outside it.
  std::error_code ec;
  const auto root = std::filesystem::weakly_canonical(dir, ec);
  const auto real = std::filesystem::weakly_canonical(path, ec);
  const auto rel = real.lexically_relative(root);
  if (!ec && (rel.empty() || *rel.begin() == ".."))
    w.Fail("\"" + view.image + "\" resolves outside the scene directory");
  if (!std::filesystem::is_regular_file(path, ec))
    w.Fail("image file \"" + view.image + "\" is missing (looked for " + path.string() + ")");
  std::string bytes;
  try {
    bytes = ReadFile(path);
  } catch (const InputError& e) {
    w.Fail(e.what());
  }
  int hw = 0, hh = 0;
  if (!SizeFromHeader(bytes, &hw, &hh))
    w.Fail("\"" + view.image + "\" is not a PNG, JPEG or PGM/PPM image (accepted formats)");
  if (hw != view.width || hh != view.height)
    w.Fail("\"" + view.image + "\" is " + std::to_string(hw) + "x" + std::to_string(hh) +
           " but the view declares " + std::to_string(view.width) + "x" +
           std::to_string(view.height));
  if (static_cast<long long>(hw) * hh > options.max_image_pixels)
    w.Fail("\"" + view.image + "\" has " + std::to_string(static_cast<long long>(hw) * hh) +
           " pixels, more than the limit of " + std::to_string(options.max_image_pixels));
  if (!options.decode_images) return;
  // libpng / libjpeg-turbo / PNM directly (core/codec/image_file.h), as cv::imdecode(IMREAD_COLOR)
  // decoded them.
  const cv::Mat img = codec::DecodeImageBgr(bytes.data(), bytes.size());
  if (img.empty()) w.Fail("\"" + view.image + "\" cannot be decoded (corrupt or truncated image)");
  if (img.cols != view.width || img.rows != view.height)
    w.Fail("\"" + view.image + "\" decodes to " + std::to_string(img.cols) + "x" +
           std::to_string(img.rows) + " but the view declares " + std::to_string(view.width) + "x" +
           std::to_string(view.height));
  view.pixels = img;
}

}  // namespace

bool ReadImageSize(const std::filesystem::path& path, int* width, int* height) {
  std::string bytes;
  try {
    bytes = ReadFile(path);
  } catch (const InputError&) {
    return false;
  }
  return SizeFromHeader(bytes, width, height);
}

bool ImageSizeFromBytes(const std::string& bytes, int* width, int* height) {
  return SizeFromHeader(bytes, width, height);
}

bool JpegLooksComplete(const std::string& bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  size_t last_sos = std::string::npos;
  for (size_t i = 0; i + 1 < bytes.size(); ++i)
    if (b[i] == 0xFF && b[i + 1] == 0xDA) last_sos = i;
  if (last_sos == std::string::npos) return false;
  for (size_t i = last_sos + 2; i + 1 < bytes.size(); ++i)
    if (b[i] == 0xFF && b[i + 1] == 0xD9) return true;
  return false;
}

namespace {

// The top-level fields of a scene (format, version, name, extra fields) and the check that
// "views" is an array of at least two (`num_views` of them: the split load below parses them
// apart); the views themselves are the caller's.
Scene ParseSceneRoot(const json& doc, const Where& w, std::optional<size_t> num_views) {
  if (!doc.is_object()) w.Fail("expected a JSON object at the top level, got " + Describe(doc));
  if (auto it = doc.find("format"); it != doc.end()) {
    if (!it->is_string() || it->get<std::string>() != kSceneFormatName)
      w["format"].Fail("expected \"" + std::string(kSceneFormatName) + "\", got " + Describe(*it));
  }
  const std::int64_t version = RequireInt(Require(doc, "version", w), w["version"], 0, 1 << 30);
  if (version != kSceneFormatVersion)
    w["version"].Fail("unsupported scene format version " + std::to_string(version) +
                      " (this build reads version " + std::to_string(kSceneFormatVersion) + ")");
  Scene scene;
  scene.name = RequireString(Require(doc, "name", w), w["name"]);
  const json& jviews = Require(doc, "views", w);
  if (!jviews.is_array()) w["views"].Fail("expected an array of views, got " + Describe(jviews));
  const size_t n = num_views.value_or(jviews.size());
  if (n < 2) w["views"].Fail("a scene needs at least two views, got " + std::to_string(n));
  scene.extra = ExtraFields(doc, {"format", "version", "name", "views"});
  return scene;
}

// scene.json split by one scan of its text: the elements of the top-level "views" array, and
// the text with that array emptied. A large scene's views are then parsed on a few threads (a
// 50-view scene of 10,000 points is a 22 MB text, 0.4 s for one thread to parse). False when the
// text is not plainly shaped so (not an object; no "views" array, or two; an unterminated
// string; unbalanced or too deeply nested brackets): the caller parses it whole, which says what
// is wrong.
struct SplitSceneText {
  std::string root;
  std::vector<std::string_view> views;
};

bool SplitViews(std::string_view text, SplitSceneText* out) {
  constexpr size_t kNone = std::string_view::npos;
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  size_t first = 0;
  while (first < text.size() && space(text[first]))
    ++first;
  if (first == text.size() || text[first] != '{') return false;
  int depth = 0, arrays = 0;
  bool in_string = false, in_views = false, expect_value = false, after_comma = false;
  size_t string_start = 0, open = kNone, close = kNone, element = kNone;
  std::string_view last_string, key;
  auto end_element = [&](size_t i) {
    if (element == kNone) return;
    size_t e = i;
    while (e > element && space(text[e - 1]))
      --e;
    out->views.push_back(text.substr(element, e - element));
    element = kNone;
  };
  for (size_t i = first; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
        if (depth == 1) last_string = text.substr(string_start + 1, i - string_start - 1);
      }
      continue;
    }
    if (space(c)) continue;
    if (depth == 2 && in_views && element == kNone && c != ',' && c != ']') element = i;
    const bool value_start = expect_value && depth == 1;
    if (value_start) expect_value = false;
    switch (c) {
      case '"':
        in_string = true;
        string_start = i;
        break;
      case ':':
        if (depth == 1) {
          key = last_string;
          expect_value = true;
        }
        break;
      case ',':
        if (depth == 2 && in_views) {
          if (element == kNone) return false;  // "[," or ",,": a syntax error.
          end_element(i);
          after_comma = true;
        }
        break;
      case '[':
      case '{':
        if (depth >= kMaxJsonDepth) return false;
        if (value_start && c == '[' && key == "views") {
          if (++arrays > 1) return false;
          in_views = true;
          open = i;
        }
        ++depth;
        break;
      case ']':
      case '}':
        if (depth == 0) return false;
        --depth;
        if (depth == 1 && in_views) {
          if (c != ']' || (element == kNone && after_comma)) return false;  // "},]"
          end_element(i);
          in_views = false;
          close = i;
        }
        break;
      default:
        // Outside strings JSON has only numbers and the literals true, false and null besides
        // the structure; anything else (a NUL byte, which ends nlohmann's input) is left to
        // the whole parse to report.
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '+' && c != '.')
          return false;
        break;
    }
  }
  if (in_string || depth != 0 || arrays != 1) return false;
  out->root.reserve(open + 1 + text.size() - close);
  out->root.append(text.substr(0, open + 1));
  out->root.append(text.substr(close));
  return true;
}

}  // namespace

Scene ParseSceneJson(const json& doc, const std::string& source) {
  const Where w{source, ""};
  Scene scene = ParseSceneRoot(doc, w, std::nullopt);
  const json& jviews = doc["views"];
  for (size_t i = 0; i < jviews.size(); ++i)
    scene.views.push_back(ParseView(jviews[i], w["views"][i]));
  return scene;
}

Scene ParseSceneText(std::string_view text, const std::string& source) {
  auto parse_whole = [&] {
    json doc;
    try {
      doc = ParseJsonText(text);
    } catch (const json::exception& e) {  // Syntax errors and number overflow (1e999).
      throw InputError(source + ": not valid JSON: " + e.what());
    }
    return ParseSceneJson(doc, source);
  };
  // The views parsed apart on a few threads when the text splits; any JSON error in a part and
  // the whole text is parsed again, so that the message is the one a whole parse gives (its line
  // and column). Validation errors are those of ParseSceneJson, in its order.
  Scene scene;
  SplitSceneText split;
  bool whole = !SplitViews(text, &split);
  if (!whole) {
    json root;
    try {
      root = json::parse(split.root);
    } catch (const json::exception&) {
      whole = true;
    }
    if (!whole) {
      // First every part's JSON (a syntax error anywhere is the whole parse's error, before any
      // validation), then the top-level fields, then the views in order.
      const size_t count = split.views.size();
      const int n = static_cast<int>(count);
      std::vector<json> jviews(count);
      std::vector<char> bad_json(count, 0);
      ParallelFor(n, [&](int i) {
        try {
          jviews[size_t(i)] = json::parse(split.views[size_t(i)]);
        } catch (const json::exception&) {
          bad_json[size_t(i)] = 1;
        }
      });
      whole = std::find(bad_json.begin(), bad_json.end(), 1) != bad_json.end();
      if (!whole) {
        const Where w{source, ""};
        scene = ParseSceneRoot(root, w, count);
        scene.views.resize(count);
        std::vector<std::exception_ptr> failed(count);
        ParallelFor(n, [&](int i) {
          try {
            scene.views[size_t(i)] = ParseView(jviews[size_t(i)], w["views"][size_t(i)]);
          } catch (...) {
            failed[size_t(i)] = std::current_exception();
          }
          jviews[size_t(i)] = json();  // Freed on this thread.
        });
        for (const std::exception_ptr& e : failed)
          if (e) std::rethrow_exception(e);
      }
    }
  }
  if (whole) scene = parse_whole();
  return scene;
}

Scene LoadScene(const std::filesystem::path& dir, const LoadSceneOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError(dir.string() +
                     ": not a scene directory (expected a directory holding "
                     "scene.json and its images)");
  const std::filesystem::path file = dir / "scene.json";
  if (!std::filesystem::exists(file, ec))
    throw InputError(file.string() +
                     ": missing (a scene directory holds scene.json; see "
                     "proto/scene.md)");
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(file.string() + ": not a regular file");
  const std::string text = ReadFile(file);
  const std::string source = file.string();
  Scene scene = ParseSceneText(text, source);
  scene.dir = dir;
  // Views are independent: read and decoded on a few threads; a failure reports the lowest
  // failing view, as a serial loop would.
  ParallelFor(static_cast<int>(scene.views.size()), [&](int i) {
    LoadViewImage(scene.views[size_t(i)], size_t(i), dir, source, options);
  });
  return scene;
}

json SceneToJson(const Scene& scene) {
  json doc = scene.extra.is_object() ? scene.extra : json::object();
  doc["format"] = kSceneFormatName;
  doc["version"] = kSceneFormatVersion;
  doc["name"] = scene.name;
  json views = json::array();
  for (const auto& v : scene.views) {
    json jv = v.extra.is_object() ? v.extra : json::object();
    jv["image"] = v.image;
    jv["width"] = v.width;
    jv["height"] = v.height;
    json pts = json::array();
    for (const auto& p : v.points) {
      json jp = {{"id", p.id}, {"x", p.x}, {"y", p.y}};
      if (p.guided) jp["guided"] = true;  // Detected points keep the plain v1 form.
      pts.push_back(std::move(jp));
    }
    jv["points"] = std::move(pts);
    json edges = json::array();
    for (const auto& e : v.edges)
      edges.push_back({e.a, e.b});
    jv["edges"] = std::move(edges);
    views.push_back(std::move(jv));
  }
  doc["views"] = std::move(views);
  return doc;
}

void WriteScene(const Scene& scene, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const SceneView& v = scene.views[i];
    if (!IsRelativeInside(v.image))
      throw InputError("views[" + std::to_string(i) + "].image: \"" + v.image +
                       "\" escapes the scene directory");
    if (v.pixels.empty())
      throw std::runtime_error("WriteScene: view " + std::to_string(i) + " has no pixels");
    const std::filesystem::path path = dir / v.image;
    std::filesystem::create_directories(path.parent_path());
    const std::vector<std::uint8_t> buf =
        codec::EncodeImageFile(v.pixels, path.extension().string());
    WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
  }
  WriteFileAtomic(dir / "scene.json", SceneToJson(scene).dump(1) + "\n");
}

}  // namespace sv
