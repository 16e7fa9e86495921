// What no source sees: for every leave-one-out view of a synthetic scene (as `sparseview eval`
// renders it: from all other views, or from views k-1 and k+1), the share of the hull of the
// points it shares with its sources whose visible surface no source view sees, by the generator's
// depth maps. No composition of those sources can draw that surface; it bounds what a renderer can
// score there (README, "Figures"). With --out, each view's photo with the unseen pixels in magenta.
// With --renders (the --out directory of `sparseview eval` on a scene `synth` made with the same
// preset and views), where each view's errors lie: per class of hull pixel (background, a surface
// two or more sources see, one source, none), its share of the hull, of the view's gross pixels
// (uncovered or off by more than 48 grey levels, as eval counts them) and of its squared error
// (what PSNR sees).
//   build/bin/sv_unseen_surface [--preset house-occluded] [--views 3] [--sources others|adjacent]
//                               [--renders EVAL_DIR]
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/eval/image_metrics.h"
#include "core/synth/synth.h"
#include "core/synth/world.h"

namespace {

using sv::synth::SynthScene;

// A pixel of `view` (depth d along its optical axis) lies on a surface source v sees when v's depth
// map at its projection agrees with the point's depth (1% + 2 cm: the maps' own precision).
bool SeenBy(const SynthScene& s, int v, const Eigen::Vector3d& X) {
  const auto& c = s.views[size_t(v)].camera;
  const double depth = c.Depth(X);
  if (depth <= 0) return false;
  const Eigen::Vector2d u = c.Project(X);
  const long ux = std::lround(u.x()), uy = std::lround(u.y());
  if (ux < 0 || uy < 0 || ux >= c.width || uy >= c.height) return false;
  const double d = s.views[size_t(v)].render.depth.at<float>(int(uy), int(ux));
  return std::abs(d - depth) < 0.01 * depth + 0.02;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"share of each leave-one-out view's hull that no source view sees (synthetic)"};
  std::string preset = "house-occluded", sources = "others", out;
  int views = 3;
  app.add_option("--preset", preset, "synthetic preset (as `sparseview synth`)")
      ->capture_default_str();
  app.add_option("--views", views, "number of views")->capture_default_str();
  double noise = 0.0;
  std::uint64_t seed = 1;
  app.add_option("--noise", noise,
                 "point noise sigma (px), as `sparseview synth --noise`: the hull")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the point noise, as `sparseview synth --seed`")
      ->capture_default_str();
  app.add_option("--sources", sources, "others (every other view) or adjacent (k-1 and k+1)")
      ->capture_default_str()
      ->check(CLI::IsMember({"others", "adjacent"}));
  app.add_option("--out", out, "directory for unseen_K.png (photo, unseen pixels in magenta)");
  std::string renders;
  app.add_option("--renders", renders,
                 "`sparseview eval --out` directory (view_K.png) of the same scene: where its "
                 "errors lie");
  CLI11_PARSE(app, argc, argv);
  try {
    sv::synth::SynthOptions o;
    o.preset = sv::synth::ParsePreset(preset);
    o.path.num_views = views;
    o.view.noise_sigma_px = noise;
    o.view.seed = seed;
    const SynthScene s = sv::synth::Synthesize(o);
    const int n = int(s.views.size());
    const bool adjacent = sources == "adjacent";
    std::vector<std::set<long>> ids(static_cast<size_t>(n));
    for (int v = 0; v < n; ++v)
      for (const auto& p : s.views[size_t(v)].points)
        ids[size_t(v)].insert(long(p.id));
    if (!out.empty()) std::filesystem::create_directories(out);
    // Classes of hull pixels: 0 background, 1 seen by two or more sources, 2 by one, 3 by none.
    constexpr int kClasses = 4;
    const char* class_names[kClasses] = {"background", "seen by 2+ sources", "seen by 1 source",
                                         "seen by none"};
    // Per view with a render: eval's score of each class's pixels (their share of the gross
    // pixels and of the squared error follow from it).
    std::vector<std::pair<int, std::array<sv::eval::ImageScore, kClasses>>> attributed;
    std::printf(
        "| view | sources | hull px | background | seen by a source | seen by one | seen by none "
        "|\n");
    std::printf("| ---: | --- | ---: | ---: | ---: | ---: | ---: |\n");
    for (int k = 0; k < n; ++k) {
      std::vector<int> src;
      if (adjacent) {
        if (k == 0 || k == n - 1) continue;
        src = {k - 1, k + 1};
      } else {
        for (int v = 0; v < n; ++v)
          if (v != k) src.push_back(v);
      }
      const auto& view = s.views[size_t(k)];
      // The hull of the points the view shares with at least two of its sources (eval's seeds
      // are drawn from them; its score counts this hull).
      std::vector<Eigen::Vector2d> shared;
      for (const auto& p : view.points) {
        int c = 0;
        for (int v : src)
          c += int(ids[size_t(v)].count(long(p.id)));
        if (c >= 2) shared.emplace_back(p.x, p.y);
      }
      if (shared.size() < 3) continue;
      // Rasterized as eval rasterizes it, so both count the same pixels.
      const cv::Mat inside = sv::eval::HullMask(shared, view.camera.width, view.camera.height);
      cv::Mat shown = view.render.image.clone();
      const Eigen::Matrix3d K_inv = view.camera.K.inverse();
      cv::Mat render;
      if (!renders.empty()) {
        // Views eval did not render (its --views) are left out of the attribution.
        const auto file = std::filesystem::path(renders) / ("view_" + std::to_string(k) + ".png");
        if (std::filesystem::exists(file)) {
          render = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
          if (render.type() != CV_8UC4 || render.size() != inside.size())
            throw std::runtime_error(file.string() + ": not a " + std::to_string(inside.cols) +
                                     "x" + std::to_string(inside.rows) +
                                     " RGBA render of this view (sparseview eval --out)");
        }
      }
      cv::Mat class_of = cv::Mat::zeros(inside.size(), CV_8U);  // Class + 1 inside the hull.
      long total = 0, background = 0, seen = 0, seen_once = 0, unseen = 0;
      for (int y = 0; y < inside.rows; ++y)
        for (int x = 0; x < inside.cols; ++x) {
          if (!inside.at<uchar>(y, x)) continue;
          ++total;
          int cls = 0;
          if (view.render.facet_id.at<int>(y, x) < 0) {
            ++background;
          } else {
            const double d = view.render.depth.at<float>(y, x);
            Eigen::Vector3d Xc = K_inv * Eigen::Vector3d(x, y, 1);
            Xc *= d / Xc.z();
            const Eigen::Vector3d X = view.camera.R.transpose() * (Xc - view.camera.t);
            int by = 0;
            for (int v : src)
              by += int(SeenBy(s, v, X));
            if (by > 0) ++seen;
            if (by == 1) ++seen_once;
            if (by == 0) {
              ++unseen;
              shown.at<cv::Vec3b>(y, x) = cv::Vec3b(255, 0, 255);
            }
            cls = by >= 2 ? 1 : by == 1 ? 2 : 3;
          }
          class_of.at<uchar>(y, x) = uchar(cls + 1);
        }
      std::string names;
      for (int v : src)
        names += (names.empty() ? "" : ",") + std::to_string(v);
      std::printf("| %d | %s | %ld | %.2f%% | %.2f%% | %.2f%% | %.2f%% |\n", k, names.c_str(),
                  total, 100.0 * double(background) / double(total),
                  100.0 * double(seen) / double(total), 100.0 * double(seen_once) / double(total),
                  100.0 * double(unseen) / double(total));
      if (!render.empty()) {
        std::array<sv::eval::ImageScore, kClasses> scores;
        for (int c = 0; c < kClasses; ++c) {
          const cv::Mat mask = class_of == c + 1;
          scores[size_t(c)] = sv::eval::ScoreImage(render, view.render.image, mask);
        }
        attributed.emplace_back(k, scores);
      }
      if (!out.empty())
        cv::imwrite(
            (std::filesystem::path(out) / ("unseen_" + std::to_string(k) + ".png")).string(),
            shown);
    }
    if (!renders.empty() && attributed.empty())
      throw std::runtime_error(renders +
                               ": no view_K.png render of a hull view (sparseview eval --out)");
    if (!attributed.empty()) {
      std::printf(
          "\nWhere the errors lie (%s): per class, its share of the hull, the share of its own "
          "pixels that are gross, and its share of the view's gross pixels and squared error.\n\n",
          renders.c_str());
      std::printf("| view | class | hull | gross in class | of all gross | of squared error |\n");
      std::printf("| ---: | --- | ---: | ---: | ---: | ---: |\n");
      for (const auto& [k, e] : attributed) {
        long px = 0, gross = 0;
        double sse = 0;
        for (const auto& c : e)
          px += c.hull_px, gross += c.gross_px, sse += c.sse;
        std::printf("| %d | all (%ld px) | 100%% | %.2f%% | 100%% | 100%% |\n", k, px,
                    100.0 * double(gross) / double(std::max(1L, px)));
        for (int c = 0; c < kClasses; ++c)
          std::printf("| %d | %s | %.2f%% | %.2f%% | %.1f%% | %.1f%% |\n", k, class_names[c],
                      100.0 * double(e[size_t(c)].hull_px) / double(std::max(1L, px)),
                      100.0 * e[size_t(c)].gross,
                      100.0 * double(e[size_t(c)].gross_px) / double(std::max(1L, gross)),
                      100.0 * e[size_t(c)].sse / std::max(1e-9, sse));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sv_unseen_surface: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
