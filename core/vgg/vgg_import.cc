#include "core/vgg/vgg_import.h"

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include "core/codec/image_file.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/strings.h"
#include "core/vgg/vgg_text.h"

namespace sv::vgg {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kCornersSuffix = ".corners";
constexpr std::string_view kNviewCorners = "nview-corners";
constexpr std::string_view kNviewLines = "nview-lines";
// Image formats that sv::LoadScene decodes (it sniffs the content, the extension only picks files).
constexpr std::string_view kImageExtensions[] = {".pgm", ".ppm", ".pnm", ".jpg", ".jpeg", ".png"};

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The value of the last run of digits in `stem` ("house.012" -> "12"), or empty.
std::string LastNumber(const std::string& stem) {
  size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1])))
    --end;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1])))
    --begin;
  std::string run = stem.substr(begin, end - begin);
  while (run.size() > 1 && run[0] == '0')
    run.erase(0, 1);
  return run;
}

std::vector<fs::path> ListFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot list the directory: " + ec.message());
  for (const auto& entry : it) {
    std::error_code ec2;
    if (entry.is_regular_file(ec2)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  return files;
}

std::string JoinNames(const std::vector<fs::path>& files) {
  std::string s;
  for (const auto& f : files)
    s += (s.empty() ? "" : ", ") + f.filename().string();
  return s;
}

// The one file in `files` whose name ends with `suffix` ("nview-corners", "house.nview-corners").
std::optional<fs::path> FindOne(const std::vector<fs::path>& files, std::string_view suffix,
                                const fs::path& dir) {
  std::vector<fs::path> found;
  for (const auto& f : files)
    if (EndsWith(f.filename().string(), suffix)) found.push_back(f);
  if (found.size() > 1)
    throw InputError(dir.string() + ": several files end in \"" + std::string(suffix) + "\" (" +
                     JoinNames(found) + "); expected one, with an optional dataset prefix");
  if (found.empty()) return std::nullopt;
  return found[0];
}

// Decodes `path` fully (as LoadScene will) and returns its size; throws InputError otherwise.
// Returns the decoded image (BGR).
cv::Mat CheckImage(const fs::path& path, size_t view, long long max_pixels) {
  const std::string where = path.string() + " (image of view " + std::to_string(view) + ")";
  int w = 0, h = 0;
  if (!ReadImageSize(path, &w, &h))
    throw InputError(where +
                     ": not a PNG, JPEG or PGM/PPM image (accepted formats; the content "
                     "decides, not the extension)");
  if (w <= 0 || h <= 0)
    throw InputError(where + ": header declares an empty " + std::to_string(w) + "x" +
                     std::to_string(h) + " image");
  if (static_cast<long long>(w) * h > max_pixels)
    throw InputError(where + ": " + std::to_string(w) + "x" + std::to_string(h) +
                     " pixels is more than the limit of " + std::to_string(max_pixels));
  std::string bytes = ReadFile(path);
  const bool jpeg = bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
                    static_cast<unsigned char>(bytes[1]) == 0xD8;
  if (jpeg && !JpegLooksComplete(bytes))
    throw InputError(where +
                     ": truncated or corrupt JPEG (no end-of-image marker after the last "
                     "scan)");
  const cv::Mat img = codec::DecodeImageBgr(bytes.data(), bytes.size());
  if (img.empty()) throw InputError(where + ": cannot be decoded (corrupt or truncated image)");
  if (img.cols != w || img.rows != h)
    throw InputError(where + ": header says " + std::to_string(w) + "x" + std::to_string(h) +
                     " but it decodes to " + std::to_string(img.cols) + "x" +
                     std::to_string(img.rows));
  return img;
}

struct ViewFiles {
  fs::path corners, lines, image;
  std::string stem;
};

// Picks the image of each view: same stem first, else the same last number.
void MatchImages(std::vector<ViewFiles>& views, const std::vector<fs::path>& images,
                 const fs::path& images_dir, std::vector<fs::path>* unused) {
  std::vector<bool> used(images.size(), false);
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<size_t> exact, by_number;
    const std::string number = LastNumber(views[v].stem);
    for (size_t i = 0; i < images.size(); ++i) {
      const std::string stem = images[i].stem().string();
      if (stem == views[v].stem) exact.push_back(i);
      if (!number.empty() && LastNumber(stem) == number) by_number.push_back(i);
    }
    const std::vector<size_t>& pick = !exact.empty() ? exact : by_number;
    if (pick.size() > 1) {
      std::vector<fs::path> names;
      for (size_t i : pick)
        names.push_back(images[i]);
      throw InputError(images_dir.string() + ": several images match view " + std::to_string(v) +
                       " (" + views[v].corners.filename().string() + "): " + JoinNames(names) +
                       "; keep one");
    }
    if (pick.empty())
      throw InputError(
          images_dir.string() + ": no image for view " + std::to_string(v) + " (" +
          views[v].corners.string() + "); looked for " + views[v].stem +
          ".{pgm,ppm,pnm,jpg,jpeg,png}" +
          (number.empty() ? std::string() : " or an image numbered " + number) +
          (images.empty() ? ", found no images at all" : ", found " + JoinNames(images)));
    for (size_t w = 0; w < v; ++w)
      if (views[w].image == images[pick[0]])
        throw InputError(images_dir.string() + ": views " + std::to_string(w) + " and " +
                         std::to_string(v) + " would both use " + images[pick[0]].string());
    views[v].image = images[pick[0]];
    used[pick[0]] = true;
  }
  for (size_t i = 0; i < images.size(); ++i)
    if (!used[i]) unused->push_back(images[i]);
}

