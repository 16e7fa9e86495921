#include "core/photos/photo_import.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/codec/image_file.h"
#include "core/geometry/fundamental.h"
#include "core/photos/photo_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/strings.h"

namespace sv::photos {
namespace fs = std::filesystem;
namespace {

struct ViewData {
  Photo photo;
  cv::Mat grey8, grey32;
  ViewFeatures features;
  ViewCorners corners;
};

double Round4(double v) {
  return std::round(v * 1e4) / 1e4;
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

}  // namespace

ImportedPhotos ImportPhotos(const std::vector<fs::path>& files, const PhotoImportOptions& o,
                            const ProgressFn& progress_fn) {
  const auto start = std::chrono::steady_clock::now();
  const auto progress = [&](const std::string& stage, double f, const std::string& msg) {
    if (progress_fn) progress_fn(stage, f, msg);
  };
  const int n = int(files.size());
  if (n < kMinPhotos || n > kMaxPhotos) {
    std::string names;
    for (size_t i = 0; i < files.size() && i < 30; ++i)
      names += (i ? ", " : "") + files[i].filename().string();
    throw InputError("found " + std::to_string(n) + " photo" + (n == 1 ? "" : "s") +
                     (names.empty() ? std::string() : " (" + names + ")") +
                     "; a scene from photos needs " + std::to_string(kMinPhotos) + " to " +
                     std::to_string(kMaxPhotos) +
                     " (accepted: *.jpg, *.jpeg, *.png, *.pgm, *.ppm)");
  }
  ImportedPhotos out;
  PhotoImportReport& report = out.report;
  report.views.resize(size_t(n));

  // 1. Per photo.
  std::vector<ViewData> views(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    ViewData& d = views[size_t(v)];
    d.photo = LoadPhoto(files[size_t(v)], o.max_image_pixels);
    cv::cvtColor(d.photo.bgr, d.grey8, cv::COLOR_BGR2GRAY);
    d.grey8.convertTo(d.grey32, CV_32F);
    d.features = ExtractFeatures(d.grey8, o.features);
    d.corners = DetectCorners(d.grey8, o.corners);
    PhotoViewReport& vr = report.views[size_t(v)];
    vr.file = files[size_t(v)].filename().string();
    vr.width = d.photo.bgr.cols;
    vr.height = d.photo.bgr.rows;
    vr.exif_orientation = d.photo.exif_orientation;
    vr.keypoints = int(d.features.x.size());
    vr.harris = d.corners.harris;
    vr.junctions = d.corners.junctions;
    vr.segments = int(d.corners.segments.size());
    progress("features", 0.4 * (v + 1) / n,
             "photo " + std::to_string(v + 1) + "/" + std::to_string(n) + " " + vr.file + ": " +
                 std::to_string(vr.width) + "x" + std::to_string(vr.height) + ", " +
                 std::to_string(vr.keypoints) + " SIFT keypoints, " +
                 std::to_string(d.corners.corners.size()) + " corners (" +
                 std::to_string(vr.harris) + " Harris, " + std::to_string(vr.junctions) +
                 " junctions), " + std::to_string(vr.segments) + " segments");
  }

  // 2. Seed geometry per pair.
  std::vector<SeedPairGeometry> seeds;
  std::vector<std::pair<int, int>> pair_views;
  const int num_pairs = n * (n - 1) / 2;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const auto matches =
          MatchFeatures(views[size_t(a)].features, views[size_t(b)].features, o.features.ratio);
      seeds.push_back(EstimateSeedGeometry(views[size_t(a)].features, views[size_t(b)].features,
                                           matches, o.pair));
      pair_views.emplace_back(a, b);
      const SeedPairGeometry& g = seeds.back();
      PairReport pr;
      pr.view_a = a;
      pr.view_b = b;
      pr.matches = g.matches;
      pr.inliers = g.inliers;
      pr.rms_px = g.rms_px;
      pr.planar = g.planar;
      pr.homography_inliers = g.homography_inliers;
      pr.has_fundamental = g.has_fundamental;
      if (!g.has_fundamental)
        pr.note = "fewer than " + std::to_string(o.pair.min_inliers) +
                  " matches consistent with one fundamental matrix";
      else if (g.planar)
        pr.note = "planar: one homography explains " + std::to_string(g.homography_inliers) +
                  " of the " + std::to_string(g.inliers) + " inliers (a plane or a pure rotation)";
      report.pairs.push_back(pr);
      progress("pairs", 0.4 + 0.2 * double(seeds.size()) / num_pairs,
               "pair " + std::to_string(a) + "-" + std::to_string(b) + ": " +
                   std::to_string(g.matches) + " matches, " + std::to_string(g.inliers) +
                   " inliers" + (g.has_fundamental ? ", RMS " + Fixed(g.rms_px, 2) + " px" : "") +
                   (g.planar ? ", planar" : ""));
    }
  if (std::none_of(seeds.begin(), seeds.end(),
                   [](const SeedPairGeometry& g) { return g.usable(); })) {
    std::string list;
    for (const PairReport& p : report.pairs)
      list += "; " + std::to_string(p.view_a) + "-" + std::to_string(p.view_b) + ": " +
              std::to_string(p.inliers) + " of " + std::to_string(p.matches) + " matches, " +
              (p.note.empty() ? "usable" : p.note);
    throw GeometryError("no pair of photos shows the same scene with parallax (each needs >= " +
                        std::to_string(o.pair.min_inliers) +
                        " SIFT matches consistent with a fundamental matrix that a homography "
                        "does not explain)" +
                        list);
  }

