// Per-stage times of the whole request chain (issue 5 benchmark) on real plans: the house-like
// synthetic scene (5 source views) and Merton College I (3 views, when the data are present), at
// 768x576 and 1920x1080, with 1 to all source views drawn (the transfer always uses every view).
// Prints a Markdown table of medians (and p90 of the total) over --runs requests, plus memory per
// loaded scene (decoded pixels + precomputation on the CPU, textures with mipmaps in GL).
//
//   build/bin/sv_pipeline_bench [--data ../shared/data] [--runs 15] [--gl auto|egl|osmesa]
//
// The GL backend follows --gl / SPARSEVIEW_GL; the context's renderer string is printed, so a
// table always names the machine it came from. One process, one render thread (the server's
// workers each run this same chain).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/matching/guided_matching.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_dir_writer.h"
#include "core/scene/scene_io.h"
#include "core/synth/synth.h"
#include "core/transfer/seeds.h"
#include "core/vgg/vgg_import.h"

namespace {

using namespace sv;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double P90(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(0.9 * double(v.size())))];
}

struct BenchScene {
  std::string name;
  Scene scene;
  nlohmann::json seeds;
};

BenchScene HouseScene() {
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouseOccluded;
  o.path.num_views = 5;
  o.path.span_deg = 60.0;
  const synth::SynthScene s = synth::Synthesize(o);
  BenchScene b{"house-occluded (synthetic, 5 views)", synth::ToScene(s),
               synth::SeedsToJson(s.novel[0])};
  return b;
}