std::string Fmt(double v) {
  return FormatValue(v);
}

std::string RelativeName(const fs::path& p, const fs::path& dir) {
  const fs::path rel = p.lexically_relative(dir);
  return rel.empty() ? p.string() : rel.generic_string();
}

}  // namespace

SnapStats& SnapStats::operator+=(const SnapStats& o) {
  chained += o.chained;
  chain_edges += o.chain_edges;
  segments += o.segments;
  snapped += o.snapped;
  dropped_unsnapped += o.dropped_unsnapped;
  dropped_same_point += o.dropped_same_point;
  dropped_duplicate += o.dropped_duplicate;
  return *this;
}

SnapResult SnapSegmentsToPoints(const std::vector<LineSegment>& segments,
                                const std::vector<ViewPoint>& points, double tolerance_px) {
  // Points sorted by x: a query scans only the slab |x - px| <= tolerance.
  std::vector<size_t> by_x(points.size());
  for (size_t i = 0; i < by_x.size(); ++i)
    by_x[i] = i;
  std::sort(by_x.begin(), by_x.end(), [&](size_t a, size_t b) {
    return points[a].x < points[b].x || (points[a].x == points[b].x && points[a].id < points[b].id);
  });
  const auto nearest = [&](double x, double y) -> std::optional<PointId> {
    auto it = std::lower_bound(by_x.begin(), by_x.end(), x - tolerance_px,
                               [&](size_t i, double v) { return points[i].x < v; });
    std::optional<PointId> best;
    double best_d2 = tolerance_px * tolerance_px;
    for (; it != by_x.end() && points[*it].x <= x + tolerance_px; ++it) {
      const ViewPoint& p = points[*it];
      const double d2 = (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y);
      if (d2 < best_d2 || (d2 == best_d2 && (!best || p.id < *best))) {
        best_d2 = d2;
        best = p.id;
      }
    }
    return best;
  };

  SnapResult result;
  result.stats.segments = segments.size();
  std::vector<std::pair<PointId, PointId>> seen;
  for (const LineSegment& s : segments) {
    const auto a = nearest(s.x0, s.y0);
    const auto b = nearest(s.x1, s.y1);
    if (!a || !b) {
      ++result.stats.dropped_unsnapped;
      result.per_segment.push_back(std::nullopt);
      continue;
    }
    if (*a == *b) {
      ++result.stats.dropped_same_point;
      result.per_segment.push_back(std::nullopt);
      continue;
    }
    const ViewEdge e{std::min(*a, *b), std::max(*a, *b)};
    result.per_segment.push_back(e);
    const std::pair<PointId, PointId> key{e.a, e.b};
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      ++result.stats.dropped_duplicate;
      continue;
    }
    seen.push_back(key);
    result.edges.push_back(e);
    ++result.stats.snapped;
  }
  return result;
}

