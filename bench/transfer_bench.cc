// Speed of the per-request transfer (issue 3 goal: 700 points over 2 source views <= 1 ms median
// on one core) and its scaling with points, seeds and source views. Scene-load work
// (ComputeSceneGeometry) is measured separately: it is done once per scene, not per request.
//
//   build/bin/sv_transfer_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/synth/camera.h"
#include "core/transfer/scene_geometry.h"
#include "core/transfer/transfer.h"

namespace {

struct Problem {
  sv::Scene scene;
  sv::SceneGeometry geometry;
  sv::SeedsDocument seeds;
};

// `points` random points in a 20 x 12 x 10 m box seen by `views` cameras on an arc; the novel
// camera between the first two; a fraction `seed_frac` of the points seeded; 0.5 px noise.
Problem MakeProblem(int points, int views, double seed_frac) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ux(-10, 10), uy(-6, 6), uz(0, 10);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<Eigen::Vector3d> X(points);
  for (auto& p : X)
    p = {ux(rng), uy(rng), uz(rng)};
  auto cam_at = [](double az) {
    const double r = 40.0;
    return sv::synth::LookAt({r * std::sin(az), -r * std::cos(az), 8.0}, {0, 0, 4}, {0, 0, 1},
                             900.0, 1024, 768);
  };
  Problem p;
  for (int v = 0; v < views; ++v) {
    const auto cam = cam_at(-0.4 + 0.8 * v / std::max(1, views - 1));
    sv::SceneView view;
    view.width = cam.width;
    view.height = cam.height;
    for (int i = 0; i < points; ++i) {
      const Eigen::Vector2d x = cam.Project(X[i]);
      view.points.push_back({i, x.x() + noise(rng), x.y() + noise(rng)});
    }
    p.scene.views.push_back(view);
  }
  p.geometry = sv::ComputeSceneGeometry(p.scene);
  const auto novel = cam_at(-0.4 + 0.4 / std::max(1, views - 1));
  p.seeds.width = novel.width;
  p.seeds.height = novel.height;
  const int ns = std::max(12, static_cast<int>(seed_frac * points));
  for (int i = 0; i < ns; ++i) {
    const int id = static_cast<int>((static_cast<long long>(i) * points) / ns);
    const Eigen::Vector2d x = novel.Project(X[id]);
    p.seeds.seeds.push_back({id, x.x() + noise(rng), x.y() + noise(rng)});
  }
  return p;
}

void BM_Transfer(benchmark::State& state, sv::TransferMethod method) {
  const int points = static_cast<int>(state.range(0));
  const int views = static_cast<int>(state.range(1));
  const double frac = state.range(2) / 100.0;
  const Problem p = MakeProblem(points, views, frac);
  sv::TransferOptions opt;
  opt.method = method;
  for (int v = 0; v < views; ++v)
    opt.sources.push_back(v);
  for (auto _ : state) {
    sv::TransferResult r = sv::Transfer(p.scene, p.geometry, p.seeds, opt);
    benchmark::DoNotOptimize(r.points.data());
    state.counters["iters"] = r.pairs.empty() ? 0 : r.pairs[0].iterations;
  }
  state.counters["points"] = points;
  state.counters["seeds"] = static_cast<double>(p.seeds.seeds.size());
}

void Args(benchmark::internal::Benchmark* b) {
  b->Args({700, 2, 10})
      ->Args({700, 2, 20})
      ->Args({700, 2, 50})
      ->Args({100, 2, 20})
      ->Args({2000, 2, 20})
      ->Args({5000, 2, 20})
      ->Args({700, 3, 20})
      ->Args({700, 4, 20});
  b->Unit(benchmark::kMillisecond)->ComputeStatistics("median", [](const std::vector<double>& v) {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s[s.size() / 2];
  });
}

BENCHMARK_CAPTURE(BM_Transfer, all_seeds, sv::TransferMethod::kAllSeeds)->Apply(Args);
BENCHMARK_CAPTURE(BM_Transfer, paper, sv::TransferMethod::kPaper)->Apply(Args);
BENCHMARK_CAPTURE(BM_Transfer, epipolar, sv::TransferMethod::kEpipolar)->Apply(Args);

void BM_SceneLoad(benchmark::State& state) {
  Problem p = MakeProblem(static_cast<int>(state.range(0)), 2, 0.2);
  for (auto _ : state) {
    sv::SceneGeometry g = sv::ComputeSceneGeometry(p.scene);
    benchmark::DoNotOptimize(g.pair_keys().data());
  }
}
BENCHMARK(BM_SceneLoad)->Arg(700)->Arg(5000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
