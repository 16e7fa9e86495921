#include "core/synth/synth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/codec/image_file.h"
#include "core/scene/scene_io.h"
#include "core/synth/random.h"
#include "core/synth/tjunctions.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"

namespace sv::synth {
namespace {

using Eigen::Vector3d;
using nlohmann::json;

std::string Index3(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%03zu", i);
  return buf;
}

json PointsToJson(const std::vector<ViewPoint>& points) {
  json a = json::array();
  for (const ViewPoint& p : points)
    a.push_back({{"id", p.id}, {"x", p.x}, {"y", p.y}});
  return a;
}

json EdgesToJson(const std::vector<ViewEdge>& edges) {
  json a = json::array();
  for (const ViewEdge& e : edges)
    a.push_back({e.a, e.b});
  return a;
}

template <typename M>
json MatrixToJson(const M& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c)
      row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

void Check(bool ok, const std::string& message, const std::string& field) {
  if (!ok) throw InputError(message, field);
}

void ValidateOptions(const SynthOptions& o) {
  const size_t views =
      o.cameras.empty() ? static_cast<size_t>(std::max(o.path.num_views, 0)) : o.cameras.size();
  Check(views >= 2 && views <= 256,
        "views: " +
            std::to_string(o.cameras.empty() ? o.path.num_views
                                             : static_cast<int>(o.cameras.size())) +
            " source views requested (accepted: 2 to 256; a scene needs at least two)",
        "views");
  auto check_size = [](int w, int h, const std::string& what) {
    Check(w >= 16 && w <= 8192 && h >= 16 && h <= 8192,
          what + ": image size " + std::to_string(w) + "x" + std::to_string(h) +
              " (accepted: 16 to 8192 pixels per side)",
          "size");
  };
  if (o.cameras.empty()) {
    check_size(o.path.width, o.path.height, "size");
    Check(std::isfinite(o.path.focal_px) && o.path.focal_px > 0,
          "focal: focal length " + FormatValue(o.path.focal_px) +
              " px (accepted: a positive finite number)",
          "focal");
    Check(std::isfinite(o.path.radius_m) && o.path.radius_m > 0 && std::isfinite(o.path.height_m) &&
              std::isfinite(o.path.span_deg) && std::isfinite(o.path.centre_azimuth_deg),
          "path: arc radius " + FormatValue(o.path.radius_m) + " m, height " +
              FormatValue(o.path.height_m) + " m, span " + FormatValue(o.path.span_deg) +
              " deg (accepted: finite numbers, radius > 0)",
          "path");
  }
  Check(o.surface_points >= 0 && o.surface_points <= 1000000,
        "surface-points: " + std::to_string(o.surface_points) +
            " points requested (accepted: 0 to 1000000)",
        "surface_points");
  for (size_t i = 0; i < o.cameras.size(); ++i)
    check_size(o.cameras[i].width, o.cameras[i].height, "cameras[" + std::to_string(i) + "]");
  for (size_t i = 0; i < o.novel.size(); ++i)
    check_size(o.novel[i].camera.width, o.novel[i].camera.height,
               "novel[" + std::to_string(i) + "]");
  Check(std::isfinite(o.view.noise_sigma_px) && o.view.noise_sigma_px >= 0 &&
            o.view.noise_sigma_px <= 100,
        "noise: sigma " + FormatValue(o.view.noise_sigma_px) +
            " px (accepted: a finite number from 0 to 100)",
        "noise");
  Check(o.view.render.supersample >= 1 && o.view.render.supersample <= 8,
        "supersample: " + std::to_string(o.view.render.supersample) + " (accepted: 1 to 8)",
        "supersample");
}

// ---- JSON reading with messages that name the file and field. --------------------------

const json& Field(const json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(where + ": missing field \"" + key + "\"", where + "." + key);
  return j.at(key);
}

double Number(const json& j, const std::string& where) {
  if (!j.is_number()) throw InputError(where + ": expected a number, got " + j.dump(), where);
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(where + ": non-finite number", where);
  return v;
}

template <int R, int C>
Eigen::Matrix<double, R, C> MatrixFromJson(const json& j, const std::string& where) {
  Eigen::Matrix<double, R, C> m;
  if (!j.is_array() || j.size() != static_cast<size_t>(R))
    throw InputError(where + ": expected " + std::to_string(R) + " rows", where);
  for (int r = 0; r < R; ++r) {
    const json& row = j[static_cast<size_t>(r)];
    if (!row.is_array() || row.size() != static_cast<size_t>(C))
      throw InputError(
          where + "[" + std::to_string(r) + "]: expected " + std::to_string(C) + " numbers", where);
    for (int c = 0; c < C; ++c)
      m(r, c) = Number(row[static_cast<size_t>(c)],
                       where + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
  }
  return m;
}

Vector3d Vector3FromJson(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw InputError(where + ": expected 3 numbers", where);
  return {Number(j[0], where + "[0]"), Number(j[1], where + "[1]"), Number(j[2], where + "[2]")};
}

std::vector<ViewPoint> PointsFromJson(const json& j, const std::string& where) {
  if (!j.is_array()) throw InputError(where + ": expected an array of points", where);
  std::vector<ViewPoint> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    const json& id = Field(j[i], "id", w);
    if (!id.is_number_integer()) throw InputError(w + ".id: expected an integer", w + ".id");
    out.push_back({id.get<PointId>(), Number(Field(j[i], "x", w), w + ".x"),
                   Number(Field(j[i], "y", w), w + ".y")});
  }
  return out;
}

std::string String(const json& j, const std::string& where) {
  if (!j.is_string()) throw InputError(where + ": expected a string", where);
  return j.get<std::string>();
}

void WriteImage(const std::filesystem::path& path, const cv::Mat& image) {
  std::filesystem::create_directories(path.parent_path());
  const std::vector<std::uint8_t> buf = codec::EncodeImageFile(image, path.extension().string());
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

GroundTruthView CollectView(const World& world, const PinholeCamera& camera,
                            const std::string& name, const ViewOptions& options) {
  GroundTruthView v;
  v.name = name;
  v.camera = camera;
  v.points_exact = VisiblePoints(world, camera, options.visibility);
  v.points = AddPixelNoise(v.points_exact, options.noise_sigma_px, options.seed, HashName(name),
                           camera.width, camera.height);
  v.edges = VisibleEdges(world, camera, v.points_exact, options.visibility);
  return v;
}

}  // namespace

GroundTruthView MakeGroundTruthViewNoRender(const World& world, const PinholeCamera& camera,
                                            const std::string& name, const ViewOptions& options) {
  return CollectView(world, camera, name, options);
}

GroundTruthView MakeGroundTruthView(const World& world, const PinholeCamera& camera,
                                    const std::string& name, const ViewOptions& options) {
  GroundTruthView v = CollectView(world, camera, name, options);
  v.render = Render(world, camera, options.render);
  return v;
}

SynthScene Synthesize(const SynthOptions& options) {
  ValidateOptions(options);
  World world = MakeWorld(options.preset);
  AddSurfacePoints(&world, options.surface_points, options.view.seed);
  return Synthesize(world, options);
}

SynthScene Synthesize(const World& world, const SynthOptions& options) {
  ValidateOptions(options);
  SynthScene s;
  s.world = world;
  s.options = options;
  // The rotation preset pans from one centre over 2/5 of the arc's span (20 degrees by default).
  const bool pan = world.name == PresetName(Preset::kRotation);
  const std::vector<PinholeCamera> cams =
      !options.cameras.empty() ? options.cameras
      : pan ? PanCameras(options.path, world.look_at, 0.4 * options.path.span_deg)
            : ArcCameras(options.path, world.look_at);
  auto make = [&](const PinholeCamera& cam, const std::string& name) {
    return options.render ? MakeGroundTruthView(world, cam, name, options.view)
                          : MakeGroundTruthViewNoRender(world, cam, name, options.view);
  };
  for (size_t i = 0; i < cams.size(); ++i)
    s.views.push_back(make(cams[i], "view_" + Index3(i)));
  std::vector<NamedCamera> novel;
  if (options.default_novel_views) {
    novel = DefaultNovelCameras(cams);
    // A pan has no other centre: its novel views only turn (between and beyond the views).
    if (pan)
      novel.erase(std::remove_if(novel.begin(), novel.end(),
                                 [](const NamedCamera& c) {
                                   return c.name != "between_0_1" && c.name != "extrapolated";
                                 }),
                  novel.end());
  }
  novel.insert(novel.end(), options.novel.begin(), options.novel.end());
  // Seeds are the novel view's visible points that the scene can transfer: seen in at least two
  // source views (one view gives no projective depth).
  std::map<PointId, int> seen;
  for (const GroundTruthView& v : s.views)
    for (const ViewPoint& p : v.points)
      ++seen[p.id];
  for (const NamedCamera& nc : novel) {
    GroundTruthView v = make(nc.camera, nc.name);
    std::vector<ViewPoint> pts, exact;
    for (size_t i = 0; i < v.points.size(); ++i) {
      if (seen[v.points[i].id] < 2) continue;
      pts.push_back(v.points[i]);
      exact.push_back(v.points_exact[i]);
    }
    v.points = std::move(pts);
    v.points_exact = std::move(exact);
    s.novel.push_back(std::move(v));
  }
  return s;
}

std::string ViewImagePath(size_t i) {
  return "images/" + Index3(i) + ".png";
}
std::string NovelImagePath(size_t i) {
  return "novel/" + Index3(i) + ".png";
}
std::string NovelSeedsPath(size_t i) {
  return "novel/" + Index3(i) + ".seeds.json";
}
std::string NovelFacetsPath(size_t i) {
  return "novel/" + Index3(i) + ".facets.png";
}

Scene ToScene(const SynthScene& synth) {
  Scene scene;
  scene.name = "synthetic-" + synth.world.name;
  for (size_t i = 0; i < synth.views.size(); ++i) {
    const GroundTruthView& gv = synth.views[i];
    SceneView v;
    v.image = ViewImagePath(i);
    v.width = gv.camera.width;
    v.height = gv.camera.height;
    v.points = gv.points;
    v.edges = gv.edges;
    v.pixels = gv.render.image;
    scene.views.push_back(std::move(v));
  }
  if (synth.options.mark_tjunctions) MarkTJunctions(synth, &scene);
  // Every point visible in a view is in it (exact visibility): a point a view lacks is hidden
  // there, so guided matching (core/matching) would only find other surfaces' corners.
  scene.extra["tracks"] = "complete";
  return scene;
}

json CameraToJson(const PinholeCamera& c) {
  return {{"K", MatrixToJson(c.K)},
          {"R", MatrixToJson(c.R)},
          {"t", {c.t.x(), c.t.y(), c.t.z()}},
          {"P", MatrixToJson(c.P())},
          {"center", {c.Center().x(), c.Center().y(), c.Center().z()}},
          {"width", c.width},
          {"height", c.height}};
}

PinholeCamera CameraFromJson(const json& j, const std::string& where) {
  PinholeCamera c;
  c.K = MatrixFromJson<3, 3>(Field(j, "K", where), where + ".K");
  c.R = MatrixFromJson<3, 3>(Field(j, "R", where), where + ".R");
  c.t = Vector3FromJson(Field(j, "t", where), where + ".t");
  for (const char* key : {"width", "height"}) {
    const json& v = Field(j, key, where);
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 65535)
      throw InputError(where + "." + key + ": " + v.dump() + " (accepted: an integer 1..65535)",
                       where + "." + key);
  }
  c.width = j.at("width").get<int>();
  c.height = j.at("height").get<int>();
  if ((c.R * c.R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || c.R.determinant() < 0)
    throw InputError(where + ".R: not a rotation matrix", where + ".R");
  if (j.contains("P")) {
    const Matrix34d P = MatrixFromJson<3, 4>(j.at("P"), where + ".P");
    if ((P - c.P()).norm() > 1e-6 * (1.0 + P.norm()))
      throw InputError(where + ".P: disagrees with K [R | t]", where + ".P");
  }
  return c;
}

json SeedsToJson(const GroundTruthView& view) {
  return {{"width", view.camera.width},
          {"height", view.camera.height},
          {"seeds", PointsToJson(view.points)}};
}

json GroundTruthToJson(const SynthScene& s) {
  json j;
  j["format"] = kGroundTruthFormat;
  j["version"] = kGroundTruthVersion;
  j["preset"] = s.world.name;
  j["seed"] = s.options.view.seed;
  j["noise_sigma_px"] = s.options.view.noise_sigma_px;
  j["surface_points"] = s.options.surface_points;
  j["pixel_convention"] = "x right, y down, centre of the top-left pixel at (0, 0)";
  j["world_frame"] = "metres, z up, ground at z = 0";
  json points = json::array();
  for (size_t i = 0; i < s.world.points.size(); ++i) {
    const Vector3d& X = s.world.points[i];
    points.push_back({{"id", i}, {"X", {X.x(), X.y(), X.z()}}, {"label", s.world.point_labels[i]}});
  }
  j["points"] = points;
  json edges = json::array();
  for (const WorldEdge& e : s.world.edges)
    edges.push_back({e.a, e.b});
  j["edges"] = edges;
  json facets = json::array();
  for (const Facet& f : s.world.facets) {
    json decals = json::array();
    for (const Decal& d : f.decals)
      decals.push_back({{"name", d.name}, {"corners", d.corners}});
    facets.push_back({{"name", f.name},
                      {"corners", f.corners},
                      {"normal", {f.normal.x(), f.normal.y(), f.normal.z()}},
                      {"offset", f.offset},
                      {"decals", decals}});
  }
  j["facets"] = facets;
  json views = json::array();
  for (size_t i = 0; i < s.views.size(); ++i) {
    const GroundTruthView& v = s.views[i];
    views.push_back({{"name", v.name},
                     {"image", ViewImagePath(i)},
                     {"camera", CameraToJson(v.camera)},
                     {"points_exact", PointsToJson(v.points_exact)},
                     {"edges", EdgesToJson(v.edges)}});
  }
  j["views"] = views;
  json novel = json::array();
  for (size_t i = 0; i < s.novel.size(); ++i) {
    const GroundTruthView& v = s.novel[i];
    novel.push_back({{"name", v.name},
                     {"image", NovelImagePath(i)},
                     {"seeds_file", NovelSeedsPath(i)},
                     {"facets_file", NovelFacetsPath(i)},
                     {"camera", CameraToJson(v.camera)},
                     {"seeds", PointsToJson(v.points)},
                     {"seeds_exact", PointsToJson(v.points_exact)},
                     {"edges", EdgesToJson(v.edges)}});
  }
  j["novel"] = novel;
  return j;
}

void WriteSynthScene(const SynthScene& s, const std::filesystem::path& dir) {
  for (const GroundTruthView& v : s.views)
    if (v.render.image.empty())
      throw std::invalid_argument("WriteSynthScene: view " + v.name + " was not rendered");
  std::filesystem::create_directories(dir);
  for (size_t i = 0; i < s.novel.size(); ++i) {
    const GroundTruthView& v = s.novel[i];
    if (v.render.image.empty())
      throw std::invalid_argument("WriteSynthScene: novel view " + v.name + " was not rendered");
    WriteImage(dir / NovelImagePath(i), v.render.image);
    cv::Mat ids16;
    cv::Mat plus1 = v.render.facet_id + 1;
    plus1.convertTo(ids16, CV_16U);
    WriteImage(dir / NovelFacetsPath(i), ids16);
    WriteFileAtomic(dir / NovelSeedsPath(i), SeedsToJson(v).dump(1) + "\n");
  }
  WriteScene(ToScene(s), dir);
  WriteFileAtomic(dir / kGroundTruthFile, GroundTruthToJson(s).dump(1) + "\n");
}

GroundTruthFile LoadGroundTruth(const std::filesystem::path& file) {
  const std::string w = file.string();
  json j;
  try {
    j = ParseJsonText(ReadFile(file));
  } catch (const json::parse_error& e) {
    throw InputError(w + ": not valid JSON: " + e.what());
  }
  if (Field(j, "format", w) != kGroundTruthFormat)
    throw InputError(
        w + ".format: " + j.at("format").dump() + " (expected \"" + kGroundTruthFormat + "\")",
        "format");
  if (Field(j, "version", w) != kGroundTruthVersion)
    throw InputError(w + ".version: " + j.at("version").dump() + " (accepted: 1)", "version");
  GroundTruthFile g;
  g.preset = String(Field(j, "preset", w), w + ".preset");
  const json& seed = Field(j, "seed", w);
  if (!seed.is_number_unsigned()) throw InputError(w + ".seed: expected an unsigned integer");
  g.seed = seed.get<std::uint64_t>();
  g.noise_sigma_px = Number(Field(j, "noise_sigma_px", w), w + ".noise_sigma_px");
  const json& points = Field(j, "points", w);
  if (!points.is_array()) throw InputError(w + ".points: expected an array", "points");
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string pw = w + ".points[" + std::to_string(i) + "]";
    const json& id = Field(points[i], "id", pw);
    if (!id.is_number_integer()) throw InputError(pw + ".id: expected an integer", "points");
    g.points[id.get<PointId>()] = Vector3FromJson(Field(points[i], "X", pw), pw + ".X");
  }
  const json& views = Field(j, "views", w);
  if (!views.is_array()) throw InputError(w + ".views: expected an array", "views");
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string vw = w + ".views[" + std::to_string(i) + "]";
    GroundTruthFile::View v;
    v.name = String(Field(views[i], "name", vw), vw + ".name");
    v.image = String(Field(views[i], "image", vw), vw + ".image");
    v.camera = CameraFromJson(Field(views[i], "camera", vw), vw + ".camera");
    v.points_exact = PointsFromJson(Field(views[i], "points_exact", vw), vw + ".points_exact");
    g.views.push_back(std::move(v));
  }
  const json& novel = Field(j, "novel", w);
  if (!novel.is_array()) throw InputError(w + ".novel: expected an array", "novel");
  for (size_t i = 0; i < novel.size(); ++i) {
    const std::string nw = w + ".novel[" + std::to_string(i) + "]";
    GroundTruthFile::Novel n;
    n.name = String(Field(novel[i], "name", nw), nw + ".name");
    n.image = String(Field(novel[i], "image", nw), nw + ".image");
    n.seeds_file = String(Field(novel[i], "seeds_file", nw), nw + ".seeds_file");
    n.camera = CameraFromJson(Field(novel[i], "camera", nw), nw + ".camera");
    n.seeds = PointsFromJson(Field(novel[i], "seeds", nw), nw + ".seeds");
    n.seeds_exact = PointsFromJson(Field(novel[i], "seeds_exact", nw), nw + ".seeds_exact");
    g.novel.push_back(std::move(n));
  }
  return g;
}

}  // namespace sv::synth
