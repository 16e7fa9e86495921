// Renderer and codec speed (issue 5 benchmark): draw time of a plan of ~2,000 triangles per source
// at 768x576 and 1920x1080 with 1, 2 and 5 sources for each composition, readback, and PNG/JPEG
// encoding through both libraries. Counters report medians (p50) per stage in ms; the GL backend
// follows SPARSEVIEW_GL / SPARSEVIEW_EGL_DEVICE (auto by default), and the context strings are
// printed in the benchmark context. Goal (issue 5): draw <= 5 ms median on llvmpipe, 2 cores;
// <= 1 ms on a GPU (bench/gpu_bench.sh).
//
// The plan is synthetic, built straight against the RenderPlan contract: each source is a 32x32
// grid of quads (2,048 triangles) over the novel view, mapped to its 1024x768 source image by a
// perspective homography (a plane seen from another camera), so the fill is a real projective
// warp with minification and magnification.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bench/opencv_peer.h"
#include "core/codec/codec.h"
#include "core/codec/opencv_encoders.h"
#include "core/render/renderer.h"
#include "core/render/scene_textures.h"

namespace sv::render {
namespace {

constexpr int kGrid = 32;  // 32 x 32 quads = 2,048 triangles per source.
constexpr int kSourceWidth = 1024, kSourceHeight = 768;

// Source images: the Merton photographs (1024x768) when $SPARSEVIEW_DATA (or the configured data
// directory) has them, cycled for more than three sources; otherwise a photo-like synthetic
// image (smooth shading, sharp edges, fine grain). Encode times depend on which.
std::string DataDir() {
  if (const char* env = std::getenv("SPARSEVIEW_DATA"); env && *env) return env;
#ifdef SV_DEFAULT_DATA_DIR
  return SV_DEFAULT_DATA_DIR;
#else
  return "";
#endif
}

cv::Mat LoadMerton(int index) {
  const std::string dir = DataDir();
  if (dir.empty()) return {};
  char name[32];
  std::snprintf(name, sizeof(name), "/merton_college/images/%03d.jpg", index % 3 + 1);
  cv::Mat img = cv::imread(dir + name, cv::IMREAD_COLOR);
  if (!img.empty() && (img.cols != kSourceWidth || img.rows != kSourceHeight)) {
    cv::resize(img, img, {kSourceWidth, kSourceHeight}, 0, 0, cv::INTER_AREA);
  }
  return img;
}

cv::Mat MakeSource(int seed) {
  if (cv::Mat photo = LoadMerton(seed); !photo.empty()) return photo;
  cv::Mat img(kSourceHeight, kSourceWidth, CV_8UC3);
  cv::RNG rng(static_cast<uint64_t>(seed) + 1);
  rng.fill(img, cv::RNG::UNIFORM, 0, 60);
  cv::GaussianBlur(img, img, {0, 0}, 1.5);
  for (int i = 0; i < 60; ++i) {
    const cv::Point a(rng.uniform(0, kSourceWidth), rng.uniform(0, kSourceHeight));
    const cv::Point b(rng.uniform(0, kSourceWidth), rng.uniform(0, kSourceHeight));
    cv::rectangle(img, a, b,
                  cv::Scalar(rng.uniform(0, 196), rng.uniform(0, 196), rng.uniform(0, 196)),
                  cv::FILLED);
  }
  cv::Mat grain(img.size(), CV_8UC3);
  rng.fill(grain, cv::RNG::UNIFORM, 0, 40);
  return img + grain;
}

// A homography from novel pixels to source pixels: the novel image seen on a plane tilted about
// the vertical axis, slightly different per source.
Eigen::Matrix3d SourceFromNovel(int width, int height, int source) {
  Eigen::Matrix3d scale = Eigen::Matrix3d::Identity();
  scale(0, 0) = static_cast<double>(kSourceWidth) / width;
  scale(1, 1) = static_cast<double>(kSourceHeight) / height;
  Eigen::Matrix3d tilt = Eigen::Matrix3d::Identity();
  tilt(2, 0) = (0.25 + 0.05 * source) / width;  // w from 1 to ~1.3 across the image.
  tilt(0, 2) = 4.0 * source;
  return scale * tilt;
}

RenderPlan MakePlan(int width, int height, int num_sources) {
  RenderPlan plan;
  plan.width = width;
  plan.height = height;
  for (int s = 0; s < num_sources; ++s) {
    SourcePlan sp;
    sp.view = s;
    const Eigen::Matrix3d h = SourceFromNovel(width, height, s);
    auto corner = [&](int i, int j) {
      return Eigen::Vector2d(-0.5 + width * static_cast<double>(i) / kGrid,
                             -0.5 + height * static_cast<double>(j) / kGrid);
    };
    for (int j = 0; j < kGrid; ++j) {
      for (int i = 0; i < kGrid; ++i) {
        const Eigen::Vector2d a = corner(i, j), b = corner(i + 1, j), c = corner(i + 1, j + 1),
                              d = corner(i, j + 1);
        for (const auto& tri :
             {std::array<Eigen::Vector2d, 3>{a, b, c}, std::array<Eigen::Vector2d, 3>{a, c, d}}) {
          PlanTriangle t;
          t.dst = tri;
          for (int k = 0; k < 3; ++k)
            t.src[k] = (h * tri[k].homogeneous()).hnormalized();
          t.src_from_dst = h;
          t.quality = 1.0f + 0.1f * static_cast<float>((i + j + s) % 5);
          sp.triangles.push_back(t);
        }
      }
    }
    plan.sources.push_back(std::move(sp));
  }
  return plan;
}

// One share group, worker context, renderer and 5 source textures for the whole process.
struct Fixture {
  std::shared_ptr<GlShareGroup> group;
  std::unique_ptr<GlContext> context;
  std::unique_ptr<Renderer> renderer;
  std::shared_ptr<const SceneTextures> textures;
  std::vector<cv::Mat> images;  // The textures' pixels, for the OpenCV peer.
  double upload_ms = 0.0;