double CornerLineNoisePx(const std::vector<LineSegment>& segments,
                         const std::vector<ViewPoint>& points, double snap_px) {
  std::vector<double> d;
  for (const LineSegment& s : segments) {
    const Eigen::Vector2d a(s.x0, s.y0), b(s.x1, s.y1);
    const double len = (b - a).norm();
    if (!(len > 0)) continue;
    const Eigen::Vector2d u = (b - a) / len, n(-u.y(), u.x());
    for (const ViewPoint& p : points) {
      const Eigen::Vector2d x(p.x, p.y);
      if ((x - a).norm() <= snap_px || (x - b).norm() <= snap_px)
        d.push_back(std::abs(n.dot(x - a)));
    }
  }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return 1.4826 * d[d.size() / 2];
}

ChainResult ChainSegmentsThroughPoints(const std::vector<LineSegment>& segments,
                                       const std::vector<ViewPoint>& points, double distance_px,
                                       double end_px, const std::vector<ViewEdge>& existing) {
  ChainResult out;
  std::set<std::pair<PointId, PointId>> have;
  for (const ViewEdge& e : existing)
    have.insert({std::min(e.a, e.b), std::max(e.a, e.b)});
  // Points sorted by x: a segment scans only the slab its x range covers.
  std::vector<size_t> by_x(points.size());
  for (size_t i = 0; i < by_x.size(); ++i)
    by_x[i] = i;
  std::sort(by_x.begin(), by_x.end(), [&](size_t a, size_t b) {
    return points[a].x < points[b].x || (points[a].x == points[b].x && points[a].id < points[b].id);
  });
  std::vector<std::pair<double, PointId>> on;
  for (const LineSegment& s : segments) {
    const Eigen::Vector2d a(s.x0, s.y0), b(s.x1, s.y1);
    const double len = (b - a).norm();
    if (!(len > 0)) continue;
    const Eigen::Vector2d u = (b - a) / len, n(-u.y(), u.x());
    const double margin = std::max(end_px, distance_px);
    const double x_lo = std::min(a.x(), b.x()) - margin, x_hi = std::max(a.x(), b.x()) + margin;
    on.clear();
    auto it = std::lower_bound(by_x.begin(), by_x.end(), x_lo,
                               [&](size_t i, double v) { return points[i].x < v; });
    for (; it != by_x.end() && points[*it].x <= x_hi; ++it) {
      const ViewPoint& p = points[*it];
      const Eigen::Vector2d x(p.x, p.y);
      const double t = u.dot(x - a);
      if (std::abs(n.dot(x - a)) <= distance_px && t >= -end_px && t <= len + end_px)
        on.push_back({t, p.id});
    }
    if (on.size() < 2) continue;
    ++out.chained;
    std::sort(on.begin(), on.end());
    for (size_t i = 0; i + 1 < on.size(); ++i) {
      const std::pair<PointId, PointId> key{std::min(on[i].second, on[i + 1].second),
                                            std::max(on[i].second, on[i + 1].second)};
      if (key.first == key.second || !have.insert(key).second) continue;
      out.edges.push_back({key.first, key.second});
    }
  }
  return out;
}

