// `sparseview movie SCENE_DIR --path PATH.json --out fly.mp4 [--size WxH] [--fps N] [--crf 20]
//  [--gl auto|egl|osmesa] [--report REPORT.json]`: a fly-by along a camera path (core/views/
// camera_path.h: keyframes of view specifications at times in seconds), every frame rendered by the
// pipeline and encoded as H.264 in MP4 (faststart, plays in browsers), with a progress bar on
// stderr. The movie is written completely or not at all.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "core/movie/movie.h"
#include "core/movie/mp4.h"
#include "core/render/gl_context.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"
#include "core/util/timing.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct MovieArgs {
  std::string scene_dir;
  std::string path;
  std::string out;
  std::string report;
  std::string size;
  double fps = 0.0;
  int crf = -1;
  std::string gl = "auto";
  double max_megapixels = movie::kDefaultMaxMegapixels;
};

// "[#########.........]  45/120 frames  3.2 s left" on one line of a terminal, or a line per 10%
// when stderr is not a terminal (logs).
class ProgressBar {
 public:
  explicit ProgressBar(int total) : total_(total), tty_(::isatty(2)), t0_(SteadyClock::now()) {}
  void Update(int done) {
    const double elapsed = MsBetween(t0_, SteadyClock::now()) / 1000.0;
    const double left = done > 0 ? elapsed * (total_ - done) / done : 0.0;
    if (tty_) {
      constexpr int kWidth = 30;
      const int fill = total_ ? kWidth * done / total_ : kWidth;
      std::fprintf(stderr, "\r[%s%s] %*d/%d frames  %.1f s left ",
                   std::string(size_t(fill), '#').c_str(),
                   std::string(size_t(kWidth - fill), '.').c_str(),
                   int(std::to_string(total_).size()), done, total_, left);
      if (done == total_) std::fprintf(stderr, "\n");
    } else if (done == total_ || done * 10 / total_ != (done - 1) * 10 / total_) {
      std::fprintf(stderr, "movie: %d/%d frames (%.1f s)\n", done, total_, elapsed);
    }
    std::fflush(stderr);
  }

 private:
  int total_;
  bool tty_;
  SteadyClock::time_point t0_;
};

void RunMovie(const MovieArgs& a) {
  const auto t0 = SteadyClock::now();
  nlohmann::json doc;
  try {
    doc = ParseJsonText(ReadFile(a.path));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(a.path + ": not valid JSON: " + e.what());
  }
  // The command line wins over the file.
  if (!a.size.empty()) {
    int w = 0, h = 0;
    ParseSizeOption(a.size, &w, &h);
    if (doc.is_object()) doc["width"] = w, doc["height"] = h;
  }
  if (a.fps > 0 && doc.is_object()) doc["fps"] = a.fps;
  if (a.crf >= 0 && doc.is_object()) doc["crf"] = a.crf;
  if (!(a.max_megapixels > 0)) throw InputError("--max-megapixels must be positive");
  render::GlContextOptions gl;
  gl.backend = render::ParseGlBackend(a.gl, "--gl");
  LoadSceneOptions lo;
  lo.decode_images = false;
  const Scene meta = LoadScene(a.scene_dir, lo);
  const movie::MovieRequest request = movie::ParseMovieRequest(doc, a.path, int(meta.views.size()));
  const auto [W, H] = views::PathSize(meta, request.path);
  const movie::MovieLimits limits{a.max_megapixels, movie::kDefaultMaxFrames};
  movie::CheckMovieLimits(request, W, H, limits);  // Before anything slow.

  const Scene scene = LoadScene(a.scene_dir);
  const ScenePrecomputation pre = PrecomputeScene(scene, PrecomputeOptions::OnDemand());
  std::shared_ptr<render::GlShareGroup> group;
  try {
    group = render::GlShareGroup::Create(gl);
  } catch (const render::GlUnavailableError& e) {
    throw InputError(std::string("--gl ") + a.gl + ": no OpenGL context: " + e.what());
  }
  const auto textures = render::SceneTextures::OnFirstUse(group, scene);  // The views it draws.
  auto context = group->CreateContext();
  render::Renderer renderer(*context);
  const views::CalibrationCache calibrations;
  ProgressBar bar(views::FrameCount(request.path));
  const movie::MovieResult r =
      movie::RenderMovie(scene, pre, calibrations, renderer, *textures, request, limits, a.out,
                         [&](int done, int) { bar.Update(done); });
  const movie::VideoInfo info = movie::ProbeVideo(a.out);
  if (!a.report.empty()) {
    nlohmann::json timing = nlohmann::json::object();
    for (const auto& [k, v] : r.timing_ms)
      timing[k] = v;
    WriteFileAtomic(a.report, nlohmann::json{{"frames", r.frames},
                                             {"width", r.width},
                                             {"height", r.height},
                                             {"fps", r.fps},
                                             {"sources", r.sources},
                                             {"bytes", r.bytes},
                                             {"codec", info.codec},
                                             {"profile", info.profile},
                                             {"faststart", info.faststart},
                                             {"duration_s", info.duration_s},
                                             {"warnings", r.warnings},
                                             {"timing_ms", timing}}
                                      .dump(2) +
                                  "\n");
  }
  std::printf(
      "movie: %d frames of %dx%d at %g fps (%.2f s) from views %s, %s %s, %.1f MB, faststart "
      "%s; %.1f s (%.0f ms per frame); wrote %s\n",
      r.frames, r.width, r.height, r.fps, info.duration_s, nlohmann::json(r.sources).dump().c_str(),
      info.codec.c_str(), info.profile.c_str(), double(r.bytes) / 1e6,
      info.faststart ? "yes" : "no", MsBetween(t0, SteadyClock::now()) / 1000.0,
      r.frames ? r.timing_ms.back().second / r.frames : 0.0, a.out.c_str());
  for (const std::string& w : r.warnings)
    std::fprintf(stderr, "sparseview: warning: %s\n", w.c_str());
}

}  // namespace

void AddMovieCommand(CLI::App& app) {
  auto args = std::make_shared<MovieArgs>();
  CLI::App* cmd = app.add_subcommand(
      "movie", "render a fly-by along a camera path of view specifications into an MP4 (H.264)");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--path", args->path,
                  "camera path {\"width\", \"height\", \"fps\", \"keyframes\": [{\"time\": s, "
                  "\"view\": {...}}]} (proto/movie_request.schema.json)")
      ->required();
  cmd->add_option("--out", args->out, "the movie to write (.mp4)")->required();
  cmd->add_option("--report", args->report, "write a JSON report (frames, sources, timing)");
  cmd->add_option("--size", args->size, "WIDTHxHEIGHT, even (default: the path's)");
  cmd->add_option("--fps", args->fps, "frames per second (default: the path's, else 24)");
  cmd->add_option("--crf", args->crf, "x264 quality 0..51, lower is better (default 20)");
  cmd->add_option("--max-megapixels", args->max_megapixels,
                  "refuse movies above frames x width x height / 1e6")
      ->capture_default_str();
  cmd->add_option("--gl", args->gl, "GL backend: auto (EGL, then OSMesa), egl or osmesa")
      ->capture_default_str();
  cmd->callback([args] { RunMovie(*args); });
}

}  // namespace sv::cli
