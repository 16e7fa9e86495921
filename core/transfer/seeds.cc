#include "core/transfer/seeds.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <sstream>
#include <unordered_set>

#include "core/util/error.h"

namespace sv {
namespace {

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& what) {
  throw InputError(source + ": " + field + ": " + what, field);
}

int ParseSize(const nlohmann::json& doc, const char* key, const std::string& source) {
  if (!doc.contains(key)) Fail(source, key, "missing (the novel image size in pixels is required)");
  const auto& v = doc[key];
  if (!v.is_number_integer() && !(v.is_number_float() && std::isfinite(v.get<double>()) &&
                                  v.get<double>() == std::floor(v.get<double>())))
    Fail(source, key, "must be an integer, got " + v.dump());
  const double d = v.get<double>();
  if (d < 1 || d > kMaxNovelImageSide)
    Fail(source, key,
         "must be in [1, " + std::to_string(kMaxNovelImageSide) + "], got " + v.dump());
  return static_cast<int>(d);
}

}  // namespace

SeedsDocument ParseSeedsDocument(const nlohmann::json& doc, const std::string& source) {
  if (!doc.is_object())
    Fail(source, "(document)", "must be a JSON object with width, height and seeds");
  SeedsDocument out;
  out.width = ParseSize(doc, "width", source);
  out.height = ParseSize(doc, "height", source);
  if (!doc.contains("seeds")) Fail(source, "seeds", "missing (an array of {\"id\", \"x\", \"y\"})");
  const auto& seeds = doc["seeds"];
  if (!seeds.is_array())
    Fail(source, "seeds", "must be an array, got " + std::string(seeds.type_name()));
  if (seeds.size() > kMaxSeeds)
    Fail(source, "seeds",
         "too many seeds (" + std::to_string(seeds.size()) + " > " + std::to_string(kMaxSeeds) +
             ")");
  const double mx = kSeedOutsideFactor * out.width, my = kSeedOutsideFactor * out.height;
  std::unordered_set<PointId> seen;
  out.seeds.reserve(seeds.size());
  for (size_t i = 0; i < seeds.size(); ++i) {
    const std::string f = "seeds[" + std::to_string(i) + "]";
    const auto& s = seeds[i];
    if (!s.is_object())
      Fail(source, f, "must be an object {\"id\", \"x\", \"y\"}, got " + s.dump());
    if (!s.contains("id")) Fail(source, f + ".id", "missing");
    if (!s["id"].is_number_integer())
      Fail(source, f + ".id", "must be an integer point id, got " + s["id"].dump());
    Seed seed;
    seed.id = s["id"].get<PointId>();
    for (const char* key : {"x", "y"}) {
      if (!s.contains(key)) Fail(source, f + "." + key, "missing");
      if (!s[key].is_number())
        Fail(source, f + "." + key, "must be a number, got " + s[key].dump());
      const double v = s[key].get<double>();
      if (!std::isfinite(v)) Fail(source, f + "." + key, "must be finite, got " + FormatValue(v));
      const double lim = key[0] == 'x' ? mx : my;
      const double size = key[0] == 'x' ? out.width : out.height;
      if (v < -0.5 - lim || v > size - 0.5 + lim)
        Fail(source, f + "." + key,
             FormatValue(v) + " is absurd for a " + std::to_string(out.width) + "x" +
                 std::to_string(out.height) + " image (accepted: [" + FormatValue(-0.5 - lim) +
                 ", " + FormatValue(size - 0.5 + lim) + "], pixel centres at integers)");
      (key[0] == 'x' ? seed.x : seed.y) = v;
    }
    if (!seen.insert(seed.id).second)
      Fail(source, f + ".id", "duplicate id " + std::to_string(seed.id));
    out.seeds.push_back(seed);
  }
  // An array of distinct view indices (non-empty for sources).
  const auto views = [&](const std::string& key, bool non_empty) {
    const auto& s = doc[key];
    if (!s.is_array() || (non_empty && s.empty()))
      Fail(source, key,
           std::string("must be ") + (non_empty ? "a non-empty" : "an") +
               " array of view indices, got " + s.dump());
    std::vector<int> v;
    std::set<int> uniq;
    for (size_t i = 0; i < s.size(); ++i) {
      const std::string f = key + "[" + std::to_string(i) + "]";
      if (!s[i].is_number_integer() || s[i].get<long long>() < 0 ||
          s[i].get<long long>() > 1'000'000)
        Fail(source, f, "must be a non-negative view index, got " + s[i].dump());
      const int idx = s[i].get<int>();
      if (!uniq.insert(idx).second) Fail(source, f, "duplicate view index " + std::to_string(idx));
      v.push_back(idx);
    }
    return v;
  };
  if (doc.contains("sources") && !doc["sources"].is_null()) out.sources = views("sources", true);
  if (doc.contains("withhold") && !doc["withhold"].is_null()) {
    out.withhold = views("withhold", false);
    for (size_t i = 0; i < out.withhold.size(); ++i)
      if (out.sources && std::count(out.sources->begin(), out.sources->end(), out.withhold[i]))
        Fail(source, "withhold[" + std::to_string(i) + "]",
             "view " + std::to_string(out.withhold[i]) +
                 " is also a source: a source cannot be withheld");
  }
  if (doc.contains("method") && !doc["method"].is_null()) {
    if (!doc["method"].is_string())
      Fail(source, "method", "must be a string, got " + doc["method"].dump());
    out.method = doc["method"].get<std::string>();
  }
  return out;
}

