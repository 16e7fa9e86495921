#include "core/synth/vgg_fixture.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "core/codec/image_file.h"
#include "core/synth/random.h"
#include "core/util/fs.h"

namespace sv::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string Num(double v) {
  return Fmt("%18.10e", v);
}

std::string Index3(int i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%03d", i);
  return buf;
}

// Seeded Fisher-Yates shuffle of 0..n-1.
std::vector<size_t> Permutation(size_t n, std::uint64_t key, bool shuffle) {
  std::vector<size_t> p(n);
  for (size_t i = 0; i < n; ++i)
    p[i] = i;
  if (!shuffle) return p;
  HashRng rng(key);
  for (size_t i = n; i > 1; --i) {
    const size_t j = static_cast<size_t>(rng.Next() % i);
    std::swap(p[i - 1], p[j]);
  }
  return p;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  WriteFileAtomic(path, text);
}

void WriteMatches(const std::filesystem::path& path,
                  const std::vector<std::vector<long long>>& rows) {
  std::ostringstream out;
  for (const auto& row : rows) {
    for (long long v : row)
      out << (v < 0 ? std::string("       *") : Fmt("%8.0f", double(v)));
    out << "\n";
  }
  WriteText(path, out.str());
}

// A segment of one view's .lines file.
struct Segment {
  Vector2d a, b;
  size_t match_row = 0;  // Row of nview-lines.
};

}  // namespace

