#include "core/synth/world.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "core/synth/random.h"
#include "core/util/error.h"

namespace sv::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Fixed Lambertian shading (view-independent, so every view agrees): a facet facing the sun is
// up to kAmbient + kDiffuse as bright as its texture, one facing away kAmbient.
constexpr double kAmbient = 0.62;
constexpr double kDiffuse = 0.45;

std::string Str(const Vector3d& X) {
  return "(" + FormatValue(X.x()) + ", " + FormatValue(X.y()) + ", " + FormatValue(X.z()) + ")";
}

double Cross2(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Checks that `uv` is a strictly convex counter-clockwise polygon.
bool IsConvexCcw(const std::vector<Vector2d>& uv) {
  const size_t n = uv.size();
  for (size_t i = 0; i < n; ++i) {
    const Vector2d& a = uv[i];
    const Vector2d& b = uv[(i + 1) % n];
    const Vector2d& c = uv[(i + 2) % n];
    if (Cross2(b - a, c - b) <= 1e-9) return false;
  }
  return true;
}

// Is `p` inside the convex ccw polygon `uv` by at least `margin`?
bool InsideConvex(const std::vector<Vector2d>& uv, const Vector2d& p, double margin) {
  for (size_t i = 0; i < uv.size(); ++i) {
    const Vector2d e = uv[(i + 1) % uv.size()] - uv[i];
    if (Cross2(e, p - uv[i]) / e.norm() < margin) return false;
  }
  return true;
}

}  // namespace

const char* PresetName(Preset preset) {
  switch (preset) {
    case Preset::kHouse:
      return "house";
    case Preset::kHouseOccluded:
      return "house-occluded";
    case Preset::kPlanar:
      return "planar";
    case Preset::kRotation:
      return "rotation";
  }
  return "?";
}

Preset ParsePreset(const std::string& name) {
  for (Preset p : {Preset::kHouse, Preset::kHouseOccluded, Preset::kPlanar, Preset::kRotation})
    if (name == PresetName(p)) return p;
  throw InputError("preset: unknown synthetic scene preset \"" + name +
                       "\" (accepted: house, house-occluded, planar, rotation)",
                   "preset");
}

WorldBuilder::WorldBuilder(std::string name) {
  world_.name = std::move(name);
}

int WorldBuilder::AddPoint(const Vector3d& X, const std::string& label) {
  if (!X.allFinite()) throw std::invalid_argument("WorldBuilder: non-finite point " + Str(X));
  for (size_t i = 0; i < world_.points.size(); ++i)
    if (world_.points[i] == X) return static_cast<int>(i);
  world_.points.push_back(X);
  world_.point_labels.push_back(label);
  return static_cast<int>(world_.points.size()) - 1;
}

int WorldBuilder::AddSolid(const std::string& name) {
  world_.solids.push_back(name);
  return static_cast<int>(world_.solids.size()) - 1;
}

int WorldBuilder::AddFacet(const std::string& name, const std::vector<Vector3d>& corners,
                           const Texture& texture, int solid) {
  const size_t n = corners.size();
  if (n < 3) throw std::invalid_argument("facet " + name + ": fewer than three corners");
  // Newell's method: robust normal of a (nearly) planar polygon, oriented by its winding.
  Vector3d normal = Vector3d::Zero();
  Vector3d centroid = Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Vector3d& a = corners[i];
    const Vector3d& b = corners[(i + 1) % n];
    normal += Vector3d((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                       (a.x() - b.x()) * (a.y() + b.y()));
    centroid += a / static_cast<double>(n);
  }
  if (normal.norm() < 1e-12) throw std::invalid_argument("facet " + name + ": zero area");
  Facet f;
  f.name = name;
  f.normal = normal.normalized();
  f.offset = f.normal.dot(centroid);
  for (const Vector3d& X : corners)
    if (std::abs(f.SignedDistance(X)) > 1e-9)
      throw std::invalid_argument("facet " + name + ": corner " + Str(X) + " is off the plane");
  // Texture frame: u horizontal (to the right seen from the front), v up the facet; horizontal
  // facets use world x and y.
  Vector3d u = Vector3d::UnitZ().cross(f.normal);
  if (u.norm() < 1e-6) u = Vector3d(f.normal.z() > 0 ? 1.0 : -1.0, 0.0, 0.0);
  f.u_axis = u.normalized();
  f.v_axis = f.normal.cross(f.u_axis);
  f.origin = corners[0];
  double umin = 1e300, vmin = 1e300;
  for (const Vector3d& X : corners) {
    const Vector2d uv = f.ToUv(X);
    umin = std::min(umin, uv.x());
    vmin = std::min(vmin, uv.y());
  }
  f.origin = f.FromUv(umin, vmin);
  f.origin -= f.normal * f.SignedDistance(f.origin);
  std::vector<Vector2d> uv;
  for (const Vector3d& X : corners)
    uv.push_back(f.ToUv(X));
  if (!IsConvexCcw(uv))
    throw std::invalid_argument("facet " + name + ": not a strictly convex polygon");
  for (size_t i = 0; i < n; ++i)
    f.corners.push_back(AddPoint(corners[i], name + "[" + std::to_string(i) + "]"));
  f.texture = texture;
  f.solid = solid;
  world_.facets.push_back(std::move(f));
  return static_cast<int>(world_.facets.size()) - 1;
}

