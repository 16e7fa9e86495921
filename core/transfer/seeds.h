// The seeds document that specifies a novel view (paper section 6: "To specify the novel view, we
// need some seed points"): {"width": W, "height": H, "seeds": [{"id", "x", "y"}, ...]} in
// novel-view pixels (pixel convention of core/scene/scene.h), optionally "sources": [view indices],
// "method": "all-seeds" | "paper" | "epipolar" and "withhold": [view indices] (views that take no
// part: the scene view these seeds reproduce, whose own points would otherwise help place the
// sources' points; `sparseview seeds --view` and `eval` write it).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace sv {

inline constexpr int kMaxNovelImageSide = 65536;
// A seed may lie outside the novel image (the paper extrapolates seed points), but not by more than
// this many image sizes: farther is taken for a unit or sign mistake.
inline constexpr double kSeedOutsideFactor = 1.0;
inline constexpr size_t kMaxSeeds = 1'000'000;

struct Seed {
  PointId id = 0;
  double x = 0.0;
  double y = 0.0;
};

struct SeedsDocument {
  int width = 0;
  int height = 0;
  std::vector<Seed> seeds;                  // as given (document order)
  std::optional<std::vector<int>> sources;  // view indices, when given
  std::optional<std::string> method;
  std::vector<int> withhold;  // view indices, none of them a source
};

// Parses and validates the document's form (InputError with the field, e.g. "seeds[3].x"):
// object; width/height integers in [1, 65536]; seeds an array of objects with an integer id and
// finite numeric x, y within kSeedOutsideFactor image sizes of the image; no duplicate ids;
// sources (when present) a non-empty array of distinct non-negative integers; method a string;
// withhold (when present) an array of distinct non-negative integers none of which is a source.
// `source` names the document in messages ("seeds.json", "request body").
SeedsDocument ParseSeedsDocument(const nlohmann::json& doc, const std::string& source);

// Checks the document against the scene (GeometryError, field included): every seed id is a point
// of the scene; every source and withheld index names a view. Unknown ids are listed (up to 10) in the message.
// `is_point` (optional) answers "is this id a scene point" faster than scanning the scene.
void ValidateSeedsAgainstScene(const SeedsDocument& doc, const Scene& scene,
                               const std::string& source,
                               const std::function<bool(PointId)>& is_point = {});

// The seeds document that makes source view `view` the novel view, rendered from `sources`
// (empty: every other view): its points that every source sees, a random `fraction` of them
// (selected with `seed`), ascending id, with "sources" set and `view` withheld. InputError (naming --view, --sources,
// --fraction) for a view or source that is not a view, view among the sources, a fraction outside
// (0, 1], or no shared point.
nlohmann::json SeedsFromView(const Scene& scene, int view, std::vector<int> sources,
                             double fraction, std::uint64_t seed);

}  // namespace sv