  static Fixture& Get() {
    static Fixture f = [] {
      Fixture x;
      x.group = GlShareGroup::Create();
      x.context = x.group->CreateContext();
      x.renderer = std::make_unique<Renderer>(*x.context);
      std::vector<cv::Mat> sources;
      for (int s = 0; s < 5; ++s)
        sources.push_back(MakeSource(s));
      const auto t0 = std::chrono::steady_clock::now();
      x.textures = SceneTextures::Upload(x.group, sources);
      x.images = sources;
      x.upload_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const GlContextInfo& info = x.context->info();
      benchmark::AddCustomContext(
          "gl", std::string(GlBackendName(info.backend)) + " " + info.platform + " " + info.device);
      benchmark::AddCustomContext("gl_renderer", info.renderer + " | " + info.version);
      benchmark::AddCustomContext("sources",
                                  LoadMerton(0).empty() ? "synthetic 1024x768" : "Merton 1024x768");
      return x;
    }();
    return f;
  }
};

// CPU time of the whole process (llvmpipe's rasterizer threads included), so figures taken on a
// busy machine can be judged: on an idle one, wall time ~ cpu / threads for a software renderer.
double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Args: width, height, sources, composition, interactive (the request mode's settings: no MSAA,
// bilinear; else the defaults).
void BM_Render(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const int sources = static_cast<int>(state.range(2));
  RenderOptions options;
  options.composition = static_cast<Composition>(state.range(3));
  if (state.range(4) != 0) {
    options.msaa_samples = 1;
    options.filter = TextureFilter::kBilinear;
  }
  const RenderPlan plan = MakePlan(width, height, sources);
  f.renderer->Render(plan, *f.textures, options);  // Warm-up: allocations, shader variants.
  std::vector<double> vertices, draw, readback, total, cpu;
  RenderStats stats;
  for (auto _ : state) {
    const double cpu0 = ProcessCpuMs();
    const RenderResult r = f.renderer->Render(plan, *f.textures, options);
    cpu.push_back(ProcessCpuMs() - cpu0);
    vertices.push_back(r.timing.vertices_ms);
    draw.push_back(r.timing.draw_ms);
    readback.push_back(r.timing.readback_ms);
    total.push_back(r.timing.vertices_ms + r.timing.draw_ms + r.timing.readback_ms);
    stats = r.stats;
    state.SetIterationTime(total.back() / 1000.0);
  }
  state.SetLabel(std::string(CompositionName(options.composition)) + " " +
                 std::to_string(stats.triangles_drawn) + " tri " + TextureFilterName(stats.filter) +
                 " msaa" + std::to_string(stats.msaa_samples));
  state.counters["vertices_p50_ms"] = Median(vertices);
  state.counters["draw_p50_ms"] = Median(draw);
  state.counters["readback_p50_ms"] = Median(readback);
  state.counters["total_p50_ms"] = Median(total);
  state.counters["cpu_p50_ms"] = Median(cpu);
}

void RenderArgs(benchmark::internal::Benchmark* b) {
  for (const auto& [w, h] : {std::pair{768, 576}, std::pair{1920, 1080}}) {
    for (int sources : {1, 2, 5}) {
      for (Composition c :
           {Composition::kBestQuality, Composition::kBlend, Composition::kSourcePriority}) {
        if (sources == 1 && c != Composition::kBestQuality) continue;  // All the same for one.
        b->Args({w, h, sources, static_cast<long>(c), 0});
      }
      if (sources > 1) b->Args({w, h, sources, static_cast<long>(Composition::kBlend), 1});
    }
  }
}
BENCHMARK(BM_Render)
    ->Apply(RenderArgs)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

// GL draw (best composition, bilinear) against the OpenCV piecewise-affine peer
// (bench/opencv_peer.h, single-threaded as a user would call it) on the same plan and source
// images, alternating in one run: the ratio peer / GL per configuration; args width, height,
// sources, MSAA samples.
void BM_GlAgainstOpenCv(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const RenderPlan plan = MakePlan(width, height, static_cast<int>(state.range(2)));
  RenderOptions options;
  options.composition = Composition::kBestQuality;
  options.filter = TextureFilter::kBilinear;
  options.msaa_samples = static_cast<int>(state.range(3));
  f.renderer->Render(plan, *f.textures, options);
  std::vector<double> gl, cv_ms;
  for (auto _ : state) {
    const RenderResult r = f.renderer->Render(plan, *f.textures, options);
    gl.push_back(r.timing.vertices_ms + r.timing.draw_ms);
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat out(height, width, CV_8UC3, cv::Scalar::all(0));
    for (const SourcePlan& sp : plan.sources)
      bench::PiecewiseAffineWarp(sp, f.images[size_t(sp.view)], out);
    benchmark::DoNotOptimize(out.data);
    cv_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    state.SetIterationTime(gl.back() / 1000.0);
  }
  state.SetLabel("msaa" + std::to_string(options.msaa_samples) + " bilinear");
  state.counters["gl_draw_p50_ms"] = Median(gl);
  state.counters["opencv_p50_ms"] = Median(cv_ms);
  state.counters["opencv_over_gl"] = Median(cv_ms) / std::max(1e-9, Median(gl));
}
void PeerArgs(benchmark::internal::Benchmark* b) {
  for (const auto& [w, h] : {std::pair{768, 576}, std::pair{1920, 1080}})
    for (int sources : {1, 2})
      for (int samples : {1, 4})
        b->Args({w, h, sources, samples});
}
BENCHMARK(BM_GlAgainstOpenCv)
    ->Apply(PeerArgs)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

// Cost of the defaults: one source, args width, height, MSAA samples, texture filter.
void BM_RenderOptions(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  RenderOptions options;
  options.msaa_samples = static_cast<int>(state.range(2));
  options.filter = static_cast<TextureFilter>(state.range(3));
  const RenderPlan plan = MakePlan(width, height, 1);
  f.renderer->Render(plan, *f.textures, options);
  std::vector<double> draw, cpu;
  RenderStats stats;
  for (auto _ : state) {
    const double cpu0 = ProcessCpuMs();
    const RenderResult r = f.renderer->Render(plan, *f.textures, options);
    cpu.push_back(ProcessCpuMs() - cpu0);
    draw.push_back(r.timing.draw_ms);
    stats = r.stats;
    state.SetIterationTime(r.timing.draw_ms / 1000.0);
  }
  state.SetLabel(std::string(TextureFilterName(stats.filter)) + " msaa" +
                 std::to_string(stats.msaa_samples));
  state.counters["draw_p50_ms"] = Median(draw);
  state.counters["cpu_p50_ms"] = Median(cpu);
}
void OptionArgs(benchmark::internal::Benchmark* b) {
  for (const auto& [w, h] : {std::pair{768, 576}, std::pair{1920, 1080}}) {
    for (int samples : {1, 4}) {
      for (TextureFilter filter :
           {TextureFilter::kBilinear, TextureFilter::kTrilinear, TextureFilter::kAnisotropic}) {
        b->Args({w, h, samples, static_cast<long>(filter)});
      }
    }
  }
}
BENCHMARK(BM_RenderOptions)
    ->Apply(OptionArgs)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

// Args: width, height, format, library. Encodes a real render (2 sources).
void BM_Encode(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  RenderPlan plan = MakePlan(width, height, 2);
  // Leave a margin uncovered so the alpha / background path is exercised.
  for (SourcePlan& s : plan.sources) {
    s.triangles.erase(
        std::remove_if(s.triangles.begin(), s.triangles.end(),
                       [&](const PlanTriangle& t) { return t.dst[0].x() > 0.8 * width; }),
        s.triangles.end());
  }
  const cv::Mat image = f.renderer->Render(plan, *f.textures).bgra;
  codec::EncodeOptions options;
  options.format = static_cast<codec::ImageFormat>(state.range(2));
  options.library = static_cast<codec::CodecLibrary>(state.range(3));
  std::vector<double> ms;
  size_t bytes = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::uint8_t> out = codec::EncodeImage(image, options);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(std::string(codec::ImageFormatName(options.format)) + " " +
                 codec::CodecLibraryName(options.library));
  state.counters["encode_p50_ms"] = Median(ms);
  state.counters["kbytes"] = static_cast<double>(bytes) / 1024.0;
}

void EncodeArgs(benchmark::internal::Benchmark* b) {
  for (const auto& [w, h] : {std::pair{768, 576}, std::pair{1920, 1080}}) {
    for (codec::ImageFormat format : {codec::ImageFormat::kPng, codec::ImageFormat::kJpeg}) {
      for (codec::CodecLibrary library :
           {codec::CodecLibrary::kNative, codec::CodecLibrary::kOpenCv}) {
        b->Args({w, h, static_cast<long>(format), static_cast<long>(library)});
      }
    }
  }
}
BENCHMARK(BM_Encode)->Apply(EncodeArgs)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// Scene upload (5 sources of 1024x768 with mipmaps), once per scene load, and its GL memory.
void BM_SceneUpload(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  std::vector<cv::Mat> sources;
  for (int s = 0; s < 5; ++s)
    sources.push_back(MakeSource(s));
  std::vector<double> ms;
  size_t bytes = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto t = SceneTextures::Upload(f.group, sources);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    bytes = t->gl_bytes();
  }
  state.counters["upload_p50_ms"] = Median(ms);
  state.counters["gl_mbytes"] = static_cast<double>(bytes) / (1024.0 * 1024.0);
}
BENCHMARK(BM_SceneUpload)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
}  // namespace sv::render

// The GL context is created before the run so that its strings land in the report's context.
int main(int argc, char** argv) {
  sv::codec::RegisterOpenCvEncoders();  // BM_Encode compares the two libraries.
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  sv::render::Fixture::Get();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