void WorldBuilder::AddDecal(int facet, const std::string& name, double u0, double v0, double u1,
                            double v1, const Texture& texture) {
  Facet& f = world_.facets.at(static_cast<size_t>(facet));
  std::vector<Vector2d> poly;
  for (int c : f.corners)
    poly.push_back(f.ToUv(world_.points[static_cast<size_t>(c)]));
  const std::vector<Vector2d> rect = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
  if (!(u1 > u0 && v1 > v0)) throw std::invalid_argument("decal " + name + ": empty rectangle");
  for (const Vector2d& p : rect)
    if (!InsideConvex(poly, p, 0.05))
      throw std::invalid_argument("decal " + f.name + "/" + name + " leaves its facet");
  Decal d;
  d.name = name;
  d.texture = texture;
  for (size_t i = 0; i < rect.size(); ++i) {
    // Points are built from the facet frame, so they lie on the facet's plane to rounding.
    Vector3d X = f.FromUv(rect[i].x(), rect[i].y());
    d.corners.push_back(AddPoint(X, f.name + "/" + name + "[" + std::to_string(i) + "]"));
  }
  world_.facets[static_cast<size_t>(facet)].decals.push_back(std::move(d));
}

std::vector<int> WorldBuilder::AddBuilding(const Building& b) {
  const int solid = AddSolid(b.name);
  const double h = b.wall_height, r = b.roof_height;
  const double x0 = b.x0, x1 = b.x1, y0 = b.y0, y1 = b.y1;
  const double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
  using V = Vector3d;
  std::vector<int> ids;
  const bool gable_x = r > 0 && b.ridge_along_x;   // gables on the left and right walls
  const bool gable_y = r > 0 && !b.ridge_along_x;  // gables on the front and back walls
  auto wall = [&](const std::string& side, std::vector<V> c) {
    ids.push_back(AddFacet(b.name + "." + side, c, b.walls, solid));
  };
  if (gable_y)
    wall("front", {V(x0, y0, 0), V(x1, y0, 0), V(x1, y0, h), V(xm, y0, h + r), V(x0, y0, h)});
  else
    wall("front", {V(x0, y0, 0), V(x1, y0, 0), V(x1, y0, h), V(x0, y0, h)});
  if (gable_x)
    wall("right", {V(x1, y0, 0), V(x1, y1, 0), V(x1, y1, h), V(x1, ym, h + r), V(x1, y0, h)});
  else
    wall("right", {V(x1, y0, 0), V(x1, y1, 0), V(x1, y1, h), V(x1, y0, h)});
  if (gable_y)
    wall("back", {V(x1, y1, 0), V(x0, y1, 0), V(x0, y1, h), V(xm, y1, h + r), V(x1, y1, h)});
  else
    wall("back", {V(x1, y1, 0), V(x0, y1, 0), V(x0, y1, h), V(x1, y1, h)});
  if (gable_x)
    wall("left", {V(x0, y1, 0), V(x0, y0, 0), V(x0, y0, h), V(x0, ym, h + r), V(x0, y1, h)});
  else
    wall("left", {V(x0, y1, 0), V(x0, y0, 0), V(x0, y0, h), V(x0, y1, h)});
  const std::string n = b.name;
  if (r <= 0) {
    ids.push_back(AddFacet(n + ".top", {V(x0, y0, h), V(x1, y0, h), V(x1, y1, h), V(x0, y1, h)},
                           b.roof, solid));
  } else if (gable_x) {
    ids.push_back(AddFacet(n + ".roof_front",
                           {V(x0, y0, h), V(x1, y0, h), V(x1, ym, h + r), V(x0, ym, h + r)}, b.roof,
                           solid));
    ids.push_back(AddFacet(n + ".roof_back",
                           {V(x1, y1, h), V(x0, y1, h), V(x0, ym, h + r), V(x1, ym, h + r)}, b.roof,
                           solid));
  } else {
    ids.push_back(AddFacet(n + ".roof_right",
                           {V(x1, y0, h), V(x1, y1, h), V(xm, y1, h + r), V(xm, y0, h + r)}, b.roof,
                           solid));
    ids.push_back(AddFacet(n + ".roof_left",
                           {V(x0, y1, h), V(x0, y0, h), V(xm, y0, h + r), V(xm, y1, h + r)}, b.roof,
                           solid));
  }
  return ids;
}

