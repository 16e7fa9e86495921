// Piecewise-planar synthetic worlds: the ground truth behind every synthetic scene. A world is a
// list of 3-D points (scene-wide ids: id k is points[k]), convex planar facets whose corners are
// those points (shared where facets meet), textured decals painted on facets (windows, doors,
// paving: their corners are points too, lying on the facet's plane) and the polygon edges of
// facets and decals. This is the scene model of the paper (section 3: every triangle of a view's
// tessellation is the image of a planar facet), made exact so that transfer, visibility order
// and rendering can be tested against it.
//
// World frame: metres, z up, the ground at z = 0; the presets face their front towards -y.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/synth/texture.h"

namespace sv::synth {

// A convex polygon painted on a facet (same plane); drawn instead of the facet's texture inside
// it. Its texture is evaluated in decal coordinates: (u, v) relative to the decal's minimum
// facet (u, v), so panes and boards line up with the decal's border.
struct Decal {
  std::string name;
  std::vector<int> corners;  // World point ids, counter-clockwise seen from the facet's front.
  Texture texture;
};

// Decal borders are blended over this width (metres, centred on the border), so a decal adds no
// hard edge inside its facet; its corners sit where the blend is half way.
inline constexpr double kDecalBlendM = 0.06;

struct Facet {
  std::string name;          // "house.front", "ground", ...
  std::vector<int> corners;  // World point ids of the convex polygon, counter-clockwise seen
                             // from the front (the side the normal points to).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // Unit, outward.
  double offset = 0.0;                                // Plane: normal . X = offset.
  // Texture frame: X = origin + u * u_axis + v * v_axis (metres); u_axis x v_axis = normal,
  // u horizontal where possible, v up the facet.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();
  Texture texture;
  std::vector<Decal> decals;
  int solid = -1;  // Index of the closed solid it bounds (a building, a box), -1 for open surfaces.
  // Constant Lambertian factor from the world's sun (set by WorldBuilder::Finish); the rendered
  // colour is brightness * texture, the same from every viewpoint.
  double brightness = 1.0;

  Eigen::Vector2d ToUv(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d d = X - origin;
    return {d.dot(u_axis), d.dot(v_axis)};
  }
  Eigen::Vector3d FromUv(double u, double v) const { return origin + u * u_axis + v * v_axis; }
  double SignedDistance(const Eigen::Vector3d& X) const { return normal.dot(X) - offset; }
};

struct WorldEdge {
  int a = 0;  // a < b, world point ids.
  int b = 0;
};

struct World {
  std::string name;
  std::vector<Eigen::Vector3d> points;    // Point id k is points[k].
  std::vector<std::string> point_labels;  // "house.front[2]", "house.front/door[0]", ... per id.
  std::vector<Facet> facets;
  std::vector<WorldEdge> edges;     // Facet and decal polygon edges, each once, sorted.
  std::vector<std::string> solids;  // Names of the closed solids (Facet::solid indexes it).
  Eigen::Vector3d look_at = Eigen::Vector3d::Zero();  // Where default cameras aim.
  Eigen::Vector3d light_dir{0.4, -0.6, 0.7};          // Towards the sun (front left, high).
  double radius = 1.0;  // Bounding-sphere radius about look_at (of everything but the ground).
};

enum class Preset {
  kHouse,          // Three gabled buildings on a textured ground with a paved path and patio.
  kHouseOccluded,  // kHouse plus a box standing in front of the main house, occluding part of it.
  kPlanar,         // One textured vertical wall with painted panels: homography-only scene.
  // kHouseOccluded seen from one centre by cameras that only turn (pan): no parallax, so a
  // homography maps every view to every other (the infinite homography), exactly.
  kRotation,
};

// "house", "house-occluded", "planar", "rotation".
const char* PresetName(Preset preset);
// Throws InputError naming the value and the accepted names.
Preset ParsePreset(const std::string& name);

World MakeWorld(Preset preset);

// Adds `count` points on the facets' surfaces (uniform over their total area, deterministic for a
// seed; label "FACET/surface[k]"): the texture corners a detector finds inside facets, for scenes
// with many points (scene-load benchmarks). They join no edge.
void AddSurfacePoints(World* world, int count, std::uint64_t seed);

// Builds worlds: points are deduplicated by exact coordinates, so facets that share a corner
// share its id. Facets are checked (planar to 1e-9 m, strictly convex, at least three corners)
// and given their normal, plane and texture frame.
class WorldBuilder {
 public:
  explicit WorldBuilder(std::string name);
  int AddPoint(const Eigen::Vector3d& X, const std::string& label);
  // Adds a facet through `corners` (counter-clockwise seen from outside) and returns its index.
  int AddFacet(const std::string& name, const std::vector<Eigen::Vector3d>& corners,
               const Texture& texture, int solid = -1);
  // Paints the axis-aligned rectangle [u0, u1] x [v0, v1] (facet coordinates) on `facet`; it
  // must lie strictly inside the facet polygon.
  void AddDecal(int facet, const std::string& name, double u0, double v0, double u1, double v1,
                const Texture& texture);
  int AddSolid(const std::string& name);
  // Adds the walls (and a flat top when `roof_height` is 0, else a gable roof with its ridge
  // along the longer footprint side, or along `ridge_along_x` when given) of a box building.
  struct Building {
    std::string name;
    double x0 = 0, y0 = 0, x1 = 1, y1 = 1;  // Footprint.
    double wall_height = 3.0;
    double roof_height = 0.0;  // Ridge above the walls; 0 = flat top.
    bool ridge_along_x = true;
    Texture walls, roof;  // `roof` covers the slopes or the flat top
  };
  // Returns the facet indices: front (y = y0), right (x = x1), back (y = y1), left (x = x0), then
  // the roof facets (one top, or two slopes).
  std::vector<int> AddBuilding(const Building& b);
  void SetLookAt(const Eigen::Vector3d& target);
  World Finish();
  const World& world() const { return world_; }

 private:
  World world_;
};

}  // namespace sv::synth
