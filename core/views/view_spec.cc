#include "core/views/view_spec.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/transfer/seeds.h"
#include "core/util/error.h"

namespace sv::views {
namespace {

std::string Prefix(const std::string& source) {
  return source.empty() ? "" : source + ": ";
}

std::string Join(const std::set<std::string>& s) {
  std::string out;
  for (const std::string& k : s)
    out += (out.empty() ? "" : ", ") + k;
  return out;
}

double Number(const nlohmann::json& j, const std::string& field, const std::string& source) {
  if (!j.is_number()) FailField(source, field, "must be a number, got " + j.dump().substr(0, 60));
  const double v = j.get<double>();
  if (!std::isfinite(v)) FailField(source, field, "must be finite, got " + FormatValue(v));
  return v;
}

int ViewIndex(const nlohmann::json& j, const std::string& field, int num_views,
              const std::string& source) {
  if (!j.is_number_integer() || j.get<long long>() < 0 || j.get<long long>() > 1'000'000)
    FailField(source, field,
              "must be a view index (a non-negative integer), got " + j.dump().substr(0, 60));
  const int v = j.get<int>();
  if (v >= num_views)
    throw GeometryError(Prefix(source) + field + ": view " + std::to_string(v) +
                            " does not exist (the scene has views 0.." +
                            std::to_string(num_views - 1) + ")",
                        field);
  return v;
}

double Focal(const nlohmann::json& j, const std::string& field, const std::string& source) {
  const double f = Number(j, field, source);
  if (!(f > 0.0) || f > 1e7)
    FailField(source, field, "must be a focal length in pixels in (0, 1e7], got " + j.dump());
  return f;
}

const nlohmann::json* Find(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

BetweenSpec ParseBetween(const nlohmann::json& j, const std::string& field, int n,
                         const std::string& source) {
  RejectUnknownFields(j, field, {"between", "t", "method"}, source);
  BetweenSpec b;
  const auto& pair = j["between"];
  if (!pair.is_array() || pair.size() != 2)
    FailField(source, field + ".between",
              "must be two view indices [i, j], got " + pair.dump().substr(0, 60));
  b.i = ViewIndex(pair[0], field + ".between[0]", n, source);
  b.j = ViewIndex(pair[1], field + ".between[1]", n, source);
  if (b.i == b.j) FailField(source, field + ".between", "the two views must differ");
  const nlohmann::json* t = Find(j, "t");
  if (!t)
    FailField(source, field + ".t",
              "missing (0 = view i, 1 = view j; outside [0, 1] extrapolates)");
  b.t = Number(*t, field + ".t", source);
  if (std::abs(b.t) > 100.0)
    FailField(source, field + ".t",
              FormatValue(b.t) + " is too far outside [0, 1] (accepted: [-100, 100])");
  if (const nlohmann::json* m = Find(j, "method")) {
    if (*m == "direct")
      b.method = InterpolationMethod::kDirect;
    else if (*m == "rectified")
      b.method = InterpolationMethod::kRectified;
    else
      FailField(source, field + ".method",
                "must be \"direct\" or \"rectified\", got " + m->dump().substr(0, 60));
  }
  return b;
}

BlendSpec ParseBlend(const nlohmann::json& j, const std::string& field, int n,
                     const std::string& source) {
  RejectUnknownFields(j, field, {"blend"}, source);
  const auto& w = j["blend"];
  if (!w.is_array())
    FailField(source, field + ".blend",
              "must be an array of one weight per view, got " + w.dump().substr(0, 60));
  if (int(w.size()) != n)
    throw GeometryError(Prefix(source) + field + ".blend: has " + std::to_string(w.size()) +
                            " weights; the scene has " + std::to_string(n) +
                            " views (one weight per view, zeros allowed)",
                        field + ".blend");
  BlendSpec b;
  double sum = 0.0;
  int nonzero = 0;
  for (size_t k = 0; k < w.size(); ++k) {
    const double v = Number(w[k], field + ".blend[" + std::to_string(k) + "]", source);
    if (std::abs(v) > 100.0)
      FailField(source, field + ".blend[" + std::to_string(k) + "]",
                FormatValue(v) + " is too large (accepted: [-100, 100])");
    b.weights.push_back(v);
    sum += v;
    nonzero += v != 0.0;
  }
  if (std::abs(sum - 1.0) > 1e-6)
    FailField(source, field + ".blend",
              "the weights must sum to 1, they sum to " + FormatValue(sum));
  if (nonzero < 1) FailField(source, field + ".blend", "needs a non-zero weight");
  return b;
}

Eigen::Matrix3d ParseRotation(const nlohmann::json& j, const std::string& field,
                              const std::string& source) {
  if (!j.is_array() || j.size() != 3)
    FailField(source, field, "must be a 3x3 rotation matrix (three rows of three numbers)");
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    const std::string fr = field + "[" + std::to_string(r) + "]";
    if (!j[size_t(r)].is_array() || j[size_t(r)].size() != 3)
      FailField(source, fr,
                "must be a row of three numbers, got " + j[size_t(r)].dump().substr(0, 60));
    for (int c = 0; c < 3; ++c)
      R(r, c) = Number(j[size_t(r)][size_t(c)], fr + "[" + std::to_string(c) + "]", source);
  }
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6)
    FailField(source, field,
              "is not a rotation: R^T R differs from the identity by " + FormatValue(err) +
                  " (accepted: 1e-6)");
  if (R.determinant() < 0)
    FailField(source, field, "is a reflection (determinant -1), not a rotation");
  // Re-orthonormalize so that rounding in the request does not accumulate.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Eigen::Vector3d ParseVector3(const nlohmann::json& j, const std::string& field,
                             const std::string& source) {
  if (!j.is_array() || j.size() != 3) FailField(source, field, "must be three numbers [x, y, z]");
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k)
    v(k) = Number(j[size_t(k)], field + "[" + std::to_string(k) + "]", source);
  if (v.cwiseAbs().maxCoeff() > 1e6)
    FailField(source, field, "is absurdly large (accepted: |x| <= 1e6)");
  return v;
}