void WorldBuilder::SetLookAt(const Vector3d& target) {
  world_.look_at = target;
}

World WorldBuilder::Finish() {
  std::set<std::pair<int, int>> edges;
  auto add_polygon = [&](const std::vector<int>& c) {
    for (size_t i = 0; i < c.size(); ++i) {
      const int a = c[i], b = c[(i + 1) % c.size()];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  };
  double radius = 0.0;
  for (const Facet& f : world_.facets) {
    add_polygon(f.corners);
    for (const Decal& d : f.decals)
      add_polygon(d.corners);
    if (f.solid < 0) continue;
    for (int c : f.corners)
      radius = std::max(radius, (world_.points[static_cast<size_t>(c)] - world_.look_at).norm());
  }
  world_.edges.clear();
  for (const auto& [a, b] : edges)
    world_.edges.push_back({a, b});
  const Vector3d light = world_.light_dir.normalized();
  for (Facet& f : world_.facets)
    f.brightness = kAmbient + kDiffuse * std::max(0.0, f.normal.dot(light));
  if (radius == 0.0) {
    for (const Vector3d& X : world_.points)
      radius = std::max(radius, (X - world_.look_at).norm());
  }
  world_.radius = radius;
  return world_;
}

namespace {

// --- Texture palette (BGR). Distinct hues per facet type. ---------------------------------

Texture Bricks() {
  Texture t;
  t.kind = TextureKind::kBrick;
  t.base = {62, 88, 168};      // red brick
  t.accent = {150, 160, 168};  // light mortar
  t.cell_w_m = 0.56;
  t.cell_h_m = 0.28;
  t.joint_m = 0.045;
  t.variation = 0.10;
  t.noise_wavelength_m = 2.0;
  t.noise_amplitude = 0.08;
  t.seed = 11;
  return t;
}

Texture Plaster(cv::Vec3f colour, std::uint32_t seed) {
  Texture t;
  t.kind = TextureKind::kFlat;
  t.base = colour;
  t.noise_wavelength_m = 1.6;
  t.noise_octaves = 3;
  t.noise_amplitude = 0.10;
  t.seed = seed;
  return t;
}

Texture Shingles(cv::Vec3f base, cv::Vec3f gaps, std::uint32_t seed) {
  Texture t;
  t.kind = TextureKind::kShingles;
  t.base = base;
  t.accent = gaps;
  t.cell_w_m = 0.6;
  t.cell_h_m = 0.36;
  t.joint_m = 0.04;
  t.variation = 0.12;
  t.noise_wavelength_m = 2.5;
  t.noise_amplitude = 0.07;
  t.seed = seed;
  return t;
}

Texture Planks(cv::Vec3f base, cv::Vec3f seams, bool vertical, std::uint32_t seed) {
  Texture t;
  t.kind = TextureKind::kPlanks;
  t.base = base;
  t.accent = seams;
  t.cell_h_m = 0.32;
  t.joint_m = 0.04;
  t.variation = 0.08;
  t.noise_wavelength_m = 1.5;
  t.noise_amplitude = 0.06;
  t.rotate90 = vertical;
  t.seed = seed;
  return t;
}

Texture Window(double pane_w, double pane_h) {
  Texture t;
  t.kind = TextureKind::kTiles;
  t.base = {132, 98, 66};      // dark blue glass
  t.accent = {200, 205, 205};  // white frame
  t.cell_w_m = pane_w;
  t.cell_h_m = pane_h;
  t.joint_m = 0.05;
  t.variation = 0.10;
  t.noise_wavelength_m = 0.8;
  t.noise_amplitude = 0.12;
  t.seed = 5;
  return t;
}

Texture Flagstones(cv::Vec3f base, double cell, std::uint32_t seed) {
  Texture t;
  t.kind = TextureKind::kTiles;
  t.base = base;
  t.accent = base * 0.72f;
  t.cell_w_m = cell;
  t.cell_h_m = cell;
  t.joint_m = 0.07;
  t.variation = 0.10;
  t.noise_wavelength_m = 1.5;
  t.noise_amplitude = 0.06;
  t.seed = seed;
  return t;
}

Texture Noise(cv::Vec3f a, cv::Vec3f b, double wavelength, std::uint32_t seed) {
  Texture t;
  t.kind = TextureKind::kNoise;
  t.base = a;
  t.accent = b;
  t.noise_wavelength_m = wavelength;
  t.noise_octaves = 3;
  t.variation = 0.10;
  t.seed = seed;
  return t;
}

// Ground decal from world x/y bounds (the ground's texture frame is x/y shifted).
void GroundDecal(WorldBuilder& wb, int ground, const std::string& name, double x0, double y0,
                 double x1, double y1, const Texture& t) {
  const Facet& g = wb.world().facets[static_cast<size_t>(ground)];
  const Eigen::Vector2d a = g.ToUv(Vector3d(x0, y0, 0)), b = g.ToUv(Vector3d(x1, y1, 0));
  wb.AddDecal(ground, name, a.x(), a.y(), b.x(), b.y(), t);
}

void AddHouse(WorldBuilder& wb) {
  const int ground = wb.AddFacet("ground",
                                 {Vector3d(-15, -12.5, 0), Vector3d(15, -12.5, 0),
                                  Vector3d(15, 17.5, 0), Vector3d(-15, 17.5, 0)},
                                 Noise({58, 138, 86}, {52, 118, 128}, 3.0, 21));
  GroundDecal(wb, ground, "path", -0.7, -8.0, 0.7, -0.6, Flagstones({150, 156, 162}, 0.7, 22));
  GroundDecal(wb, ground, "patio", 2.0, -4.0, 5.0, -1.0, Flagstones({140, 172, 194}, 1.0, 23));
  GroundDecal(wb, ground, "flowerbed", -5.0, -3.2, -2.0, -1.2,
              Noise({40, 62, 96}, {60, 100, 70}, 0.9, 24));
  GroundDecal(wb, ground, "driveway", 6.4, -6.0, 9.6, -0.2,
              Noise({128, 130, 132}, {100, 104, 110}, 1.2, 25));

  WorldBuilder::Building house;
  house.name = "house";
  house.x0 = -4, house.x1 = 4, house.y0 = 0, house.y1 = 5;
  house.wall_height = 4.0;
  house.roof_height = 2.5;
  house.ridge_along_x = true;
  house.walls = Bricks();
  house.roof = Shingles({96, 88, 84}, {52, 46, 46}, 31);
  const std::vector<int> hf = wb.AddBuilding(house);  // front right back left roofs...
  const Texture window = Window(0.7, 0.8);
  Texture door = Planks({64, 96, 40}, {34, 52, 22}, /*vertical=*/true, 32);
  wb.AddDecal(hf[0], "door", 3.4, 0.3, 4.6, 2.6, door);
  wb.AddDecal(hf[0], "window_left", 0.9, 1.2, 2.3, 2.8, window);
  wb.AddDecal(hf[0], "window_right", 5.7, 1.2, 7.1, 2.8, window);
  wb.AddDecal(hf[1], "window", 1.8, 1.2, 3.2, 2.8, window);
  wb.AddDecal(hf[2], "window_a", 1.2, 1.2, 2.6, 2.8, window);
  wb.AddDecal(hf[2], "window_b", 5.4, 1.2, 6.8, 2.8, window);
  wb.AddDecal(hf[3], "window", 1.8, 1.2, 3.2, 2.8, window);

  WorldBuilder::Building garage;
  garage.name = "garage";
  garage.x0 = 6, garage.x1 = 10, garage.y0 = 0.5, garage.y1 = 4.5;
  garage.wall_height = 3.0;
  garage.roof_height = 1.6;
  garage.ridge_along_x = false;
  garage.walls = Plaster({118, 178, 214}, 41);
  garage.roof = Shingles({52, 72, 152}, {30, 40, 84}, 42);
  const std::vector<int> gf = wb.AddBuilding(garage);
  wb.AddDecal(gf[0], "door", 0.6, 0.3, 3.4, 2.5,
              Planks({190, 192, 188}, {120, 122, 118}, false, 43));
  wb.AddDecal(gf[1], "window", 1.4, 1.0, 2.6, 2.2, Window(0.6, 0.6));

  WorldBuilder::Building shed;
  shed.name = "shed";
  shed.x0 = -9.0, shed.x1 = -6.2, shed.y0 = 1.0, shed.y1 = 3.6;
  shed.wall_height = 2.4;
  shed.roof_height = 1.1;
  shed.ridge_along_x = true;
  shed.walls = Planks({62, 112, 152}, {36, 62, 86}, false, 51);
  shed.roof = Shingles({74, 104, 70}, {40, 56, 38}, 52);
  const std::vector<int> sf = wb.AddBuilding(shed);
  wb.AddDecal(sf[0], "door", 1.0, 0.3, 1.8, 1.9, Planks({150, 70, 60}, {90, 40, 34}, true, 53));

  wb.SetLookAt(Vector3d(0.5, 2.5, 2.0));
}

void AddOccluder(WorldBuilder& wb) {
  WorldBuilder::Building box;
  box.name = "box";
  box.x0 = -3.3, box.x1 = -0.9, box.y0 = -4.6, box.y1 = -3.5;
  box.wall_height = 2.6;
  box.roof_height = 0.0;
  box.walls = Planks({168, 116, 52}, {96, 64, 30}, false, 61);  // blue-painted boards
  box.roof = Plaster({150, 152, 150}, 62);
  wb.AddBuilding(box);
}

void AddPlanar(WorldBuilder& wb) {
  // 18 m x 12 m: about half the width of the default views.
  const int wall = wb.AddFacet(
      "wall",
      {Vector3d(-9, 0, 0.5), Vector3d(9, 0, 0.5), Vector3d(9, 0, 12.5), Vector3d(-9, 0, 12.5)},
      Plaster({196, 204, 212}, 71));
  const std::vector<Texture> panels = {
      Bricks(),
      Flagstones({150, 156, 162}, 0.6, 72),
      Noise({58, 138, 86}, {52, 118, 128}, 1.2, 73),
      Planks({62, 112, 152}, {36, 62, 86}, false, 74),
      Shingles({52, 72, 152}, {30, 40, 84}, 75),
      Window(0.55, 0.6),
      Noise({40, 62, 96}, {150, 110, 60}, 0.8, 76),
      Planks({168, 116, 52}, {96, 64, 30}, true, 77),
      Flagstones({140, 172, 194}, 0.5, 78),
      Shingles({96, 88, 84}, {52, 46, 46}, 79),
      Plaster({60, 170, 200}, 80),
      Noise({160, 90, 120}, {90, 60, 160}, 1.0, 81),
  };
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      const double u0 = 0.75 + 4.275 * c, v0 = 0.9 + 3.75 * r;
      wb.AddDecal(wall, "panel_" + std::to_string(r) + std::to_string(c), u0, v0, u0 + 3.45,
                  v0 + 2.85, panels[static_cast<size_t>(4 * r + c)]);
    }
  }
  wb.SetLookAt(Vector3d(0, 0, 6.5));
}

}  // namespace