ImportedScene ReadVggDirectory(const fs::path& dir, const ImportOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string() +
                     ": not a directory (expected a VGG multi-view data set with "
                     "images/ and 2D/)");
  if (!std::isfinite(options.snap_tolerance_px) || options.snap_tolerance_px < 0)
    throw InputError("snap tolerance " + Fmt(options.snap_tolerance_px) +
                     " px is not accepted (accepted: a finite number >= 0)");
  // The usual layout has 2D/ and images/; a flat directory holding both is accepted too.
  const fs::path dir_2d = fs::is_directory(dir / "2D", ec) ? dir / "2D" : dir;
  const fs::path dir_images = fs::is_directory(dir / "images", ec) ? dir / "images" : dir;
  const std::vector<fs::path> files_2d = ListFiles(dir_2d);

  ImportedScene out;
  ImportReport& report = out.report;
  report.dir = dir;
  report.snap_tolerance_px = options.snap_tolerance_px;

  std::vector<ViewFiles> views;
  for (const auto& f : files_2d) {
    const std::string name = f.filename().string();
    if (name.size() > kCornersSuffix.size() && EndsWith(name, kCornersSuffix))
      views.push_back({f, {}, {}, name.substr(0, name.size() - kCornersSuffix.size())});
  }
  if (views.size() < 2)
    throw InputError(dir_2d.string() + ": found " + std::to_string(views.size()) +
                     " per-view corner file" + (views.size() == 1 ? "" : "s") +
                     " (*.corners); a scene needs at least two views (accepted: 2D/001.corners, "
                     "2D/002.corners, ... or with a dataset prefix, 2D/house.000.corners, ...)");
  const auto nview_corners = FindOne(files_2d, kNviewCorners, dir_2d);
  if (!nview_corners)
    throw InputError(dir_2d.string() +
                     ": no nview-corners file (the corner matches across "
                     "views; accepted names: nview-corners or <prefix>.nview-corners)");
  const auto nview_lines = FindOne(files_2d, kNviewLines, dir_2d);
  for (auto& v : views) {
    const fs::path lines = v.corners.parent_path() / (v.stem + ".lines");
    if (fs::is_regular_file(lines, ec)) v.lines = lines;
  }

  // Images.
  std::vector<fs::path> images;
  for (const auto& f : ListFiles(dir_images)) {
    const std::string ext = AsciiLower(f.extension().string());
    if (std::find(std::begin(kImageExtensions), std::end(kImageExtensions), ext) !=
        std::end(kImageExtensions))
      images.push_back(f);
  }
  MatchImages(views, images, dir_images, &report.unused_images);

  // Per-view corners and their images.
  const size_t n = views.size();
  std::vector<NumberTable> corners(n);
  Scene& scene = out.scene;
  scene.views.resize(n);
  report.views.resize(n);
  for (size_t v = 0; v < n; ++v) {
    corners[v] = ReadNumberTable(views[v].corners, 2, "x y");
    cv::Mat pixels = CheckImage(views[v].image, v, options.max_image_pixels);
    const cv::Size size = pixels.size();
    if (options.keep_pixels) scene.views[v].pixels = std::move(pixels);
    const double tol = kPointOutsideTolerancePx;
    const double lo = -0.5 - tol, xmax = size.width - 0.5 + tol, ymax = size.height - 0.5 + tol;
    for (size_t r = 0; r < corners[v].rows.size(); ++r) {
      const double x = corners[v].rows[r][0], y = corners[v].rows[r][1];
      if (x < lo || x > xmax || y < lo || y > ymax)
        throw InputError(views[v].corners.string() + ":" +
                         std::to_string(corners[v].line_numbers[r]) + ": corner " +
                         std::to_string(r) + " at (" + Fmt(x) + ", " + Fmt(y) + ") is outside " +
                         views[v].image.string() + ", which is " + std::to_string(size.width) +
                         "x" + std::to_string(size.height) + " (accepted: x in [" + Fmt(lo) + ", " +
                         Fmt(xmax) + "], y in [" + Fmt(lo) + ", " + Fmt(ymax) +
                         "], top-left pixel centre at (0, 0)); is it the right image?");
    }
    std::string ext = AsciiLower(views[v].image.extension().string());
    if (ext == ".jpeg") ext = ".jpg";
    char name[32];
    std::snprintf(name, sizeof(name), "%03zu", v);
    scene.views[v].image = name + ext;
    scene.views[v].width = size.width;
    scene.views[v].height = size.height;
    out.image_sources.push_back(views[v].image);
    ViewReport& vr = report.views[v];
    vr.corners_file = views[v].corners;
    vr.image_file = views[v].image;
    vr.lines_file = views[v].lines;
    vr.width = size.width;
    vr.height = size.height;
    vr.corners = corners[v].rows.size();
  }

  // Matches: row k is scene point k.
  const MatchTable matches = ReadMatchTable(*nview_corners, "corner");
  report.nview_corners = *nview_corners;
  if (matches.rows.empty())
    throw InputError(nview_corners->string() + ": no rows (expected one row per scene point, " +
                     std::to_string(n) + " columns: one per view)");
  if (matches.columns != n) {
    std::string list;
    for (size_t v = 0; v < n; ++v)
      list += (v ? ", " : "") + std::to_string(v) + ": " + views[v].corners.filename().string();
    throw InputError(nview_corners->string() + ":" + std::to_string(matches.line_numbers[0]) +
                     ": " + std::to_string(matches.columns) + " columns, but " + std::to_string(n) +
                     " views were found (" + list +
                     "); accepted: one column per view, in that "
                     "order (the README's column count is not used)");
  }
  report.ids = matches.rows.size();
  report.points_by_views.assign(n + 1, 0);
  // row_of_corner[v][i]: the nview-corners row that uses corner i of view v, or -1.
  std::vector<std::vector<std::int64_t>> row_of_corner;
  for (const auto& c : corners)
    row_of_corner.emplace_back(c.rows.size(), -1);
  for (size_t k = 0; k < matches.rows.size(); ++k) {
    size_t seen = 0;
    for (size_t v = 0; v < n; ++v) {
      const auto& idx = matches.rows[k][v];
      if (!idx) continue;
      const std::string at = nview_corners->string() + ":" +
                             std::to_string(matches.line_numbers[k]) + ": column " +
                             std::to_string(v + 1) + " (view " + std::to_string(v) + ", " +
                             views[v].corners.filename().string() + ")";
      const size_t count = corners[v].rows.size();
      if (static_cast<std::uint64_t>(*idx) >= count)
        throw InputError(at + ": corner index " + std::to_string(*idx) +
                         " is out of range: " + views[v].corners.string() + " has " +
                         std::to_string(count) + " corners (accepted: 0.." +
                         (count ? std::to_string(count - 1) : std::string("none")) + ", or *)");
      std::int64_t& owner = row_of_corner[v][static_cast<size_t>(*idx)];
      if (owner >= 0)
        throw InputError(at + ": corner " + std::to_string(*idx) + " is already scene point " +
                         std::to_string(owner) + " (line " +
                         std::to_string(matches.line_numbers[static_cast<size_t>(owner)]) +
                         "); a corner can be one scene point only");
      owner = static_cast<std::int64_t>(k);
      const auto& xy = corners[v].rows[static_cast<size_t>(*idx)];
      scene.views[v].points.push_back({static_cast<PointId>(k), xy[0], xy[1]});
      ++seen;
    }
    ++report.points_by_views[seen];
  }

  out.unmatched_corners.resize(n);
  for (size_t v = 0; v < n; ++v)
    for (size_t i = 0; i < corners[v].rows.size(); ++i)
      if (row_of_corner[v][i] < 0)
        out.unmatched_corners[v].push_back(
            {static_cast<PointId>(i), corners[v].rows[i][0], corners[v].rows[i][1]});
  // Kept in the scene too (view field "unmatched_corners"): candidates for the guided matching a
  // request's pipeline runs among the views it uses (core/pipeline SceneSubsetCache).
  for (size_t v = 0; v < n; ++v) {
    if (out.unmatched_corners[v].empty()) continue;
    nlohmann::json corners_json = nlohmann::json::array();
    for (const ViewPoint& p : out.unmatched_corners[v])
      corners_json.push_back({p.x, p.y});
    scene.views[v].extra["unmatched_corners"] = std::move(corners_json);
  }

  // Edges from each view's line segments.
  std::vector<SnapResult> snaps(n);
  std::vector<size_t> segment_counts(n, 0);
  for (size_t v = 0; v < n; ++v) {
    report.views[v].points = scene.views[v].points.size();
    if (views[v].lines.empty()) continue;
    const NumberTable lines = ReadNumberTable(views[v].lines, 4, "x0 y0 x1 y1");
    std::vector<LineSegment> segments;
    segments.reserve(lines.rows.size());
    for (const auto& r : lines.rows)
      segments.push_back({r[0], r[1], r[2], r[3]});
    segment_counts[v] = segments.size();
    snaps[v] = SnapSegmentsToPoints(segments, scene.views[v].points, options.snap_tolerance_px);
    scene.views[v].edges = snaps[v].edges;
    if (options.chain_lines) {
      const double noise =
          CornerLineNoisePx(segments, scene.views[v].points, options.snap_tolerance_px);
      const double distance = std::min(
          options.snap_tolerance_px, std::max(options.chain_min_px, options.chain_sigmas * noise));
      const ChainResult chain = ChainSegmentsThroughPoints(
          segments, scene.views[v].points, distance, options.snap_tolerance_px, snaps[v].edges);
      scene.views[v].edges.insert(scene.views[v].edges.end(), chain.edges.begin(),
                                  chain.edges.end());
      snaps[v].stats.chained = chain.chained;
      snaps[v].stats.chain_edges = chain.edges.size();
    }
    report.views[v].snap = snaps[v].stats;
    report.snap += snaps[v].stats;
  }

  // Line matches: validated, then only reported.
  if (nview_lines) {
    const MatchTable lm = ReadMatchTable(*nview_lines, "line");
    LineMatchReport& r = report.line_matches;
    r.file = *nview_lines;
    r.rows = lm.rows.size();
    if (!lm.rows.empty() && lm.columns != n)
      throw InputError(nview_lines->string() + ":" + std::to_string(lm.line_numbers[0]) + ": " +
                       std::to_string(lm.columns) + " columns, but " + std::to_string(n) +
                       " views were found (accepted: one column per view, like nview-corners)");
    for (size_t k = 0; k < lm.rows.size(); ++k) {
      std::vector<ViewEdge> pairs;
      for (size_t v = 0; v < n; ++v) {
        const auto& idx = lm.rows[k][v];
        if (!idx) continue;
        if (static_cast<std::uint64_t>(*idx) >= segment_counts[v])
          throw InputError(
              nview_lines->string() + ":" + std::to_string(lm.line_numbers[k]) + ": column " +
              std::to_string(v + 1) + " (view " + std::to_string(v) + "): line index " +
              std::to_string(*idx) + " is out of range: " +
              (views[v].lines.empty()
                   ? "view " + std::to_string(v) + " has no " + views[v].stem + ".lines file"
                   : views[v].lines.string() + " has " + std::to_string(segment_counts[v]) +
                         " segments") +
              " (accepted: a 0-based row of that view's .lines file, or *)");
        if (const auto& e = snaps[v].per_segment[static_cast<size_t>(*idx)]) pairs.push_back(*e);
      }
      if (pairs.size() < 2) continue;
      ++r.snapped_in_two_or_more;
      const bool same = std::all_of(pairs.begin(), pairs.end(), [&](const ViewEdge& e) {
        return e.a == pairs[0].a && e.b == pairs[0].b;
      });
      ++(same ? r.agree : r.disagree);
    }
  }

  scene.name =
      options.name.empty() ? fs::weakly_canonical(dir, ec).filename().string() : options.name;
  if (scene.name.empty()) scene.name = dir.filename().string();
  // Provenance, kept by the loader as an uninterpreted field.
  nlohmann::json src_views = nlohmann::json::array();
  for (size_t v = 0; v < n; ++v) {
    nlohmann::json jv = {{"corners", RelativeName(views[v].corners, dir)},
                         {"image", RelativeName(views[v].image, dir)}};
    if (!views[v].lines.empty()) jv["lines"] = RelativeName(views[v].lines, dir);
    src_views.push_back(std::move(jv));
  }
  scene.extra["imported_from"] = {{"format", "vgg"},
                                  {"nview_corners", RelativeName(*nview_corners, dir)},
                                  {"snap_tolerance_px", options.snap_tolerance_px},
                                  {"views", std::move(src_views)}};
  return out;
}