CameraSpec ParseCamera(const nlohmann::json& j, const std::string& field, int n,
                       const std::string& source) {
  RejectUnknownFields(j, field, {"camera"}, source);
  const std::string f = field + ".camera";
  const auto& c = j["camera"];
  RejectUnknownFields(c, f, {"relative_to", "rotation", "translation", "unit_view", "focal_px"},
                      source);
  CameraSpec s;
  if (!Find(c, "relative_to")) FailField(source, f + ".relative_to", "missing (a view index)");
  s.relative_to = ViewIndex(c["relative_to"], f + ".relative_to", n, source);
  if (const auto* r = Find(c, "rotation")) s.rotation = ParseRotation(*r, f + ".rotation", source);
  if (const auto* t = Find(c, "translation"))
    s.translation = ParseVector3(*t, f + ".translation", source);
  if (const auto* u = Find(c, "unit_view")) {
    s.unit_view = ViewIndex(*u, f + ".unit_view", n, source);
    if (*s.unit_view == s.relative_to)
      FailField(source, f + ".unit_view",
                "must differ from relative_to (the unit is their distance)");
  }
  if (const auto* fp = Find(c, "focal_px")) s.focal_px = Focal(*fp, f + ".focal_px", source);
  return s;
}

OrbitSpec ParseOrbit(const nlohmann::json& j, const std::string& field, int n,
                     const std::string& source) {
  RejectUnknownFields(j, field, {"orbit"}, source);
  const std::string f = field + ".orbit";
  const auto& o = j["orbit"];
  RejectUnknownFields(o, f, {"from", "azimuth_deg", "elevation_deg", "dolly", "pan", "focal_px"},
                      source);
  OrbitSpec s;
  if (!Find(o, "from")) FailField(source, f + ".from", "missing (the view the orbit starts from)");
  s.from = ViewIndex(o["from"], f + ".from", n, source);
  if (const auto* a = Find(o, "azimuth_deg"))
    s.azimuth_deg = Number(*a, f + ".azimuth_deg", source);
  if (const auto* e = Find(o, "elevation_deg")) {
    s.elevation_deg = Number(*e, f + ".elevation_deg", source);
    if (std::abs(s.elevation_deg) >= 90.0)
      FailField(source, f + ".elevation_deg", "must be in (-90, 90), got " + e->dump());
  }
  if (const auto* d = Find(o, "dolly")) {
    s.dolly = Number(*d, f + ".dolly", source);
    if (std::abs(s.dolly) > 1000.0)
      FailField(source, f + ".dolly", "is absurdly large (accepted: |d| <= 1000)");
  }
  if (const auto* p = Find(o, "pan")) {
    if (!p->is_array() || p->size() != 2)
      FailField(source, f + ".pan", "must be two numbers [x, y]");
    s.pan = {Number((*p)[0], f + ".pan[0]", source), Number((*p)[1], f + ".pan[1]", source)};
    if (s.pan.cwiseAbs().maxCoeff() > 1000.0)
      FailField(source, f + ".pan", "is absurdly large (accepted: |x| <= 1000)");
  }
  if (const auto* fp = Find(o, "focal_px")) s.focal_px = Focal(*fp, f + ".focal_px", source);
  return s;
}

