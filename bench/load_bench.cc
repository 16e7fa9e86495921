// Scene load precomputation (issues 12, 16): what `sparseview serve` computes before a scene of up
// to 6 views is published (PrecomputeWhole): pair geometry, every view's mesh with all views and
// with each other view (PrecomputePairMeshes: tessellation, T-junctions, photo-consistency, planar
// groups aligned on their pixels, points placed by helper views and decals); and what a request
// from a set of three or four views then pays once, on first use (their meshes). Synthetic
// house-occluded scenes with their rendered images, 0.5 px noise. Args: views, and 1 with helper
// views (as shipped) or 0 without (PrecomputeOptions::helper_views), to state what they cost.
//
//   build/bin/sv_load_bench
#include <benchmark/benchmark.h>

#include <map>

#include "core/pipeline/novel_view.h"
#include "core/synth/synth.h"

namespace sv {
namespace {

const Scene& HouseScene(int views) {
  static std::map<int, Scene> scenes;
  auto it = scenes.find(views);
  if (it == scenes.end()) {
    synth::SynthOptions o;
    o.preset = synth::Preset::kHouseOccluded;
    o.path.num_views = views;
    o.view.noise_sigma_px = 0.5;
    it = scenes.emplace(views, synth::ToScene(synth::Synthesize(o))).first;
  }
  return it->second;
}

PrecomputeOptions Options(const benchmark::State& state) {
  PrecomputeOptions options;
  options.helper_views = state.range(1) != 0;
  return options;
}

// The server's load of a whole scene.
void BM_WholeSceneLoad(benchmark::State& state) {
  const Scene& scene = HouseScene(int(state.range(0)));
  size_t meshes = 0;
  for (auto _ : state) {
    const ScenePrecomputation pre = PrecomputeScene(scene, Options(state));
    PrecomputePairMeshes(scene, pre);
    meshes = pre.meshes->size();
  }
  state.counters["meshes"] = double(meshes);
}
BENCHMARK(BM_WholeSceneLoad)
    ->ArgsProduct({{3, 5, 6}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The first request from views {0, 1, 2} (Arg 2 = 3) or {0, 1, 2, 3} (4) after that load: its
// meshes.
void BM_FirstRequestMeshes(benchmark::State& state) {
  const Scene& scene = HouseScene(int(state.range(0)));
  std::vector<int> views(size_t(state.range(2)));
  for (size_t v = 0; v < views.size(); ++v)
    views[v] = int(v);
  for (auto _ : state) {
    state.PauseTiming();
    const ScenePrecomputation pre = PrecomputeScene(scene, Options(state));
    state.ResumeTiming();
    for (const int v : views)
      benchmark::DoNotOptimize(pre.meshes->Get(scene, pre.geometry, v, views));
  }
}
BENCHMARK(BM_FirstRequestMeshes)
    ->Args({6, 1, 3})
    ->Args({6, 1, 4})
    ->Args({6, 0, 4})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

}  // namespace
}  // namespace sv

BENCHMARK_MAIN();