void ValidateSeedsAgainstScene(const SeedsDocument& doc, const Scene& scene,
                               const std::string& source,
                               const std::function<bool(PointId)>& is_point) {
  std::unordered_set<PointId> ids;
  if (!is_point)
    for (const auto& v : scene.views)
      for (const auto& p : v.points)
        ids.insert(p.id);
  std::vector<size_t> unknown;
  for (size_t i = 0; i < doc.seeds.size(); ++i)
    if (is_point ? !is_point(doc.seeds[i].id) : !ids.count(doc.seeds[i].id)) unknown.push_back(i);
  if (!unknown.empty()) {
    std::ostringstream m;
    m << source << ": " << unknown.size() << " seed id(s) are not points of the scene:";
    for (size_t k = 0; k < unknown.size() && k < 10; ++k)
      m << (k ? ", " : " ") << doc.seeds[unknown[k]].id << " (seeds[" << unknown[k] << "])";
    if (unknown.size() > 10) m << ", ...";
    m << "; ids must be scene point ids (the same id in every view)";
    throw GeometryError(m.str(), "seeds[" + std::to_string(unknown[0]) + "].id");
  }
  const auto check = [&](const std::vector<int>& views, const std::string& key) {
    for (size_t i = 0; i < views.size(); ++i)
      if (views[i] >= static_cast<int>(scene.views.size()))
        throw GeometryError(source + ": " + key + "[" + std::to_string(i) + "]: view " +
                                std::to_string(views[i]) +
                                " does not exist (the scene has views 0.." +
                                std::to_string(scene.views.size() - 1) + ")",
                            key + "[" + std::to_string(i) + "]");
  };
  if (doc.sources) check(*doc.sources, "sources");
  check(doc.withhold, "withhold");
}

nlohmann::json SeedsFromView(const Scene& scene, int view, std::vector<int> sources,
                             double fraction, std::uint64_t seed) {
  const int n = int(scene.views.size());
  if (view < 0 || view >= n)
    throw InputError("--view " + std::to_string(view) + ": the scene has views 0.." +
                     std::to_string(n - 1));
  if (!(fraction > 0.0 && fraction <= 1.0))
    throw InputError("--fraction " + std::to_string(fraction) + " is not in (0, 1]");
  if (sources.empty())
    for (int v = 0; v < n; ++v)
      if (v != view) sources.push_back(v);
  for (int s : sources)
    if (s < 0 || s >= n || s == view)
      throw InputError("--sources: " + std::to_string(s) +
                       " is not a view other than --view (views 0.." + std::to_string(n - 1) + ")");
  const SceneView& target = scene.views[size_t(view)];
  std::vector<ViewPoint> shared;
  for (const ViewPoint& p : target.points) {
    bool all = true;
    for (int s : sources)
      all = all && scene.views[size_t(s)].FindPoint(p.id).has_value();
    if (all) shared.push_back(p);
  }
  std::mt19937_64 rng(seed);
  std::shuffle(shared.begin(), shared.end(), rng);
  const size_t k = std::max<size_t>(1, size_t(std::lround(fraction * double(shared.size()))));
  if (shared.empty())
    throw InputError("view " + std::to_string(view) + " shares no point with every source " +
                     nlohmann::json(sources).dump());
  shared.resize(std::min(k, shared.size()));
  std::sort(shared.begin(), shared.end(),
            [](const ViewPoint& x, const ViewPoint& y) { return x.id < y.id; });
  nlohmann::json seeds = nlohmann::json::array();
  for (const ViewPoint& p : shared)
    seeds.push_back({{"id", p.id}, {"x", p.x}, {"y", p.y}});
  return {{"width", target.width},
          {"height", target.height},
          {"seeds", seeds},
          {"sources", sources},
          {"withhold", {view}}};
}

}  // namespace sv