int ParseSize(const nlohmann::json& v, const std::string& key, const std::string& source) {
  const bool integral =
      v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                v.get<double>() == std::floor(v.get<double>()));
  if (!integral) FailField(source, key, "must be an integer, got " + v.dump().substr(0, 60));
  const double d = v.get<double>();
  if (d < 1 || d > kMaxNovelImageSide)
    FailField(source, key,
              "must be in [1, " + std::to_string(kMaxNovelImageSide) + "], got " + v.dump());
  return int(d);
}

}  // namespace

const char* InterpolationMethodName(InterpolationMethod m) {
  return m == InterpolationMethod::kRectified ? "rectified" : "direct";
}

const char* ViewFormName(const ViewSpec& spec) {
  static const char* names[] = {"between", "blend", "camera", "orbit"};
  return names[spec.index()];
}

bool NeedsCalibration(const ViewSpec& spec) {
  if (const auto* b = std::get_if<BetweenSpec>(&spec))
    return b->method == InterpolationMethod::kRectified;
  return std::holds_alternative<CameraSpec>(spec) || std::holds_alternative<OrbitSpec>(spec);
}

int ReferenceView(const ViewSpec& spec) {
  if (const auto* b = std::get_if<BetweenSpec>(&spec)) return b->i;
  if (const auto* b = std::get_if<BlendSpec>(&spec))
    return int(std::max_element(b->weights.begin(), b->weights.end()) - b->weights.begin());
  if (const auto* c = std::get_if<CameraSpec>(&spec)) return c->relative_to;
  return std::get<OrbitSpec>(spec).from;
}

void RejectUnknownFields(const nlohmann::json& doc, const std::string& field,
                         const std::set<std::string>& allowed, const std::string& source) {
  if (!doc.is_object())
    FailField(source, field.empty() ? "(document)" : field,
              "must be a JSON object, got " + std::string(doc.type_name()));
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (!allowed.count(it.key())) {
      const std::string f = field.empty() ? it.key() : field + "." + it.key();
      FailField(source, f, "unknown field (accepted here: " + Join(allowed) + ")");
    }
}

ViewSpec ParseViewSpec(const nlohmann::json& j, const std::string& field, int num_views) {
  if (!j.is_object())
    FailField("", field,
              "must be a view object: {\"between\": [i, j], \"t\": T}, {\"blend\": [...]}, "
              "{\"camera\": {...}} or {\"orbit\": {...}}");
  std::vector<std::string> forms;
  for (const char* k : {"between", "blend", "camera", "orbit"})
    if (j.contains(k)) forms.push_back(k);
  if (forms.size() != 1) {
    if (forms.empty()) {
      for (auto it = j.begin(); it != j.end(); ++it)
        FailField("", field + "." + it.key(),
                  "unknown field (a view is one of between, blend, camera, orbit)");
      FailField("", field, "is empty (a view is one of between, blend, camera, orbit)");
    }
    FailField("", field, "names two forms (" + forms[0] + " and " + forms[1] + "); give one");
  }
  if (forms[0] == "between") return ParseBetween(j, field, num_views, "");
  if (forms[0] == "blend") return ParseBlend(j, field, num_views, "");
  if (forms[0] == "camera") return ParseCamera(j, field, num_views, "");
  return ParseOrbit(j, field, num_views, "");
}

