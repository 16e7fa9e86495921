// View specifications (proto/view.schema.json): the ways to ask for a novel view without typing
// seed points, after the paper's section 6 ("we have tried three methods: 1) interpolating points
// from the rectified views using the method of [14]; 2) interpolating (extrapolating) points
// directly from source views; 3) picking points from a real view") and its section 7 (a view "at
// a specific location and viewing direction", which needs a self-calibration):
//
//   {"between": [i, j], "t": T, "method": "direct" | "rectified"}   any real T; 0 = view i, 1 = j
//   {"blend": [w_0, ..., w_{n-1}]}                                  one weight per view, sum 1
//   {"camera": {"relative_to": i, "rotation": R, "translation": t, "unit_view": j, "focal_px": f}}
//   {"orbit": {"from": i, "azimuth_deg": a, "elevation_deg": e, "dolly": d, "pan": [x, y],
//              "focal_px": f}}
//
// A view request wraps one with the novel image's size and optional sources and transfer method:
// {"width", "height", "view", "sources", "method"} (the body of POST /v1/scenes/{name}/seeds, the
// file of `sparseview seeds|render --view-spec`). Parsing is strict: an unknown field anywhere is
// an InputError naming it, so a typo never silently changes an image.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace sv::views {

enum class InterpolationMethod { kDirect, kRectified };
const char* InterpolationMethodName(InterpolationMethod m);

// Points interpolated (or extrapolated) between views i and j: x = (1 - t) x_i + t x_j, directly
// or in the rectified pair (Seitz-Dyer view morphing).
struct BetweenSpec {
  int i = 0;
  int j = 1;
  double t = 0.5;
  InterpolationMethod method = InterpolationMethod::kDirect;
};

// Direct interpolation among several views: x = sum_v w_v x_v over the points every view with a
// non-zero weight sees. Weights sum to 1; negative weights extrapolate.
struct BlendSpec {
  std::vector<double> weights;
};

// A pinhole camera given in view `relative_to`'s camera frame (x right, y down, z forward): a
// point's novel-camera coordinates are R x_i + t, t in units of the distance between the centres
// of views relative_to and unit_view (absent: the scene unit, the median camera-to-target
// distance); focal length in pixels of the requested image, principal point at its centre
// (absent: view relative_to's self-calibrated focal length, scaled to the requested width).
struct CameraSpec {
  int relative_to = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::optional<int> unit_view;
  std::optional<double> focal_px;
};

// What a viewer's orbit control needs, relative to view `from`: the camera turned rigidly about
// the scene centre (the self-calibration's target) by azimuth (about the scene's up axis; positive
// moves the camera to its right) after elevation (about the camera's right axis; positive moves
// it up), then moved along its own optical axis by `dolly` (positive: forward) and in its own
// image plane by `pan` (x right, y down), both in scene units (median camera-to-target distance).
struct OrbitSpec {
  int from = 0;
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  double dolly = 0.0;
  Eigen::Vector2d pan = Eigen::Vector2d::Zero();
  std::optional<double> focal_px;
};

using ViewSpec = std::variant<BetweenSpec, BlendSpec, CameraSpec, OrbitSpec>;

// "between", "blend", "camera", "orbit".
const char* ViewFormName(const ViewSpec& spec);
// Whether the form needs the self-calibration (metric cameras).
bool NeedsCalibration(const ViewSpec& spec);
// The view whose size is the default novel size: i, the largest weight, relative_to, from.
int ReferenceView(const ViewSpec& spec);

// Parses the view object at `field` ("view", "keyframes[2].view"); InputError naming the field
// for anything malformed or unknown. `num_views` bounds the view indices (GeometryError for an
// index past the scene's views, as for seeds documents' sources).
ViewSpec ParseViewSpec(const nlohmann::json& j, const std::string& field, int num_views);
nlohmann::json ViewSpecToJson(const ViewSpec& spec);

struct ViewRequest {
  std::optional<int> width;  // Absent: the reference view's size.
  std::optional<int> height;
  ViewSpec view;
  std::optional<std::vector<int>> sources;
  std::optional<std::string> method;  // Transfer method, passed on to the seeds document.
};

// Parses {"width", "height", "view", "sources", "method"} plus the caller's `extra_fields` (e.g.
// the render options, which the caller parses itself); `source` names the document in messages.
ViewRequest ParseViewRequest(const nlohmann::json& doc, const std::string& source, int num_views,
                             const std::set<std::string>& extra_fields = {});

// The fields a view request shares with a camera path (width, height, sources, method), into `r`.
void ParseRequestCommon(const nlohmann::json& doc, const std::string& source, int num_views,
                        ViewRequest* request);

// Throws the InputError "<source>: <field>: <what>" naming `field` (the source part left out when
// `source` is empty): how view specifications and camera paths report a bad field.
[[noreturn]] void FailField(const std::string& source, const std::string& field,
                            const std::string& what);

// InputError naming `field` unless `doc` is an object whose keys are all in `allowed`.
void RejectUnknownFields(const nlohmann::json& doc, const std::string& field,
                         const std::set<std::string>& allowed, const std::string& source = "");

}  // namespace sv::views