  // 3. Corners along epipolar lines, twice: in the seed F's band, then in the refitted F's.
  std::vector<PairMatches> all_matches;
  std::vector<PairModel> models;
  std::vector<std::vector<Eigen::Vector2d>> corners(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v)
    corners[size_t(v)] = views[size_t(v)].corners.corners;
  for (size_t p = 0; p < seeds.size(); ++p) {
    const auto [a, b] = pair_views[p];
    const SeedPairGeometry& g = seeds[p];
    PairReport& pr = report.pairs[p];
    PairModel model;
    model.view_a = a;
    model.view_b = b;
    if (g.has_fundamental && g.planar) {
      model.planar = true;
      model.H_b_from_a = g.H_b_from_a;
      model.threshold_px = o.pair.h_threshold_px;
      models.push_back(model);
    }
    if (!g.usable()) continue;
    const ViewData &A = views[size_t(a)], &B = views[size_t(b)];
    const GuidedPairMatching gm =
        MatchPairCorners(A.grey32, B.grey32, corners[size_t(a)], corners[size_t(b)], g, o.matching,
                         o.track_sigmas, o.min_threshold_px, o.pair.min_inliers);
    if (!gm.ok) {
      pr.note = gm.note;
      continue;
    }
    model.has_fundamental = true;
    model.F_b_from_a = gm.F_b_from_a;
    model.threshold_px = gm.threshold_px;
    PairMatches pm{a, b, gm.matches};
    pr.corner_matches = gm.first_pass;
    pr.corner_rms_px = gm.rms_px;
    pr.corner_inliers = int(pm.matches.size());
    pr.threshold_px = model.threshold_px;
    models.push_back(model);
    all_matches.push_back(std::move(pm));
    progress("corners", 0.6 + 0.3 * double(p + 1) / double(seeds.size()),
             "pair " + std::to_string(a) + "-" + std::to_string(b) + ": " +
                 std::to_string(pr.corner_inliers) + " corners matched along epipolar lines, RMS " +
                 Fixed(pr.corner_rms_px, 2) + " px (bound " + Fixed(gm.threshold_px, 2) + " px)");
  }

  // 4. Tracks.
  std::vector<int> num_corners;
  for (const auto& c : corners)
    num_corners.push_back(int(c.size()));
  const std::vector<Track> tracks =
      BuildTracks(num_corners, all_matches, corners, models, &report.tracks);
  progress("tracks", 0.93,
           std::to_string(report.tracks.tracks) + " tracks (" +
               std::to_string(report.tracks.links_refused_same_view) +
               " links refused: two corners of one view; " +
               std::to_string(report.tracks.observations_dropped) +
               " observations off their epipolar lines dropped)");
  if (tracks.empty())
    throw GeometryError("no corner could be matched across the photos (" +
                        std::to_string(report.tracks.links) +
                        " pairwise corner matches, no consistent track)");

  Scene& scene = out.scene;
  scene.views.resize(size_t(n));
  std::vector<std::vector<bool>> tracked(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v)
    tracked[size_t(v)].assign(corners[size_t(v)].size(), false);
  for (size_t k = 0; k < tracks.size(); ++k)
    for (const Observation& ob : tracks[k].observations) {
      const Eigen::Vector2d& x = corners[size_t(ob.view)][size_t(ob.corner)];
      scene.views[size_t(ob.view)].points.push_back({PointId(k), x.x(), x.y()});
      tracked[size_t(ob.view)][size_t(ob.corner)] = true;
    }