nlohmann::json ViewSpecToJson(const ViewSpec& spec) {
  if (const auto* b = std::get_if<BetweenSpec>(&spec))
    return {{"between", {b->i, b->j}}, {"t", b->t}, {"method", InterpolationMethodName(b->method)}};
  if (const auto* b = std::get_if<BlendSpec>(&spec)) return {{"blend", b->weights}};
  if (const auto* c = std::get_if<CameraSpec>(&spec)) {
    nlohmann::json R = nlohmann::json::array();
    for (int r = 0; r < 3; ++r)
      R.push_back({c->rotation(r, 0), c->rotation(r, 1), c->rotation(r, 2)});
    nlohmann::json cam = {
        {"relative_to", c->relative_to},
        {"rotation", R},
        {"translation", {c->translation.x(), c->translation.y(), c->translation.z()}}};
    if (c->unit_view) cam["unit_view"] = *c->unit_view;
    if (c->focal_px) cam["focal_px"] = *c->focal_px;
    return {{"camera", cam}};
  }
  const auto& o = std::get<OrbitSpec>(spec);
  nlohmann::json orbit = {{"from", o.from},
                          {"azimuth_deg", o.azimuth_deg},
                          {"elevation_deg", o.elevation_deg},
                          {"dolly", o.dolly},
                          {"pan", {o.pan.x(), o.pan.y()}}};
  if (o.focal_px) orbit["focal_px"] = *o.focal_px;
  return {{"orbit", orbit}};
}

void ParseRequestCommon(const nlohmann::json& doc, const std::string& source, int num_views,
                        ViewRequest* r) {
  if (const auto* w = Find(doc, "width")) r->width = ParseSize(*w, "width", source);
  if (const auto* h = Find(doc, "height")) r->height = ParseSize(*h, "height", source);
  if (r->width.has_value() != r->height.has_value())
    FailField(source, r->width ? "height" : "width",
              "missing (give both width and height, or neither)");
  if (const auto* s = Find(doc, "sources")) {
    if (!s->is_array() || s->empty())
      FailField(source, "sources",
                "must be a non-empty array of view indices, got " + s->dump().substr(0, 60));
    std::vector<int> v;
    for (size_t k = 0; k < s->size(); ++k) {
      const int idx = ViewIndex((*s)[k], "sources[" + std::to_string(k) + "]", num_views, source);
      if (std::find(v.begin(), v.end(), idx) != v.end())
        FailField(source, "sources[" + std::to_string(k) + "]",
                  "duplicate view index " + std::to_string(idx));
      v.push_back(idx);
    }
    if (v.size() < 2)
      throw GeometryError(Prefix(source) +
                              "sources: at least two source views are needed (points are "
                              "transferred from pairs)",
                          "sources");
    r->sources = v;
  }
  if (const auto* m = Find(doc, "method")) {
    if (!m->is_string())
      FailField(source, "method", "must be a string, got " + m->dump().substr(0, 60));
    r->method = m->get<std::string>();
  }
}

ViewRequest ParseViewRequest(const nlohmann::json& doc, const std::string& source, int num_views,
                             const std::set<std::string>& extra_fields) {
  std::set<std::string> allowed = {"width", "height", "view", "sources", "method"};
  allowed.insert(extra_fields.begin(), extra_fields.end());
  RejectUnknownFields(doc, "", allowed, source);
  ViewRequest r;
  ParseRequestCommon(doc, source, num_views, &r);
  const auto* view = Find(doc, "view");
  if (!view) FailField(source, "view", "missing (the view specification, proto/view.schema.json)");
  try {
    r.view = ParseViewSpec(*view, "view", num_views);
  } catch (const GeometryError& e) {
    throw GeometryError(Prefix(source) + e.what(), e.field());
  } catch (const InputError& e) {
    throw InputError(Prefix(source) + e.what(), e.field());
  }
  return r;
}

void FailField(const std::string& source, const std::string& field, const std::string& what) {
  throw InputError(Prefix(source) + field + ": " + what, field);
}

}  // namespace sv::views
