// Importer for the Oxford VGG multi-view data sets (Merton College, Model House, Corridor, ...):
// reads `images/` and `2D/` of a VGG directory and builds a sparseview Scene (scene format v1,
// proto/scene.md). Camera matrices (2D/*.P) and 3D/ are ground truth and are never imported.
//
// Contract:
//  - Views are the per-view corner files 2D/<stem>.corners in file-name order (digit runs compared
//    as numbers, which is plain order for VGG's zero-padded names), indexed from 0. A dataset
//    prefix
//    ("house.000.corners") is accepted. Each view's image is
//    images/<stem>.{pgm,ppm,pnm,jpg,jpeg,png}, or failing that the image whose last digit run has
//    the same value ("000" matches "house.000").
//  - Scene point id k is row k of 2D/nview-corners (or <prefix>.nview-corners); column v of that
//  row
//    is a 0-based row of view v's .corners file, "*" = not seen. Coordinates are copied unchanged:
//    VGG puts the centre of the top-left pixel at (0, 0), which is sparseview's convention.
//  - Edges: a segment x0 y0 x1 y1 of 2D/<stem>.lines becomes an edge of view v when both endpoints
//    lie within the snap tolerance of tracked corners of that view (corners that are scene points),
//    two different ones; duplicates are dropped. Besides, every segment gives the chain of tracked
//    corners lying on it (ChainSegmentsThroughPoints): consecutive ones become edges.
//    2D/nview-lines, when present, is only validated and used to report whether the snapped edges
//    of matched lines agree across views.
//  - READMEs are never read: column counts come from the files themselves.
// Everything read is validated (numbers finite, indices in range, every image decoded, corners
// inside their image); errors are InputError naming the file, line, column, value and what is
// accepted.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace sv::vgg {

// Default snap tolerance (px). Harris corners localize to about a pixel, line-fit endpoints less
// well along the line; 3 px is just below the closest spacing of tracked corners in Merton College
// (2.6-3.1 px), so an endpoint rarely has two candidates, and a wrong edge (a false triangulation
// constraint) costs more than a missed one.
inline constexpr double kDefaultSnapTolerancePx = 3.0;

struct ImportOptions {
  std::string name;  // Scene name; empty = the directory's name.
  double snap_tolerance_px = kDefaultSnapTolerancePx;
  // Edges from line chains (ChainSegmentsThroughPoints): corners within chain_sigmas x the
  // measured corner-to-line noise of the view (at least chain_min_px, at most the snap
  // tolerance) of a segment. Off: only segments whose both ends snap become edges.
  bool chain_lines = true;
  double chain_sigmas = 3.0;
  double chain_min_px = 1.0;
  long long max_image_pixels = 100'000'000;  // Same limit as LoadSceneOptions.
  // Keep the images decoded for validation in Scene::views[v].pixels (guided matching needs
  // them); otherwise they are dropped after the check.
  bool keep_pixels = false;
};

struct LineSegment {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct SnapStats {
  size_t segments = 0;
  size_t snapped = 0;             // Became an edge.
  size_t dropped_unsnapped = 0;   // An endpoint has no tracked corner within the tolerance.
  size_t dropped_same_point = 0;  // Both endpoints snap to the same point.
  size_t dropped_duplicate = 0;   // Same point pair as an earlier segment.
  // Line chains (ChainSegmentsThroughPoints): segments with two or more tracked corners on them,
  // and the edges between consecutive ones that the endpoint snap did not give already.
  size_t chained = 0;
  size_t chain_edges = 0;
  size_t dropped() const { return dropped_unsnapped + dropped_same_point + dropped_duplicate; }
  SnapStats& operator+=(const SnapStats& o);
};

struct SnapResult {
  std::vector<ViewEdge> edges;  // Deduplicated, a < b, in segment order.
  // For each segment, the point pair its endpoints snapped to (a < b), also for duplicates;
  // nullopt when unsnapped or both ends on one point.
  std::vector<std::optional<ViewEdge>> per_segment;
  SnapStats stats;
};

// Snaps each segment's endpoints to the nearest of `points` within `tolerance_px` (Euclidean;
// ties go to the lower id).
SnapResult SnapSegmentsToPoints(const std::vector<LineSegment>& segments,
                                const std::vector<ViewPoint>& points, double tolerance_px);

// A segment is a piece of a scene edge: every tracked corner lying on it - within
// `distance_px` of its line and between its endpoints, `end_px` beyond them at most - is a point
// of that edge, and consecutive corners along it are edges (CDT constraints). A Harris corner
// where two facets meet lies on both facets' border lines, so segments that snap at neither end
// (most of them on real data: Merton College, 40 of 2,008 snap) still give the border.
struct ChainResult {
  std::vector<ViewEdge> edges;  // a < b, deduplicated, none of `existing`.
  size_t chained = 0;           // Segments with two or more corners on them.
};
ChainResult ChainSegmentsThroughPoints(const std::vector<LineSegment>& segments,
                                       const std::vector<ViewPoint>& points, double distance_px,
                                       double end_px, const std::vector<ViewEdge>& existing = {});

// The noise of corners about the line segments of a view: 1.4826 x the median distance from
// the segments' lines of the corners within `snap_px` of a segment endpoint (the corners that
// belong to a segment); 0 when there are none.
double CornerLineNoisePx(const std::vector<LineSegment>& segments,
                         const std::vector<ViewPoint>& points, double snap_px);

struct ViewReport {
  std::filesystem::path corners_file, image_file, lines_file;  // lines_file empty when absent.
  int width = 0, height = 0;
  size_t corners = 0;  // Rows of the .corners file.
  size_t points = 0;   // Corners that are scene points (tracked).
  SnapStats snap;
};

struct LineMatchReport {
  std::filesystem::path file;  // Empty when the data set has no nview-lines.
  size_t rows = 0;
  size_t snapped_in_two_or_more = 0;  // Rows whose segment snapped in at least two views ...
  size_t agree = 0;                   // ... to the same point pair in all of them,
  size_t disagree = 0;                // ... to different pairs.
};

struct ImportReport {
  std::filesystem::path dir;
  double snap_tolerance_px = 0;
  std::vector<ViewReport> views;
  std::filesystem::path nview_corners;
  size_t ids = 0;  // Rows of nview-corners = the scene point id range [0, ids).
  std::vector<size_t> points_by_views;  // [n] = ids seen in exactly n views, n = 0..views.
  SnapStats snap;                       // All views together.
  LineMatchReport line_matches;
  std::vector<std::filesystem::path> unused_images;  // Images that no view uses.
};

struct ImportedScene {
  Scene scene;  // views[i].image = "00i.<ext>", width/height from the decoded image.
  std::vector<std::filesystem::path> image_sources;  // The file to copy for each view.
  // Per view, the corners of its .corners file that no nview-corners row uses (id = their row in
  // that file): not scene points, but candidates for guided matching (core/matching).
  std::vector<std::vector<ViewPoint>> unmatched_corners;
  ImportReport report;
};

// Reads and validates the VGG directory `dir`; writes nothing. Throws InputError.
ImportedScene ReadVggDirectory(const std::filesystem::path& dir, const ImportOptions& options = {});

// A human-readable multi-line summary (views, points shared, edges snapped and dropped).
std::string FormatImportReport(const ImportReport& report);

}  // namespace sv::vgg
