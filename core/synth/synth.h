// Synthetic scenes with exact ground truth, the data every numerical and rendering test of
// sparseview is checked against: a piecewise-planar world (world.h), source cameras on a path
// (cameras.h), for every view the exact-visibility render (raster.h), the visible points (ids =
// world point ids, optionally with seeded pixel noise) and the visible polygon edges
// (visibility.h), and the same for novel cameras: the ground-truth image and the seed points the
// transfer needs to specify the view (paper section 6: "seed points ... picked from a real view").
//
// On disk (WriteSynthScene): a scene directory (scene format v1, proto/scene.md: scene.json and
// images/NNN.png) plus groundtruth.json beside it, which the scene loader ignores, and novel/:
// NNN.png (ground-truth image), NNN.seeds.json (the transfer contract's seeds document,
// {"width", "height", "seeds": [{"id", "x", "y"}]}) and NNN.facets.png (16-bit facet index + 1 at
// each pixel centre, 0 = background: a mask of where a correct rendering has content).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene/scene.h"
#include "core/synth/camera.h"
#include "core/synth/cameras.h"
#include "core/synth/raster.h"
#include "core/synth/visibility.h"
#include "core/synth/world.h"

namespace sv::synth {

inline constexpr const char* kGroundTruthFile = "groundtruth.json";
inline constexpr const char* kGroundTruthFormat = "sparseview-synth-groundtruth";
inline constexpr int kGroundTruthVersion = 1;

struct ViewOptions {
  RenderOptions render;
  VisibilityOptions visibility;
  double noise_sigma_px = 0.0;  // Gaussian noise on exported point positions, per axis.
  std::uint64_t seed = 1;       // Noise seed; a view's noise also depends on its name.
};

// A camera with everything that is true about it.
struct GroundTruthView {
  std::string name;  // "view_000", or the novel camera's name ("between_0_1", ...).
  PinholeCamera camera;
  RenderResult render;
  std::vector<ViewPoint> points;        // Visible points as exported (with noise), ids ascending.
  std::vector<ViewPoint> points_exact;  // The same points, exact projections.
  std::vector<ViewEdge> edges;          // Visible polygon edges (a < b).
};

// Renders `camera` and collects its visible points (noise keyed by `name`) and edges.
GroundTruthView MakeGroundTruthView(const World& world, const PinholeCamera& camera,
                                    const std::string& name, const ViewOptions& options);
// The same without rendering (render left empty): points and edges only, for fast tests.
GroundTruthView MakeGroundTruthViewNoRender(const World& world, const PinholeCamera& camera,
                                            const std::string& name, const ViewOptions& options);

struct SynthOptions {
  Preset preset = Preset::kHouse;
  ArcPath path;                        // Source cameras (num_views, size, focal, arc).
  std::vector<PinholeCamera> cameras;  // When not empty: the source cameras, instead of `path`.
  ViewOptions view;
  bool default_novel_views = true;  // Add DefaultNovelCameras(source cameras).
  std::vector<NamedCamera> novel;   // Further novel cameras.
  bool render = true;               // false: points and edges only (no images; not writable).
  // ToScene (and so WriteSynthScene) adds T-junction marks (tjunctions.h), as an operator would.
  bool mark_tjunctions = false;
  // Points added on the facets (AddSurfacePoints, seeded by view.seed): 0 to 1,000,000.
  int surface_points = 0;
};

struct SynthScene {
  World world;
  SynthOptions options;
  std::vector<GroundTruthView> views;  // Source views, in order.
  std::vector<GroundTruthView> novel;  // Novel views: default ones first, then options.novel.
};

// Validates `options` (InputError naming the field: at least two views, sizes 16..8192, focal > 0,
// finite noise in [0, 100] px, supersample 1..8) and generates the scene.
SynthScene Synthesize(const SynthOptions& options);
// The same with a custom world (options.preset ignored).
SynthScene Synthesize(const World& world, const SynthOptions& options);

// The source views as an in-memory scene (pixels filled; images named images/NNN.png).
Scene ToScene(const SynthScene& synth);
// Image path of source view i inside the scene directory, and of novel view i.
std::string ViewImagePath(size_t i);
std::string NovelImagePath(size_t i);
std::string NovelSeedsPath(size_t i);
std::string NovelFacetsPath(size_t i);

// {"K": 3x3, "R": 3x3, "t": [3], "P": 3x4, "center": [3], "width", "height"} (rows of arrays).
nlohmann::json CameraToJson(const PinholeCamera& camera);
// Reads K, R, t, width, height (P and center are redundant and checked against them when
// present); InputError naming `where` and the field otherwise.
PinholeCamera CameraFromJson(const nlohmann::json& j, const std::string& where);
// The transfer contract's seeds document of a (novel) view: its exported points.
nlohmann::json SeedsToJson(const GroundTruthView& view);
nlohmann::json GroundTruthToJson(const SynthScene& synth);

// Writes the scene (WriteScene), groundtruth.json and novel/ into `dir`.
void WriteSynthScene(const SynthScene& synth, const std::filesystem::path& dir);

// groundtruth.json read back (for tools and tests that work from disk).
struct GroundTruthFile {
  std::string preset;
  std::uint64_t seed = 0;
  double noise_sigma_px = 0.0;
  std::map<PointId, Eigen::Vector3d> points;
  struct View {
    std::string name;
    std::string image;
    PinholeCamera camera;
    std::vector<ViewPoint> points_exact;
  };
  std::vector<View> views;
  struct Novel {
    std::string name;
    std::string image;
    std::string seeds_file;
    PinholeCamera camera;
    std::vector<ViewPoint> seeds;        // As in the seeds document (with noise).
    std::vector<ViewPoint> seeds_exact;  // Noise-free.
  };
  std::vector<Novel> novel;
};
// Throws InputError naming the file and field on anything malformed.
GroundTruthFile LoadGroundTruth(const std::filesystem::path& file);

}  // namespace sv::synth
