#include "core/movie/movie.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/movie/mp4.h"

namespace sv::movie {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::array<std::uint8_t, 3> ParseBackground(const nlohmann::json& v, const std::string& source) {
  const std::string bad = (source.empty() ? "" : source + ": ") +
                          "background: must be \"#rrggbb\" or [r, g, b] with 0..255 each, got " +
                          v.dump().substr(0, 60);
  std::array<std::uint8_t, 3> rgb{};
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s.size() != 7 || s[0] != '#' ||
        s.find_first_not_of("0123456789abcdefABCDEF", 1) != std::string::npos)
      throw InputError(bad, "background");
    for (int c = 0; c < 3; ++c)
      rgb[size_t(c)] = std::uint8_t(std::stoi(s.substr(1 + 2 * c, 2), nullptr, 16));
    return rgb;
  }
  if (!v.is_array() || v.size() != 3) throw InputError(bad, "background");
  for (size_t c = 0; c < 3; ++c) {
    if (!v[c].is_number_integer() || v[c].get<long long>() < 0 || v[c].get<long long>() > 255)
      throw InputError(bad, "background");
    rgb[c] = std::uint8_t(v[c].get<int>());
  }
  return rgb;
}

// Straight-alpha BGRA over the background colour.
cv::Mat Composite(const cv::Mat& bgra, const std::array<std::uint8_t, 3>& rgb) {
  cv::Mat out(bgra.size(), CV_8UC3);
  for (int y = 0; y < bgra.rows; ++y) {
    const cv::Vec4b* s = bgra.ptr<cv::Vec4b>(y);
    cv::Vec3b* d = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgra.cols; ++x) {
      const int a = s[x][3];
      for (int c = 0; c < 3; ++c)
        d[x][c] = std::uint8_t((s[x][c] * a + rgb[size_t(2 - c)] * (255 - a) + 127) / 255);
    }
  }
  return out;
}

}  // namespace

MovieRequest ParseMovieRequest(const nlohmann::json& doc, const std::string& source,
                               int num_views) {
  MovieRequest r;
  r.path = views::ParseCameraPath(doc, source, num_views, {"crf", "background"});
  if (auto it = doc.find("crf"); it != doc.end() && !it->is_null()) {
    if (!it->is_number_integer() || it->get<long long>() < 0 || it->get<long long>() > 51)
      throw InputError(
          (source.empty() ? "" : source + ": ") +
              "crf: must be an integer in 0..51 (x264 quality; lower is better), got " +
              it->dump().substr(0, 60),
          "crf");
    r.crf = it->get<int>();
  }
  if (auto it = doc.find("background"); it != doc.end() && !it->is_null())
    r.background = ParseBackground(*it, source);
  return r;
}

void CheckMovieLimits(const MovieRequest& request, int width, int height,
                      const MovieLimits& limits) {
  const int frames = views::FrameCount(request.path);
  const double mpx = double(frames) * width * height / 1e6;
  const auto figures = std::to_string(frames) + " frames of " + std::to_string(width) + "x" +
                       std::to_string(height) + " (" + std::to_string(int(std::lround(mpx))) +
                       " megapixels)";
  if (frames > limits.max_frames)
    throw MovieTooLarge("movie too large: " + figures + "; at most " +
                            std::to_string(limits.max_frames) +
                            " frames (shorten the path or lower fps)",
                        "keyframes");
  if (mpx > limits.max_megapixels)
    throw MovieTooLarge("movie too large: " + figures + "; at most " +
                            std::to_string(int(limits.max_megapixels)) +
                            " megapixels in all (lower the size, the fps or the duration)",
                        "keyframes");
  if (width % 2 || height % 2)
    throw InputError("movie size " + std::to_string(width) + "x" + std::to_string(height) +
                         ": width and height must be even (H.264 4:2:0 chroma)",
                     width % 2 ? "width" : "height");
}

MovieResult RenderMovie(const Scene& scene, const ScenePrecomputation& pre,
                        const views::CalibrationCache& calibrations, render::Renderer& renderer,
                        const render::SceneTextures& textures, const MovieRequest& request,
                        const MovieLimits& limits, const std::filesystem::path& out,
                        const MovieProgress& progress) {
  const auto t0 = Clock::now();
  const views::ViewContext ctx{scene, pre.geometry, calibrations};
  const auto [W, H] = views::PathSize(scene, request.path);
  CheckMovieLimits(request, W, H, limits);
  MovieResult result;
  result.width = W;
  result.height = H;
  result.fps = request.path.fps;
  result.sources = views::PathSources(ctx, request.path);
  const int n = views::FrameCount(request.path);
  // Written beside the target and renamed at the end: a failed movie leaves no file behind and
  // never replaces an existing one with a partial one.
  const std::filesystem::path tmp = out.parent_path() / (".partial-" + std::to_string(::getpid()) +
                                                         "-" + out.filename().string());
  double seeds_ms = 0, plan_ms = 0, draw_ms = 0, encode_ms = 0;
  std::set<std::string> warnings;
  {
    Mp4Options mo;
    mo.fps = request.path.fps;
    mo.crf = request.crf;
    Mp4Writer writer(tmp, W, H, mo);
    NovelViewOutputOptions output;
    output.encode_image = false;
    for (int k = 0; k < n; ++k) {
      const auto a = Clock::now();
      const views::ViewSeeds seeds = views::SeedsForFrame(ctx, request.path, k, result.sources);
      const auto b = Clock::now();
      const NovelViewPlan plan =
          PlanNovelView(scene, pre, seeds.document, {}, "frame " + std::to_string(k));
      const auto c = Clock::now();
      const RenderedNovelView image = RenderNovelView(renderer, textures, plan, output);
      const auto d = Clock::now();
      writer.Write(Composite(image.bgra, request.background));
      const auto e = Clock::now();
      seeds_ms += Ms(a, b);
      plan_ms += Ms(b, c);
      draw_ms += Ms(c, d);
      encode_ms += Ms(d, e);
      for (const std::string& w : plan.warnings)
        warnings.insert(w);
      for (const auto& w : seeds.report.value("warnings", nlohmann::json::array()))
        warnings.insert(w.get<std::string>());
      if (progress) progress(k + 1, n);
    }
    const auto f = Clock::now();
    writer.Finish();
    encode_ms += Ms(f, Clock::now());
    result.frames = writer.frames();
    std::filesystem::rename(tmp, out);
  }
  result.bytes = std::filesystem::file_size(out);
  result.warnings.assign(warnings.begin(), warnings.end());
  result.timing_ms = {{"seeds", seeds_ms},
                      {"plan", plan_ms},
                      {"draw", draw_ms},
                      {"encode", encode_ms},
                      {"total", Ms(t0, Clock::now())}};
  return result;
}

}  // namespace sv::movie
