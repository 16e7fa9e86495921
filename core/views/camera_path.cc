#include "core/views/camera_path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "core/util/error.h"

namespace sv::views {
namespace {

double Lerp(double a, double b, double s) {
  return (1.0 - s) * a + s * b;
}

ViewRequest KeyframeRequest(const CameraPath& path, const ViewSpec& view, int W, int H,
                            const std::optional<std::vector<int>>& sources) {
  ViewRequest r;
  r.width = W;
  r.height = H;
  r.view = view;
  r.sources = sources;
  r.method = path.method;
  return r;
}

// The interpolated view when both keyframes are of a kind that interpolates its own parameters.
std::optional<ViewSpec> SameKind(const ViewSpec& a, const ViewSpec& b, double s) {
  if (const auto* ba = std::get_if<BetweenSpec>(&a))
    if (const auto* bb = std::get_if<BetweenSpec>(&b); bb && ba->method == bb->method) {
      if (ba->i == bb->i && ba->j == bb->j)
        return BetweenSpec{ba->i, ba->j, Lerp(ba->t, bb->t, s), ba->method};
      if (ba->i == bb->j && ba->j == bb->i)
        return BetweenSpec{ba->i, ba->j, Lerp(ba->t, 1.0 - bb->t, s), ba->method};
    }
  if (const auto* la = std::get_if<BlendSpec>(&a))
    if (const auto* lb = std::get_if<BlendSpec>(&b)) {
      BlendSpec out;
      for (size_t k = 0; k < la->weights.size(); ++k)
        out.weights.push_back(Lerp(la->weights[k], lb->weights[k], s));
      return out;
    }
  if (const auto* oa = std::get_if<OrbitSpec>(&a))
    if (const auto* ob = std::get_if<OrbitSpec>(&b);
        ob && oa->from == ob->from && oa->focal_px.has_value() == ob->focal_px.has_value()) {
      OrbitSpec out;
      out.from = oa->from;
      out.azimuth_deg = Lerp(oa->azimuth_deg, ob->azimuth_deg, s);
      out.elevation_deg = Lerp(oa->elevation_deg, ob->elevation_deg, s);
      out.dolly = Lerp(oa->dolly, ob->dolly, s);
      out.pan = (1.0 - s) * oa->pan + s * ob->pan;
      if (oa->focal_px)
        out.focal_px = std::pow(*oa->focal_px, 1.0 - s) * std::pow(*ob->focal_px, s);
      return out;
    }
  return std::nullopt;
}

bool IsPose(const ViewSpec& v) {
  return std::holds_alternative<CameraSpec>(v) || std::holds_alternative<OrbitSpec>(v);
}

MetricCamera InterpolateCameras(const MetricCamera& a, const MetricCamera& b, double s) {
  MetricCamera c = a;
  const Eigen::AngleAxisd rel(b.R * a.R.transpose());
  c.R = Eigen::AngleAxisd(s * rel.angle(), rel.axis()).toRotationMatrix() * a.R;
  const Eigen::Vector3d C = (1.0 - s) * a.Center() + s * b.Center();
  c.t = -c.R * C;
  c.focal_px = std::pow(a.focal_px, 1.0 - s) * std::pow(b.focal_px, s);
  return c;
}

}  // namespace

CameraPath ParseCameraPath(const nlohmann::json& doc, const std::string& source, int num_views,
                           const std::set<std::string>& extra_fields) {
  std::set<std::string> allowed = {"width", "height", "fps", "keyframes", "sources", "method"};
  allowed.insert(extra_fields.begin(), extra_fields.end());
  RejectUnknownFields(doc, "", allowed, source);
  ViewRequest r;  // Size, sources and method as in a view request.
  ParseRequestCommon(doc, source, num_views, &r);
  CameraPath path;
  path.width = r.width;
  path.height = r.height;
  path.sources = r.sources;
  path.method = r.method;
  if (doc.contains("fps") && !doc["fps"].is_null()) {
    const auto& f = doc["fps"];
    if (!f.is_number() || !std::isfinite(f.get<double>()) || f.get<double>() <= 0 ||
        f.get<double>() > kMaxFps)
      FailField(source, "fps", "must be a number in (0, 120], got " + f.dump().substr(0, 60));
    path.fps = f.get<double>();
  }
  if (!doc.contains("keyframes"))
    FailField(source, "keyframes", "missing (an array of {\"time\": seconds, \"view\": {...}})");
  const auto& kf = doc["keyframes"];
  if (!kf.is_array() || kf.size() < 2)
    FailField(source, "keyframes", "must be an array of at least two keyframes");
  if (kf.size() > size_t(kMaxKeyframes))
    FailField(source, "keyframes",
              "too many keyframes (" + std::to_string(kf.size()) + " > " +
                  std::to_string(kMaxKeyframes) + ")");
  for (size_t k = 0; k < kf.size(); ++k) {
    const std::string f = "keyframes[" + std::to_string(k) + "]";
    RejectUnknownFields(kf[k], f, {"time", "view"}, source);
    if (!kf[k].contains("time")) FailField(source, f + ".time", "missing (seconds)");
    const auto& t = kf[k]["time"];
    if (!t.is_number() || !std::isfinite(t.get<double>()) || t.get<double>() < 0 ||
        t.get<double>() > 86400)
      FailField(source, f + ".time",
                "must be a number of seconds in [0, 86400], got " + t.dump().substr(0, 60));
    Keyframe key;
    key.time = t.get<double>();
    if (k > 0 && !(key.time > path.keyframes.back().time))
      FailField(source, f + ".time",
                "must be later than the previous keyframe's (" +
                    FormatValue(path.keyframes.back().time) + " s)");
    if (!kf[k].contains("view")) FailField(source, f + ".view", "missing");
    try {
      key.view = ParseViewSpec(kf[k]["view"], f + ".view", num_views);
    } catch (const GeometryError& e) {
      throw GeometryError((source.empty() ? "" : source + ": ") + e.what(), e.field());
    } catch (const InputError& e) {
      throw InputError((source.empty() ? "" : source + ": ") + e.what(), e.field());
    }
    path.keyframes.push_back(std::move(key));
  }
  return path;
}

int FrameCount(const CameraPath& path) {
  const double span = path.keyframes.back().time - path.keyframes.front().time;
  return int(std::lround(span * path.fps)) + 1;
}

double FrameTime(const CameraPath& path, int frame) {
  return std::min(path.keyframes.front().time + frame / path.fps, path.keyframes.back().time);
}

std::pair<int, int> PathSize(const Scene& scene, const CameraPath& path) {
  if (path.width) return {*path.width, *path.height};
  const SceneView& v = scene.views[size_t(ReferenceView(path.keyframes.front().view))];
  return {v.width, v.height};
}

std::vector<int> PathSources(const ViewContext& ctx, const CameraPath& path) {
  if (path.sources) return *path.sources;
  const auto [W, H] = PathSize(ctx.scene, path);
  std::vector<int> out;
  for (size_t k = 0; k < path.keyframes.size(); ++k) {
    ViewSeeds s;
    try {
      s = SeedsForView(ctx, KeyframeRequest(path, path.keyframes[k].view, W, H, std::nullopt));
    } catch (const InputError& e) {
      throw GeometryError("keyframes[" + std::to_string(k) + "]: " + e.what(),
                          "keyframes[" + std::to_string(k) + "]." + e.field());
    }
    for (int v : s.sources)
      if (std::find(out.begin(), out.end(), v) == out.end() && out.size() < 4) out.push_back(v);
  }
  return out;
}

ViewSeeds SeedsForFrame(const ViewContext& ctx, const CameraPath& path, int frame,
                        const std::vector<int>& sources) {
  const auto [W, H] = PathSize(ctx.scene, path);
  const double time = FrameTime(path, frame);
  size_t b = 1;
  while (b + 1 < path.keyframes.size() && path.keyframes[b].time < time)
    ++b;
  const size_t a = b - 1;
  const Keyframe& ka = path.keyframes[a];
  const Keyframe& kb = path.keyframes[b];
  const double s = std::clamp((time - ka.time) / (kb.time - ka.time), 0.0, 1.0);
  const std::optional<std::vector<int>> src = sources;
  try {
    if (s == 0.0) return SeedsForView(ctx, KeyframeRequest(path, ka.view, W, H, src));
    if (s == 1.0) return SeedsForView(ctx, KeyframeRequest(path, kb.view, W, H, src));
    if (const auto same = SameKind(ka.view, kb.view, s))
      return SeedsForView(ctx, KeyframeRequest(path, *same, W, H, src));
    if (IsPose(ka.view) && IsPose(kb.view)) {
      const ViewRequest ra = KeyframeRequest(path, ka.view, W, H, src);
      const auto calib = RequestCalibration(ctx, ra);
      const MetricCamera ca = NovelCamera(ctx.scene, *calib, ka.view, W, H);
      const MetricCamera cb = NovelCamera(ctx.scene, *calib, kb.view, W, H);
      return SeedsFromCamera(ctx, calib, InterpolateCameras(ca, cb, s), src, path.method, "path");
    }
    // Positions: the seeds both keyframes share, interpolated.
    ViewSeeds sa = SeedsForView(ctx, KeyframeRequest(path, ka.view, W, H, src));
    const ViewSeeds sb = SeedsForView(ctx, KeyframeRequest(path, kb.view, W, H, src));
    std::map<PointId, Eigen::Vector2d> at_b;
    for (const auto& p : sb.document["seeds"])
      at_b[p["id"].get<PointId>()] = {p["x"].get<double>(), p["y"].get<double>()};
    nlohmann::json seeds = nlohmann::json::array();
    for (const auto& p : sa.document["seeds"]) {
      const auto it = at_b.find(p["id"].get<PointId>());
      if (it == at_b.end()) continue;
      const Eigen::Vector2d x =
          (1.0 - s) * Eigen::Vector2d(p["x"].get<double>(), p["y"].get<double>()) + s * it->second;
      seeds.push_back({{"id", p["id"]}, {"x", x.x()}, {"y", x.y()}});
    }
    if (int(seeds.size()) < 6)
      throw GeometryError("the keyframes' seeds share " + std::to_string(seeds.size()) +
                              " points; interpolating positions needs at least 6",
                          "keyframes");
    sa.document["seeds"] = std::move(seeds);
    sa.report = {{"form", "path"},
                 {"interpolation", "seed positions"},
                 {"seeds", sa.document["seeds"].size()},
                 {"sources", sa.sources},
                 {"warnings", nlohmann::json::array()}};
    sa.camera.reset();
    return sa;
  } catch (const GeometryError& e) {
    throw GeometryError("frame " + std::to_string(frame) + " (t = " + std::to_string(time) +
                            " s, between keyframes " + std::to_string(a) + " and " +
                            std::to_string(b) + "): " + e.what(),
                        "keyframes[" + std::to_string(a) + "]");
  }
}

}  // namespace sv::views
