// `sparseview synth --out DIR [...]`: writes a synthetic piecewise-planar scene with exact ground
// truth (core/synth/synth.h): a scene directory plus groundtruth.json and novel/, or with --vgg
// the same views in the Oxford VGG multi-view layout (core/synth/vgg_fixture.h).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <string>

#include "core/synth/synth.h"
#include "core/synth/vgg_fixture.h"
#include "core/util/error.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct SynthArgs {
  std::string out;
  std::string preset = "house";
  int views = 3;
  double noise = 0.0;
  std::uint64_t seed = 1;
  std::string size = "768x576";
  double focal = synth::kDefaultFocalPx;
  bool vgg = false;
  bool tjunctions = false;
  int surface_points = 0;
};

void RunSynth(const SynthArgs& a) {
  synth::SynthOptions o;
  o.preset = synth::ParsePreset(a.preset);
  o.path.num_views = a.views;
  ParseSizeOption(a.size, &o.path.width, &o.path.height);
  o.path.focal_px = a.focal;
  o.view.noise_sigma_px = a.noise;
  o.view.seed = a.seed;
  o.mark_tjunctions = a.tjunctions;
  o.surface_points = a.surface_points;
  if (a.tjunctions && a.vgg)
    throw InputError(
        "--tjunctions: the VGG layout has no place for T-junction marks; use one of "
        "--tjunctions or --vgg",
        "tjunctions");
  const std::filesystem::path out(a.out);
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw InputError("--out: " + out.string() + " exists and is not a directory", "out");
  const synth::SynthScene s = synth::Synthesize(o);

  std::printf(
      "synthetic scene \"%s\" (seed %llu, noise %g px): %zu world points, %zu edges, "
      "%zu facets\n",
      s.world.name.c_str(), static_cast<unsigned long long>(a.seed), a.noise, s.world.points.size(),
      s.world.edges.size(), s.world.facets.size());
  std::printf("  %zu views %dx%d, focal %g px\n", s.views.size(), o.path.width, o.path.height,
              a.focal);
  std::set<PointId> in_all;
  for (size_t i = 0; i < s.views.size(); ++i) {
    const synth::GroundTruthView& v = s.views[i];
    std::printf("    view %zu: %zu points, %zu edges\n", i, v.points.size(), v.edges.size());
    std::set<PointId> ids;
    for (const ViewPoint& p : v.points)
      ids.insert(p.id);
    if (i == 0) {
      in_all = ids;
    } else {
      std::set<PointId> keep;
      for (PointId id : in_all)
        if (ids.count(id)) keep.insert(id);
      in_all = keep;
    }
  }
  std::printf("  %zu points seen in every view\n", in_all.size());

  if (a.vgg) {
    const synth::VggFixture fx = synth::WriteVggFixture(s, out);
    std::printf(
        "wrote the VGG multi-view layout to %s: images/%s..%s.png, 2D/ (corners, lines, "
        "P, nview-corners with %zu rows, nview-lines), 3D/ (p3d, l3d); %zu line segments\n",
        out.string().c_str(), fx.stems.front().c_str(), fx.stems.back().c_str(),
        fx.row_point_id.size(), fx.lines);
    return;
  }
  synth::WriteSynthScene(s, out);
  if (a.tjunctions) {
    Scene marked = synth::ToScene(s);
    std::printf("  T-junctions marked per view:");
    for (size_t i = 0; i < marked.views.size(); ++i)
      std::printf(" %zu", marked.views[i].points.size() - s.views[i].points.size());
    std::printf("\n");
  }
  std::printf("  %zu novel views with ground truth:", s.novel.size());
  for (const synth::GroundTruthView& v : s.novel)
    std::printf(" %s (%zu seeds)", v.name.c_str(), v.points.size());
  std::printf(
      "\nwrote %s: scene.json, images/, %s, novel/ (NNN.png, NNN.seeds.json, "
      "NNN.facets.png)\n",
      out.string().c_str(), synth::kGroundTruthFile);
}

}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Write a synthetic piecewise-planar scene with exact ground truth (cameras, 3-D "
      "points, novel views)");
  cmd->add_option("--out", args->out, "Output directory (created if needed)")->required();
  cmd->add_option("--preset", args->preset,
                  "Scene: house, house-occluded, planar, or rotation (house-occluded seen by a "
                  "camera that only turns)")
      ->capture_default_str();
  cmd->add_option("--views", args->views, "Number of source views (2 to 256) on an arc")
      ->capture_default_str();
  cmd->add_option("--noise", args->noise, "Gaussian noise sigma (px) on the exported points")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the point noise")->capture_default_str();
  cmd->add_option("--size", args->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--focal", args->focal, "Focal length in pixels")->capture_default_str();
  cmd->add_flag("--tjunctions", args->tjunctions,
                "Mark T-junctions where an edge disappears behind another (as the paper's operator "
                "does), so that renders do not stretch occluders over the surface behind them");
  cmd->add_option("--surface-points", args->surface_points,
                  "Add this many points on the facets (uniform by area, seeded by --seed): "
                  "scenes with many points, e.g. for load benchmarks")
      ->capture_default_str();
  cmd->add_flag("--vgg", args->vgg,
                "Write the Oxford VGG multi-view layout (images/, 2D/, 3D/) instead of a scene");
  cmd->callback([args] { RunSynth(*args); });
}

}  // namespace sv::cli