VggFixture WriteVggFixture(const SynthScene& synth, const std::filesystem::path& dir,
                           const VggFixtureOptions& o) {
  const size_t n = synth.views.size();
  const World& world = synth.world;
  VggFixture fx;
  const std::string p = o.prefix.empty() ? "" : o.prefix + ".";
  for (size_t v = 0; v < n; ++v)
    fx.stems.push_back(p + Index3(o.first_index + static_cast<int>(v)));
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "2D");
  std::filesystem::create_directories(dir / "3D");

  // nview-corners rows.
  std::map<PointId, int> views_seeing;
  for (const GroundTruthView& gv : synth.views)
    for (const ViewPoint& pt : gv.points)
      ++views_seeing[pt.id];
  std::map<PointId, size_t> row_of;
  for (size_t id = 0; id < world.points.size(); ++id) {
    const PointId pid = static_cast<PointId>(id);
    if (views_seeing[pid] < o.min_views_per_row) continue;
    row_of[pid] = fx.row_point_id.size();
    fx.row_point_id.push_back(pid);
  }
  std::vector<std::vector<long long>> corner_rows(fx.row_point_id.size(),
                                                  std::vector<long long>(n, -1));

  // nview-lines rows: one per (world edge, decoy?) seen in at least one view.
  std::map<std::pair<size_t, bool>, size_t> line_row_of;
  std::vector<std::pair<size_t, bool>> line_rows;
  std::map<std::pair<PointId, PointId>, size_t> edge_index;
  for (size_t e = 0; e < world.edges.size(); ++e)
    edge_index[{world.edges[e].a, world.edges[e].b}] = e;
  std::vector<std::vector<Segment>> segments(n);

  fx.expected.name = "synthetic-" + world.name;
  fx.corner_point_id.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const GroundTruthView& gv = synth.views[v];
    const std::string& stem = fx.stems[v];
    // Images.
    if (o.image_format == VggImageFormat::kPgm) {
      if (gv.render.image.empty())
        throw std::invalid_argument("WriteVggFixture: view " + gv.name + " was not rendered");
      cv::Mat grey;
      cv::cvtColor(gv.render.image, grey, cv::COLOR_BGR2GRAY);
      const auto bytes = codec::EncodeImageFile(grey, ".pgm");
      WriteFileAtomic(dir / "images" / (stem + ".pgm"),
                      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    } else {
      if (gv.render.image.empty())
        throw std::invalid_argument("WriteVggFixture: view " + gv.name + " was not rendered");
      const auto bytes = codec::EncodeImageFile(gv.render.image, ".png");
      WriteFileAtomic(dir / "images" / (stem + ".png"),
                      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    }
    // Corners, shuffled.
    const std::vector<size_t> perm =
        Permutation(gv.points.size(), HashCombine(o.seed, 1000 + v), o.shuffle_corners);
    std::ostringstream corners;
    std::map<PointId, Vector2d> pos;
    SceneView ev;
    ev.image = "images/" + stem + (o.image_format == VggImageFormat::kPgm ? ".pgm" : ".png");
    ev.width = gv.camera.width;
    ev.height = gv.camera.height;
    for (size_t r = 0; r < perm.size(); ++r) {
      const ViewPoint& pt = gv.points[perm[r]];
      corners << Num(pt.x) << Num(pt.y) << "\n";
      fx.corner_point_id[v].push_back(pt.id);
      pos[pt.id] = Vector2d(pt.x, pt.y);
      const auto it = row_of.find(pt.id);
      if (it != row_of.end()) corner_rows[it->second][v] = static_cast<long long>(r);
    }
    for (const ViewPoint& pt : gv.points) {
      const auto it = row_of.find(pt.id);
      if (it != row_of.end()) ev.points.push_back({static_cast<PointId>(it->second), pt.x, pt.y});
    }
    WriteText(dir / "2D" / (stem + ".corners"), corners.str());
    // Lines: the visible edges, plus decoys.
    for (const ViewEdge& e : gv.edges) {
      const size_t ei = edge_index.at({e.a, e.b});
      auto row = [&](bool decoy) {
        const auto key = std::make_pair(ei, decoy);
        auto it = line_row_of.find(key);
        if (it == line_row_of.end()) {
          it = line_row_of.emplace(key, line_rows.size()).first;
          line_rows.push_back(key);
        }
        return it->second;
      };
      const Vector2d a = pos.at(e.a), b = pos.at(e.b);
      segments[v].push_back({a, b, row(false)});
      if (row_of.count(e.a) && row_of.count(e.b))
        ev.edges.push_back(
            {static_cast<PointId>(row_of.at(e.a)), static_cast<PointId>(row_of.at(e.b))});
      if (o.decoy_every > 0 && ei % static_cast<size_t>(o.decoy_every) == 0 &&
          (b - a).norm() >= 40.0) {
        const Vector2d da = a + 0.3 * (b - a), db = a + 0.7 * (b - a);
        // Keep decoys that no reasonable snap tolerance can attach to a corner.
        bool far = true;
        for (const auto& [id, x] : pos)
          if ((x - da).norm() < 8.0 || (x - db).norm() < 8.0) far = false;
        if (far) {
          segments[v].push_back({da, db, row(true)});
          ++fx.decoy_lines;
        }
      }
    }
    for (ViewEdge& e : ev.edges)
      if (e.a > e.b) std::swap(e.a, e.b);
    fx.expected.views.push_back(std::move(ev));
    // P.
    std::ostringstream P;
    const Matrix34d Pm = gv.camera.P();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c)
        P << Fmt("%25.16e", Pm(r, c));
      P << "\n";
    }
    WriteText(dir / "2D" / (stem + ".P"), P.str());
  }

  // .lines files (shuffled) and nview-lines.
  std::vector<std::vector<long long>> match_lines(line_rows.size(), std::vector<long long>(n, -1));
  for (size_t v = 0; v < n; ++v) {
    const std::vector<size_t> perm =
        Permutation(segments[v].size(), HashCombine(o.seed, 2000 + v), o.shuffle_corners);
    std::ostringstream lines;
    for (size_t r = 0; r < perm.size(); ++r) {
      const Segment& s = segments[v][perm[r]];
      lines << Num(s.a.x()) << Num(s.a.y()) << Num(s.b.x()) << Num(s.b.y());
      for (int c = 0; c < o.extra_line_columns; ++c)
        lines << Fmt("%8.0f", double(c % 2));
      lines << "\n";
      match_lines[s.match_row][v] = static_cast<long long>(r);
      ++fx.lines;
    }
    WriteText(dir / "2D" / (fx.stems[v] + ".lines"), lines.str());
  }
  WriteMatches(dir / "2D" / (p + "nview-corners"), corner_rows);
  WriteMatches(dir / "2D" / (p + "nview-lines"), match_lines);

  std::ostringstream p3d, l3d;
  for (PointId id : fx.row_point_id) {
    const Vector3d& X = world.points[static_cast<size_t>(id)];
    p3d << Num(X.x()) << Num(X.y()) << Num(X.z()) << "\n";
  }
  for (const auto& [ei, decoy] : line_rows) {
    const Vector3d& A = world.points[static_cast<size_t>(world.edges[ei].a)];
    const Vector3d& B = world.points[static_cast<size_t>(world.edges[ei].b)];
    const Vector3d a = decoy ? Vector3d(A + 0.3 * (B - A)) : A;
    const Vector3d b = decoy ? Vector3d(A + 0.7 * (B - A)) : B;
    l3d << Num(a.x()) << Num(a.y()) << Num(a.z()) << Num(b.x()) << Num(b.y()) << Num(b.z()) << "\n";
  }
  WriteText(dir / "3D" / (p + "p3d"), p3d.str());
  WriteText(dir / "3D" / (p + "l3d"), l3d.str());

  if (o.write_readme) {
    WriteText(dir / "2D" / "README-2D",
              "                 2D geometry and matches (synthetic, sparseview)\n"
              "                 ---------------------------------------------\n\n"
              "Files:\n"
              "  ###.corners   corners: ASCII x y, one per line\n"
              "  ###.lines     line segments: ASCII x0 y0 x1 y1, one per line\n"
              "  nview-corners corner matches\n"
              "  nview-lines   line matches\n\n"
              "  Image frame: the top-left pixel has coordinates (0,0), first axis to the\n"
              "  right, second axis down.\n\n"
              "Match format: each row is one 3D feature (p3d / l3d) and holds one integer per\n"
              "view: the 0-based row of that view's file, or * where it is not seen, e.g.\n"
              "        134  *    132  131  *    *    *    *    *    *    *    *\n");
  }
  return fx;
}

}  // namespace sv::synth