std::string FormatImportReport(const ImportReport& r) {
  std::ostringstream s;
  const fs::path& d = r.dir;
  s << r.views.size() << " views from " << d.string() << ":\n";
  for (size_t v = 0; v < r.views.size(); ++v) {
    const ViewReport& vr = r.views[v];
    s << "  view " << v << ": " << RelativeName(vr.image_file, d) << " " << vr.width << "x"
      << vr.height << ", " << vr.points << " points (of " << vr.corners << " corners in "
      << RelativeName(vr.corners_file, d) << "), ";
    if (vr.lines_file.empty()) {
      s << "no .lines file, 0 edges\n";
    } else {
      s << vr.snap.snapped << " edges from " << vr.snap.segments << " segments in "
        << RelativeName(vr.lines_file, d) << " (dropped " << vr.snap.dropped() << ": "
        << vr.snap.dropped_unsnapped << " unsnapped, " << vr.snap.dropped_same_point
        << " on one point, " << vr.snap.dropped_duplicate << " duplicates)\n";
    }
  }
  s << "points: " << r.ids << " ids (rows of " << RelativeName(r.nview_corners, d) << ")";
  size_t three_plus = 0;
  for (size_t k = 3; k < r.points_by_views.size(); ++k)
    three_plus += r.points_by_views[k];
  auto count = [&](size_t k) { return k < r.points_by_views.size() ? r.points_by_views[k] : 0; };
  s << ": " << count(2) << " seen in 2 views, " << three_plus << " in 3+ views";
  if (count(1)) s << ", " << count(1) << " in only 1 view";
  if (count(0)) s << ", " << count(0) << " in none (id unused)";
  s << "\n";
  s << "edges: " << r.snap.snapped << " snapped, " << r.snap.dropped() << " dropped of "
    << r.snap.segments << " segments (endpoints within " << FormatValue(r.snap_tolerance_px)
    << " px of two different tracked corners; dropped: " << r.snap.dropped_unsnapped
    << " unsnapped, " << r.snap.dropped_same_point << " on one point, " << r.snap.dropped_duplicate
    << " duplicates)\n";
  if (r.snap.chained > 0)
    s << "line chains: " << r.snap.chained
      << " segments pass through two or more tracked corners: " << r.snap.chain_edges
      << " more edges between consecutive ones\n";
  if (!r.line_matches.file.empty()) {
    const LineMatchReport& lm = r.line_matches;
    s << "line matches: " << lm.rows << " rows in " << RelativeName(lm.file, d) << "; "
      << lm.snapped_in_two_or_more << " snapped in 2+ views, " << lm.agree
      << " to the same point pair, " << lm.disagree << " to different pairs (report only)\n";
  }
  if (!r.unused_images.empty()) {
    s << "unused images:";
    for (const auto& f : r.unused_images)
      s << " " << RelativeName(f, d);
    s << "\n";
  }
  return s.str();
}

}  // namespace sv::vgg