  // 5. Edges.
  std::vector<std::vector<Segment>> segments;
  std::vector<std::vector<ViewPoint>> points;
  for (int v = 0; v < n; ++v) {
    segments.push_back(views[size_t(v)].corners.segments);
    points.push_back(scene.views[size_t(v)].points);
  }
  const EdgeResult edges = BuildEdges(segments, points, o.edges);
  report.edges = edges.stats;
  progress("edges", 0.97,
           std::to_string(edges.stats.edges) + " edges (" +
               std::to_string(edges.stats.single_view) + " seen in one view only and " +
               std::to_string(edges.stats.crossing_dropped) + " crossing a better one dropped), " +
               std::to_string(edges.stats.tjunction_candidates) + " T-junction candidates");

  // The scene.
  nlohmann::json photos_json = nlohmann::json::array();
  for (int v = 0; v < n; ++v) {
    SceneView& sv = scene.views[size_t(v)];
    ViewData& d = views[size_t(v)];
    PhotoViewReport& vr = report.views[size_t(v)];
    sv.width = d.photo.bgr.cols;
    sv.height = d.photo.bgr.rows;
    sv.edges = edges.edges[size_t(v)];
    std::string ext = AsciiLower(files[size_t(v)].extension().string());
    if (ext == ".jpeg") ext = ".jpg";
    std::string bytes = ReadFile(files[size_t(v)]);
    bool copy = d.photo.upright_as_stored();
    if (copy) {
      // Keep the file only when the scene loader's decoder (core/codec/image_file.h) gives the
      // same upright size.
      const cv::Mat check = codec::DecodeImageBgr(bytes.data(), bytes.size());
      copy = check.cols == sv.width && check.rows == sv.height;
    }
    if (!copy) {
      const std::vector<std::uint8_t> png = codec::EncodeImageFile(d.photo.bgr, ".png");
      bytes.assign(png.begin(), png.end());
      ext = ".png";
      vr.reencoded = true;
    }
    char name[32];
    std::snprintf(name, sizeof(name), "%03d", v);
    sv.image = name + ext;
    if (copy)
      out.images.push_back({files[size_t(v)], {}});
    else
      out.images.push_back({{}, std::move(bytes)});
    nlohmann::json unmatched = nlohmann::json::array();
    for (size_t i = 0; i < corners[size_t(v)].size(); ++i)
      if (!tracked[size_t(v)][i])
        unmatched.push_back({corners[size_t(v)][i].x(), corners[size_t(v)][i].y()});
    vr.tracked = int(sv.points.size());
    vr.unmatched = int(unmatched.size());
    vr.edges = int(sv.edges.size());
    vr.tjunctions = int(edges.tjunctions[size_t(v)].size());
    if (!unmatched.empty()) sv.extra["unmatched_corners"] = std::move(unmatched);
    if (!edges.tjunctions[size_t(v)].empty()) {
      nlohmann::json tj = nlohmann::json::array();
      for (const Eigen::Vector2d& x : edges.tjunctions[size_t(v)])
        tj.push_back({x.x(), x.y()});
      sv.extra["tjunction_candidates"] = std::move(tj);
    }
    photos_json.push_back({{"file", vr.file},
                           {"exif_orientation", vr.exif_orientation},
                           {"reencoded", vr.reencoded}});
    if (o.keep_pixels) sv.pixels = d.photo.bgr;
  }
  nlohmann::json pairs_json = nlohmann::json::array();
  for (const PairReport& p : report.pairs)
    pairs_json.push_back({{"views", {p.view_a, p.view_b}},
                          {"matches", p.matches},
                          {"inliers", p.inliers},
                          {"rms_px", Round4(p.rms_px)},
                          {"planar", p.planar},
                          {"corner_matches", p.corner_inliers},
                          {"corner_rms_px", Round4(p.corner_rms_px)}});
  scene.extra["imported_from"] = {{"format", "photos"},
                                  {"photos", std::move(photos_json)},
                                  {"pairs", std::move(pairs_json)},
                                  {"tracks", report.tracks.tracks},
                                  {"edges", report.edges.edges}};
  scene.name = o.name;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress("done", 1.0,
           std::to_string(report.tracks.tracks) + " scene points, " +
               std::to_string(report.edges.edges) + " edges in " + Fixed(report.seconds, 1) + " s");
  return out;
}

ImportedPhotos ImportPhotoDirectory(const fs::path& dir, const PhotoImportOptions& options,
                                    const ProgressFn& progress) {
  PhotoImportOptions o = options;
  if (o.name.empty()) {
    std::error_code ec;
    o.name = fs::weakly_canonical(dir, ec).filename().string();
    if (o.name.empty()) o.name = dir.filename().string();
    if (o.name.empty()) o.name = "photos";
  }
  ImportedPhotos out = ImportPhotos(ListPhotos(dir), o, progress);
  out.report.dir = dir;
  return out;
}

nlohmann::json PhotoImportReportToJson(const PhotoImportReport& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const PhotoViewReport& v : r.views)
    views.push_back({{"file", v.file},
                     {"width", v.width},
                     {"height", v.height},
                     {"exif_orientation", v.exif_orientation},
                     {"reencoded", v.reencoded},
                     {"keypoints", v.keypoints},
                     {"harris_corners", v.harris},
                     {"junction_corners", v.junctions},
                     {"segments", v.segments},
                     {"points", v.tracked},
                     {"unmatched_corners", v.unmatched},
                     {"edges", v.edges},
                     {"tjunction_candidates", v.tjunctions}});
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairReport& p : r.pairs) {
    nlohmann::json j = {{"views", {p.view_a, p.view_b}},
                        {"matches", p.matches},
                        {"inliers", p.inliers},
                        {"rms_px", p.rms_px},
                        {"planar", p.planar},
                        {"homography_inliers", p.homography_inliers},
                        {"corner_matches", p.corner_inliers},
                        {"corner_rms_px", p.corner_rms_px},
                        {"threshold_px", p.threshold_px}};
    if (!p.note.empty()) j["note"] = p.note;
    pairs.push_back(std::move(j));
  }
  nlohmann::json by_views = nlohmann::json::object();
  for (size_t k = 2; k < r.tracks.by_views.size(); ++k)
    if (r.tracks.by_views[k]) by_views[std::to_string(k)] = r.tracks.by_views[k];
  return {{"views", std::move(views)},
          {"pairs", std::move(pairs)},
          {"tracks",
           {{"tracks", r.tracks.tracks},
            {"by_views", std::move(by_views)},
            {"links", r.tracks.links},
            {"links_refused_same_view", r.tracks.links_refused_same_view},
            {"observations_dropped", r.tracks.observations_dropped},
            {"tracks_dropped", r.tracks.tracks_dropped}}},
          {"edges",
           {{"edges", r.edges.edges},
            {"segments", r.edges.segments},
            {"candidates", r.edges.candidate_edges},
            {"single_view", r.edges.single_view},
            {"crossing_dropped", r.edges.crossing_dropped},
            {"tjunction_candidates", r.edges.tjunction_candidates}}},
          {"seconds", r.seconds}};
}

