// Command-line helpers shared by `sparseview seeds`, `render` and `movie` for view
// specifications (core/views): reading a --view-spec file and printing a view's validity report.
#include <cstdio>

#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/json_text.h"
#include "server/commands.h"

namespace sv::cli {

views::ViewRequest ReadViewRequest(const std::string& file, const Scene& scene,
                                   const std::vector<int>& sources) {
  nlohmann::json doc;
  try {
    doc = ParseJsonText(ReadFile(file));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file + ": not valid JSON: " + e.what());
  }
  // A bare view object is the view of a request with the reference view's size.
  if (doc.is_object() && !doc.contains("view"))
    for (const char* form : {"between", "blend", "camera", "orbit"})
      if (doc.contains(form)) {
        doc = nlohmann::json{{"view", doc}};
        break;
      }
  if (!sources.empty()) doc["sources"] = sources;  // The command line wins over the file.
  return views::ParseViewRequest(doc, file, int(scene.views.size()));
}

void PrintViewReport(const nlohmann::json& r) {
  std::string form = r.value("form", "?");
  if (r.contains("method")) form += " (" + r["method"].get<std::string>() + ")";
  std::printf("view: %s, %zu seeds, sources %s: %s\n", form.c_str(),
              r.value("seeds", std::size_t(0)),
              r.value("sources", nlohmann::json::array()).dump().c_str(),
              r.value("sources_reason", std::string("")).c_str());
  if (r.contains("one_camera") && r["one_camera"].value("ok", false))
    std::printf(
        "view: one camera fitted to the seeds: %.3f px RMS, %.3f px max over %d points (%s)\n",
        r["one_camera"]["rms_px"].get<double>(), r["one_camera"]["max_px"].get<double>(),
        r["one_camera"]["points"].get<int>(),
        r.value("physically_valid", false) ? "physically valid"
                                           : "not one camera's view: shapes bend");
  if (r.contains("camera"))
    std::printf("view: camera focal %.1f px; self-calibration of views %s, %.3f px RMS\n",
                r["camera"]["focal_px"].get<double>(), r["calibration"]["views"].dump().c_str(),
                r["calibration"]["rms_px"].get<double>());
  if (r.contains("rectification"))
    std::printf("view: rectified rows agree to %.3f px RMS\n",
                r["rectification"]["row_rms_px"].get<double>());
  for (const auto& w : r.value("warnings", nlohmann::json::array()))
    std::fprintf(stderr, "sparseview: warning: %s\n", w.get<std::string>().c_str());
}

}  // namespace sv::cli
