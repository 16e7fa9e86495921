#include "core/photos/photo_seeds.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/geometry/fundamental.h"
#include "core/util/error.h"

namespace sv::photos {
namespace {

cv::Mat Grey8(const cv::Mat& img) {
  cv::Mat g;
  if (img.channels() == 3)
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4)
    cv::cvtColor(img, g, cv::COLOR_BGRA2GRAY);
  else
    g = img;
  return g;
}

}  // namespace

nlohmann::json PhotoSeedsReport::ToJson() const {
  nlohmann::json s = nlohmann::json::array();
  for (const SourceMatchReport& r : sources) {
    nlohmann::json j = {{"view", r.view},
                        {"matches", r.matches},
                        {"inliers", r.inliers},
                        {"rms_px", r.rms_px},
                        {"planar", r.planar},
                        {"verified", r.verified},
                        {"corner_matches", r.corner_matches},
                        {"corner_rms_px", r.corner_rms_px}};
    if (!r.note.empty()) j["note"] = r.note;
    s.push_back(std::move(j));
  }
  return {{"keypoints", keypoints},         {"corners", corners},   {"sources", std::move(s)},
          {"candidates", candidates},       {"disagree", disagree}, {"off_epipolar", off_epipolar},
          {"single_source", single_source}, {"seeds", seeds}};
}