std::string FormatPhotoImportReport(const PhotoImportReport& r) {
  std::ostringstream s;
  s << r.views.size() << " photos" << (r.dir.empty() ? "" : " from " + r.dir.string()) << ":\n";
  for (size_t v = 0; v < r.views.size(); ++v) {
    const PhotoViewReport& w = r.views[v];
    s << "  view " << v << ": " << w.file << " " << w.width << "x" << w.height;
    if (w.exif_orientation != 1)
      s << " (EXIF orientation " << w.exif_orientation << ", stored upright as PNG)";
    s << ", " << w.keypoints << " SIFT keypoints, " << (w.harris + w.junctions) << " corners ("
      << w.harris << " Harris, " << w.junctions << " junctions): " << w.tracked << " points, "
      << w.unmatched << " unmatched; " << w.segments << " segments, " << w.edges << " edges, "
      << w.tjunctions << " T-junction candidates\n";
  }
  s << "pairs (SIFT matches, F inliers, RMS epipolar distance; corners matched along epipolar "
       "lines):\n";
  for (const PairReport& p : r.pairs) {
    s << "  " << p.view_a << "-" << p.view_b << ": " << p.matches << " matches, " << p.inliers
      << " inliers";
    if (p.has_fundamental) s << ", RMS " << Fixed(p.rms_px, 2) << " px";
    s << (p.planar ? ", planar" : ", not planar");
    if (p.corner_inliers > 0)
      s << "; " << p.corner_inliers << " corners, RMS " << Fixed(p.corner_rms_px, 2)
        << " px (bound " << Fixed(p.threshold_px, 2) << " px)";
    if (!p.note.empty()) s << " [" << p.note << "]";
    s << "\n";
  }
  s << "tracks: " << r.tracks.tracks << " scene points";
  for (size_t k = 2; k < r.tracks.by_views.size(); ++k)
    if (r.tracks.by_views[k]) s << ", " << r.tracks.by_views[k] << " in " << k << " views";
  s << " (" << r.tracks.links << " corner matches; refused: " << r.tracks.links_refused_same_view
    << " links joining two corners of one view; dropped: " << r.tracks.observations_dropped
    << " observations off their epipolar lines, " << r.tracks.tracks_dropped << " tracks)\n";
  s << "edges: " << r.edges.edges << " from " << r.edges.segments << " segments ("
    << r.edges.candidate_edges << " candidates; dropped " << r.edges.single_view
    << " joined in one view only, " << r.edges.crossing_dropped << " crossing a better edge); "
    << r.edges.tjunction_candidates << " T-junction candidates\n";
  return s.str();
}

}  // namespace sv::photos
