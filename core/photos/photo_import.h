// `sparseview import photos DIR --out SCENE` (issue 15): a scene from plain photographs, with no
// hand-made corners, matches or lines - the correspondence stage of the paper's section 4 done
// automatically:
//  1. per photo (photo_io.h: upright by EXIF): SIFT keypoints (features.h), corners (Harris and
//     line-segment junctions, sub-pixel; corners.h) and LSD segments;
//  2. per pair: mutual ratio-test SIFT matches and F by MAGSAC++; a pair a homography explains is
//     planar and guides nothing;
//  3. per non-planar pair: corners matched along the epipolar lines of the seed F
//  (corner_matching.h),
//     F refitted to the corner matches (sub-pixel, where SIFT is biased), and matched again in the
//     narrower band that F allows;
//  4. tracks by union-find over (view, corner), same-view conflicts refused, every pair of a track
//     checked against its F (tracks.h): scene point id k = track k;
//  5. edges: segments snapped to tracked corners and joined in two or more views, crossings
//     resolved; T-junction candidates (edges.h).
// Corners no track uses stay in each view's "unmatched_corners" (proto/scene.md), from which the
// pipeline densifies among the views a request uses. Deterministic: the same photos give a
// byte-identical scene.json (no timings or paths of this machine in it).
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/photos/corner_matching.h"
#include "core/photos/corners.h"
#include "core/photos/edges.h"
#include "core/photos/features.h"
#include "core/photos/tracks.h"
#include "core/scene/scene.h"
#include "core/scene/scene_dir_writer.h"

namespace sv::photos {

struct PhotoImportOptions {
  std::string name;  // Scene name; empty: the directory's name.
  FeatureOptions features;
  PairGeometryOptions pair;
  CornerOptions corners;
  CornerMatchOptions matching;
  EdgeOptions edges;
  // Second matching pass and track checks: within track_sigmas x the noise of the pair's corner
  // matches about their refitted F, at least min_threshold_px.
  double track_sigmas = 3.0;
  double min_threshold_px = 1.0;
  long long max_image_pixels = 100'000'000;
  bool keep_pixels = false;  // Keep the decoded photos in Scene::views[v].pixels.
};

// Called at each step: stage ("features", "pairs", "corners", "tracks", "edges", "done"), the
// fraction of the whole import done (0..1) and a line for a person.
using ProgressFn =
    std::function<void(const std::string& stage, double fraction, const std::string& message)>;

struct PhotoViewReport {
  std::string file;  // Name in the directory.
  int width = 0, height = 0;
  int exif_orientation = 1;
  bool reencoded = false;  // Stored turned upright (PNG) instead of copied.
  int keypoints = 0;
  int harris = 0, junctions = 0, segments = 0;
  int tracked = 0;    // Corners that are scene points.
  int unmatched = 0;  // Corners kept as "unmatched_corners".
  int edges = 0;
  int tjunctions = 0;
};

struct PairReport {
  int view_a = -1, view_b = -1;
  int matches = 0;  // Mutual SIFT matches.
  int inliers = 0;  // Consistent with the seed F.
  double rms_px = 0.0;
  bool planar = false;
  int homography_inliers = 0;
  bool has_fundamental = false;
  int corner_matches = 0;      // Corners matched along the epipolar lines (second pass) ...
  int corner_inliers = 0;      // ... of them consistent with the refitted F ...
  double corner_rms_px = 0.0;  // ... with this RMS epipolar distance.
  double threshold_px = 0.0;   // Band of the second pass and bound of the track check.
  std::string note;            // Why the pair took no part, when it did not.
};

struct PhotoImportReport {
  std::filesystem::path dir;
  std::vector<PhotoViewReport> views;
  std::vector<PairReport> pairs;
  TrackStats tracks;
  EdgeStats edges;
  double seconds = 0.0;  // Not written into scene.json (it would break determinism).
};

struct ImportedPhotos {
  Scene scene;                           // Images "000.jpg", "001.png", ...
  std::vector<SceneImageSource> images;  // For WriteSceneDirAtomic.
  PhotoImportReport report;
};

// Imports the photos `files` (2..20, in this order). Throws InputError naming the photo for bad
// input, GeometryError when the photos do not make a scene (no pair with enough matches and
// parallax, no tracks).
ImportedPhotos ImportPhotos(const std::vector<std::filesystem::path>& files,
                            const PhotoImportOptions& options = {},
                            const ProgressFn& progress = {});

// ListPhotos(dir) then ImportPhotos; the scene is named after `dir` unless options.name is set.
ImportedPhotos ImportPhotoDirectory(const std::filesystem::path& dir,
                                    const PhotoImportOptions& options = {},
                                    const ProgressFn& progress = {});

// Multi-line report for a person: per view, per pair (matches, inliers, RMS, planar or not),
// tracks and edges.
std::string FormatPhotoImportReport(const PhotoImportReport& report);
nlohmann::json PhotoImportReportToJson(const PhotoImportReport& report);

}  // namespace sv::photos