World MakeWorld(Preset preset) {
  WorldBuilder wb(PresetName(preset));
  switch (preset) {
    case Preset::kHouse:
      AddHouse(wb);
      break;
    case Preset::kHouseOccluded:
      AddHouse(wb);
      AddOccluder(wb);
      break;
    case Preset::kPlanar:
      AddPlanar(wb);
      break;
    case Preset::kRotation:
      AddHouse(wb);
      AddOccluder(wb);
      break;
  }
  return wb.Finish();
}

void AddSurfacePoints(World* world, int count, std::uint64_t seed) {
  // Every facet as a fan of triangles about its first corner, drawn by area.
  struct Piece {
    int facet;
    Eigen::Vector3d a, b, c;
  };
  std::vector<Piece> pieces;
  std::vector<double> cumulative;
  double total = 0.0;
  for (size_t f = 0; f < world->facets.size(); ++f) {
    const std::vector<int>& c = world->facets[f].corners;
    for (size_t i = 1; i + 1 < c.size(); ++i) {
      Piece p{static_cast<int>(f), world->points[size_t(c[0])], world->points[size_t(c[i])],
              world->points[size_t(c[i + 1])]};
      total += 0.5 * (p.b - p.a).cross(p.c - p.a).norm();
      pieces.push_back(p);
      cumulative.push_back(total);
    }
  }
  if (pieces.empty() || count <= 0) return;
  HashRng rng(HashCombine(seed, HashName("surface-points")));
  for (int k = 0; k < count; ++k) {
    const double r = rng.Uniform() * total;
    const size_t i = std::min(
        pieces.size() - 1,
        size_t(std::upper_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin()));
    // Uniform in the triangle; kept off its sides by a hair so that no point lies on an edge.
    double u = rng.Uniform(), v = rng.Uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    u = 1e-3 + (1.0 - 3e-3) * u;
    v = 1e-3 + (1.0 - 3e-3) * v;
    const Piece& p = pieces[i];
    world->points.push_back(p.a + u * (p.b - p.a) + v * (p.c - p.a));
    world->point_labels.push_back(world->facets[size_t(p.facet)].name + "/surface[" +
                                  std::to_string(k) + "]");
  }
}

}  // namespace sv::synth
