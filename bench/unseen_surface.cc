// What no source sees: for every leave-one-out view of a synthetic scene (as `sparseview eval`
// renders it: from all other views, or from views k-1 and k+1), the share of the hull of the
// points it shares with its sources whose visible surface no source view sees, by the generator's
// depth maps. No composition of those sources can draw that surface; it bounds what a renderer can
// score there (README, "Figures"). With --out, each view's photo with the unseen pixels in magenta.
//   build/bin/sv_unseen_surface [--preset house-occluded] [--views 3] [--sources others|adjacent]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>
#include <vector>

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
  app.add_option("--sources", sources, "others (every other view) or adjacent (k-1 and k+1)")
      ->capture_default_str()
      ->check(CLI::IsMember({"others", "adjacent"}));
  app.add_option("--out", out, "directory for unseen_K.png (photo, unseen pixels in magenta)");
  CLI11_PARSE(app, argc, argv);
  try {
    sv::synth::SynthOptions o;
    o.preset = sv::synth::ParsePreset(preset);
    o.path.num_views = views;
    const SynthScene s = sv::synth::Synthesize(o);
    const int n = int(s.views.size());
    const bool adjacent = sources == "adjacent";
    std::vector<std::set<long>> ids(static_cast<size_t>(n));
    for (int v = 0; v < n; ++v)
      for (const auto& p : s.views[size_t(v)].points)
        ids[size_t(v)].insert(long(p.id));
    if (!out.empty()) std::filesystem::create_directories(out);
    std::printf("| view | sources | hull px | background | seen by a source | seen by none |\n");
    std::printf("| ---: | --- | ---: | ---: | ---: | ---: |\n");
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
      std::vector<cv::Point2f> shared;
      for (const auto& p : view.points) {
        int c = 0;
        for (int v : src)
          c += int(ids[size_t(v)].count(long(p.id)));
        if (c >= 2) shared.emplace_back(float(p.x), float(p.y));
      }
      if (shared.size() < 3) continue;
      std::vector<cv::Point2f> hull_f;
      cv::convexHull(shared, hull_f);
      std::vector<cv::Point> hull;
      for (const auto& q : hull_f)
        hull.emplace_back(cvRound(q.x), cvRound(q.y));
      cv::Mat inside = cv::Mat::zeros(view.camera.height, view.camera.width, CV_8U);
      cv::fillConvexPoly(inside, hull, 1);
      cv::Mat shown = view.render.image.clone();
      const Eigen::Matrix3d K_inv = view.camera.K.inverse();
      long total = 0, background = 0, seen = 0, unseen = 0;
      for (int y = 0; y < inside.rows; ++y)
        for (int x = 0; x < inside.cols; ++x) {
          if (!inside.at<uchar>(y, x)) continue;
          ++total;
          if (view.render.facet_id.at<int>(y, x) < 0) {
            ++background;
            continue;
          }
          const double d = view.render.depth.at<float>(y, x);
          Eigen::Vector3d Xc = K_inv * Eigen::Vector3d(x, y, 1);
          Xc *= d / Xc.z();
          const Eigen::Vector3d X = view.camera.R.transpose() * (Xc - view.camera.t);
          bool any = false;
          for (int v : src)
            any = any || SeenBy(s, v, X);
          if (any) {
            ++seen;
          } else {
            ++unseen;
            shown.at<cv::Vec3b>(y, x) = cv::Vec3b(255, 0, 255);
          }
        }
      std::string names;
      for (int v : src)
        names += (names.empty() ? "" : ",") + std::to_string(v);
      std::printf("| %d | %s | %ld | %.2f%% | %.2f%% | %.2f%% |\n", k, names.c_str(), total,
                  100.0 * double(background) / double(total), 100.0 * double(seen) / double(total),
                  100.0 * double(unseen) / double(total));
      if (!out.empty())
        cv::imwrite(
            (std::filesystem::path(out) / ("unseen_" + std::to_string(k) + ".png")).string(),
            shown);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sv_unseen_surface: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