// Merton through the importer, written to a temporary scene directory and loaded like a user's;
// `densify`: as `sparseview import vgg --densify-views 0,2` (guided matches among the sources).
std::optional<BenchScene> MertonScene(const std::string& data, bool densify) {
  const std::filesystem::path dir = std::filesystem::path(data) / "merton_college";
  if (data.empty() || !std::filesystem::exists(dir)) return std::nullopt;
  const auto tmp =
      std::filesystem::temp_directory_path() / ("sv_pipeline_bench_" + std::to_string(::getpid()));
  std::filesystem::remove_all(tmp);
  vgg::ImportOptions import_options;
  import_options.keep_pixels = densify;
  vgg::ImportedScene imported = vgg::ReadVggDirectory(dir, import_options);
  if (densify) {
    matching::GuidedMatchingOptions options;
    options.views = {0, 2};
    matching::DensifyScene(&imported.scene, imported.unmatched_corners, options);
  }
  WriteSceneDirAtomic(imported.scene, imported.image_sources, tmp, {});
  BenchScene b{densify ? "Merton College I (3 views), densified among 0 and 2"
                       : "Merton College I (3 views)",
               LoadScene(tmp),
               {}};
  std::filesystem::remove_all(tmp);
  // View 1 as the novel view from a random half of the points it shares with views 0 and 2.
  b.seeds = SeedsFromView(b.scene, 1, {0, 2}, 0.5, 1);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sparseview per-stage request times (transfer, plan, draw, readback, encode)"};
  std::string data;
#ifdef SV_DEFAULT_DATA_DIR
  data = SV_DEFAULT_DATA_DIR;
#endif
  if (const char* env = std::getenv("SPARSEVIEW_DATA"); env && *env) data = env;
  int runs = 15;
  std::string gl = "auto";
  app.add_option("--data", data, "directory holding merton_college/ (skipped when absent)");
  app.add_option("--runs", runs, "requests per row (median, p90)")->check(CLI::Range(1, 10000));
  app.add_option("--gl", gl, "auto | egl | osmesa");
  CLI11_PARSE(app, argc, argv);
  try {
    render::GlContextOptions gl_options;
    gl_options.backend = render::ParseGlBackend(gl, "--gl");
    auto group = render::GlShareGroup::Create(gl_options);
    auto context = group->CreateContext();
    render::Renderer renderer(*context);
    std::printf("GL: %s, %s (%s); %u hardware threads\n\n", context->info().platform.c_str(),
                context->info().renderer.c_str(), context->info().version.c_str(),
                std::thread::hardware_concurrency());

    std::vector<BenchScene> scenes;
    std::fprintf(stderr, "pipeline_bench: generating the synthetic scene...\n");
    scenes.push_back(HouseScene());
    std::fprintf(stderr, "pipeline_bench: importing Merton from %s...\n", data.c_str());
    if (auto m = MertonScene(data, false)) {
      scenes.push_back(std::move(*m));
      scenes.push_back(std::move(*MertonScene(data, true)));
    } else {
      std::printf("(Merton skipped: no merton_college under --data '%s')\n\n", data.c_str());
    }

    std::printf(
        "| scene | size | mode | sources drawn | triangles drawn | transfer | plan | draw | "
        "readback | "
        "hole fill | PNG encode | JPEG encode | total (JPEG) p50 / p90 |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<std::string> memory_lines;
    for (const BenchScene& b : scenes) {
      const auto t0 = Clock::now();
      const ScenePrecomputation pre = PrecomputeScene(b.scene);
      const double pre_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      const auto textures = render::SceneTextures::Upload(group, b.scene);
      size_t cpu = 0;
      for (const auto& v : b.scene.views)
        cpu += v.pixels.total() * v.pixels.elemSize();
      char line[512];
      std::snprintf(
          line, sizeof line,
          "- %s: decoded images %.1f MB, GL textures %.1f MB (with mipmaps), "
          "precomputation %.1f ms at load (pair geometry %.1f, tessellations, order graphs, "
          "T-junctions and photo-consistency %.1f)",
          b.name.c_str(), double(cpu) / 1e6, double(textures->gl_bytes()) / 1e6, pre_ms,
          pre.geometry_ms, pre.mesh_ms);
      memory_lines.push_back(line);
      const NovelViewPlan full = PlanNovelView(b.scene, pre, b.seeds);
      const std::vector<int> used = full.transfer.views;
      for (const auto& [w, h] : std::vector<std::pair<int, int>>{{768, 576}, {1920, 1080}}) {
        for (size_t n = 1; n <= used.size(); ++n)
          for (const bool interactive : {false, true}) {
            NovelViewOptions nv;
            nv.width = w;
            nv.height = h;
            nv.draw_sources.assign(used.begin(), used.begin() + long(n));
            std::map<std::string, std::vector<double>> st;
            std::vector<double> total;
            int drawn = 0;
            for (int r = 0; r < runs + 1; ++r) {
              const NovelViewPlan plan = PlanNovelView(b.scene, pre, b.seeds, nv);
              NovelViewOutputOptions out;
              out.encode.format = codec::ImageFormat::kJpeg;
              if (interactive) {
                UseInteractiveSettings(&out);
                out.encode.jpeg_quality = kInteractiveJpegQuality;
              }
              RenderedNovelView img = RenderNovelView(renderer, *textures, plan, out);
              const auto e0 = Clock::now();
              codec::EncodeOptions png;
              (void)codec::EncodeImage(img.bgra, png);
              const double png_ms =
                  std::chrono::duration<double, std::milli>(Clock::now() - e0).count();
              if (r == 0) continue;  // warm-up
              double sum = 0;
              for (const auto& [k, v] : plan.timing_ms)
                st[k].push_back(v), sum += v;
              for (const auto& [k, v] : img.timing_ms)
                st[k].push_back(v), sum += v;
              st["png"].push_back(png_ms);
              total.push_back(sum);
              drawn = plan.plan.counts.drawn;
            }
            std::printf(
                "| %s | %dx%d | %s | %zu | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | "
                "%.1f / %.1f |\n",
                b.name.c_str(), w, h, interactive ? "interactive" : "still", n, drawn,
                Median(st["transfer"]), Median(st["plan"]), Median(st["draw"]),
                Median(st["readback"]), Median(st["fill"]), Median(st["png"]), Median(st["encode"]),
                Median(total), P90(total));
            std::fflush(stdout);
          }
      }
    }
    std::printf(
        "\nMedians in ms over %d requests per row (one warm-up dropped). Memory per loaded "
        "scene:\n",
        runs);
    for (const auto& l : memory_lines)
      std::printf("%s\n", l.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pipeline_bench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