PhotoSeeds SeedsFromPhoto(const Scene& scene, const cv::Mat& photo_bgr, std::vector<int> sources,
                          const PhotoSeedsOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const int n = int(scene.views.size());
  if (sources.empty())
    for (int v = 0; v < n; ++v)
      sources.push_back(v);
  std::set<int> seen;
  for (int v : sources) {
    if (v < 0 || v >= n)
      throw InputError("--sources: view " + std::to_string(v) + " does not exist (the scene has " +
                           std::to_string(n) + " views, 0.." + std::to_string(n - 1) + ")",
                       "sources");
    if (!seen.insert(v).second)
      throw InputError("--sources: view " + std::to_string(v) + " is given twice", "sources");
    if (scene.views[size_t(v)].pixels.empty())
      throw std::logic_error("SeedsFromPhoto: view " + std::to_string(v) + " has no pixels");
  }
  std::sort(sources.begin(), sources.end());
  if (sources.size() < 2)
    throw InputError(
        "--sources: at least two source views are needed (a point is transferred "
        "from two views)",
        "sources");

  PhotoSeeds out;
  PhotoSeedsReport& report = out.report;
  const cv::Mat grey8 = Grey8(photo_bgr);
  cv::Mat grey32;
  grey8.convertTo(grey32, CV_32F);
  report.width = grey8.cols;
  report.height = grey8.rows;
  const ViewFeatures photo_features = ExtractFeatures(grey8, o.features);
  const ViewCorners photo_corners = DetectCorners(grey8, o.corners);
  report.keypoints = int(photo_features.x.size());
  report.corners = int(photo_corners.corners.size());

  // Per source: verified geometry with the photo (a = source, b = photo) and matched points.
  struct SourceState {
    int view = -1;
    bool verified = false;
    Eigen::Matrix3d F_photo_from_source = Eigen::Matrix3d::Zero();
    double threshold_px = 0.0;
  };
  std::vector<SourceState> states;
  std::map<PointId, std::vector<std::pair<int, int>>> photo_corner_of;  // id -> (source, corner)
  for (int v : sources) {
    const SceneView& view = scene.views[size_t(v)];
    const cv::Mat g8 = Grey8(view.pixels);
    cv::Mat g32;
    g8.convertTo(g32, CV_32F);
    const ViewFeatures f = ExtractFeatures(g8, o.features);
    const SeedPairGeometry g = EstimateSeedGeometry(
        f, photo_features, MatchFeatures(f, photo_features, o.features.ratio), o.pair);
    SourceMatchReport r;
    r.view = v;
    r.matches = g.matches;
    r.inliers = g.inliers;
    r.rms_px = g.rms_px;
    r.planar = g.planar;
    SourceState st;
    st.view = v;
    if (!g.has_fundamental || g.inliers < o.min_inlier_ratio * g.matches) {
      r.note = std::to_string(g.inliers) + " of " + std::to_string(g.matches) +
               " SIFT matches consistent with one fundamental matrix (needs >= " +
               std::to_string(o.pair.min_inliers) +
               " and >= " + std::to_string(int(100 * o.min_inlier_ratio)) + "% of the matches)";
    } else if (g.planar) {
      r.note = "planar: one homography explains " + std::to_string(g.homography_inliers) + " of " +
               std::to_string(g.inliers) + " matches (no parallax between this view and the photo)";
    } else {
      std::vector<Eigen::Vector2d> points;
      for (const ViewPoint& p : view.points)
        points.emplace_back(p.x, p.y);
      const GuidedPairMatching gm =
          MatchPairCorners(g32, grey32, points, photo_corners.corners, g, o.matching,
                           o.track_sigmas, o.min_threshold_px, o.pair.min_inliers / 2);
      if (!gm.ok) {
        r.note = gm.note;
      } else {
        r.verified = st.verified = true;
        st.F_photo_from_source = gm.F_b_from_a;
        st.threshold_px = gm.threshold_px;
        r.corner_matches = int(gm.matches.size());
        r.corner_rms_px = gm.rms_px;
        for (const CornerMatch& m : gm.matches)
          photo_corner_of[view.points[size_t(m.a)].id].push_back({v, m.b});
      }
    }
    report.sources.push_back(r);
    states.push_back(st);
  }
  const auto refuse = [&](const std::string& why) {
    std::string list;
    for (const SourceMatchReport& r : report.sources)
      list += "; view " + std::to_string(r.view) + ": " + std::to_string(r.inliers) + " of " +
              std::to_string(r.matches) + " SIFT matches consistent with F" +
              (r.verified ? ", " + std::to_string(r.corner_matches) + " points matched"
                          : " (" + r.note + ")");
    throw GeometryError("the photo does not show the scene from a usable viewpoint: " + why + list,
                        "photo");
  };
  const int verified = int(
      std::count_if(states.begin(), states.end(), [](const SourceState& s) { return s.verified; }));
  if (verified == 0) refuse("no source view matches it");

  // Each matched point: the sources agree on its corner, and it lies on the epipolar line of
  // every verified source that sees it.
  std::vector<std::pair<PointId, Eigen::Vector2d>> seeds;
  for (const auto& [id, list] : photo_corner_of) {
    ++report.candidates;
    const Eigen::Vector2d x = photo_corners.corners[size_t(list[0].second)];
    bool agree = true;
    for (const auto& [v, c] : list)
      agree = agree && (photo_corners.corners[size_t(c)] - x).norm() <= o.agree_px;
    if (!agree) {
      ++report.disagree;
      continue;
    }
    int seen_by = 0;
    bool on_lines = true;
    for (const SourceState& st : states) {
      const SceneView& view = scene.views[size_t(st.view)];
      const auto i = view.FindPoint(id);
      if (!i) continue;
      ++seen_by;
      if (!st.verified) continue;
      const ViewPoint& p = view.points[*i];
      on_lines = on_lines && SampsonDistance(st.F_photo_from_source, Eigen::Vector2d(p.x, p.y),
                                             x) <= st.threshold_px;
    }
    if (!on_lines) {
      ++report.off_epipolar;
      continue;
    }
    if (seen_by < 2) {
      ++report.single_source;
      continue;
    }
    seeds.push_back({id, x});
  }
  report.seeds = int(seeds.size());
  if (report.seeds < o.min_seeds)
    refuse("only " + std::to_string(report.seeds) +
           " scene points were found in it (needs >= " + std::to_string(o.min_seeds) + ")");
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [id, x] : seeds)
    list.push_back({{"id", id}, {"x", x.x()}, {"y", x.y()}});
  report.ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  out.document = {{"width", report.width},
                  {"height", report.height},
                  {"seeds", std::move(list)},
                  {"sources", sources},
                  {"report", report.ToJson()}};
  return out;
}

}  // namespace sv::photos
