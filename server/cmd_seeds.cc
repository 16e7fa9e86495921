// `sparseview seeds SCENE_DIR --view I [--sources 0,2] [--fraction 0.5] [--seed 1] --out FILE`:
// writes the seeds document that makes view I the novel view, rendered from the other views (or
// --sources): the points of view I that every source sees, a random --fraction of them (the
// protocol of ../shared/data/README.md: half, or 5%), with "sources" set. Rendering it and
// comparing with view I's real image is the quickest check of a scene.
// `sparseview seeds SCENE_DIR --view-spec FILE --out FILE [--report REPORT.json]`: the seeds of a
// view specification (core/views, proto/view.schema.json: between two views, a blend, a camera
// at a pose, an orbit), with its validity report.
// `sparseview seeds SCENE_DIR --photo IMAGE [--sources 0,2] --out FILE`: the seeds that render the
// viewpoint of a real photo that is not in the scene (core/photos/photo_seeds.h): its features
// matched to the sources, verified by the epipolar geometry; refused when it does not show the
// scene.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/photos/photo_io.h"
#include "core/photos/photo_seeds.h"
#include "core/scene/scene_io.h"
#include "core/transfer/scene_geometry.h"
#include "core/transfer/seeds.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/views/view_seeds.h"
#include "server/commands.h"

namespace sv::cli {
namespace {

struct SeedsArgs {
  std::string scene_dir;
  int view = -1;
  std::string photo;
  std::vector<int> sources;
  double fraction = 1.0;
  std::uint64_t seed = 1;
  std::string out;
  std::string view_spec;
  std::string report;
};

void RunViewSpec(const SeedsArgs& a, const Scene& scene) {
  const views::ViewRequest request = ReadViewRequest(a.view_spec, scene, a.sources);
  // Only the pairs the request uses.
  const SceneGeometry geometry = ComputeSceneGeometry(scene, {.eager = false});
  const views::CalibrationCache calibrations;
  const views::ViewSeeds s = views::SeedsForView({scene, geometry, calibrations}, request);
  WriteFileAtomic(a.out, s.document.dump(1) + "\n");
  if (!a.report.empty()) WriteFileAtomic(a.report, s.report.dump(2) + "\n");
  PrintViewReport(s.report);
  std::printf("seeds: %zu seeds (%dx%d) written to %s%s%s\n", s.document["seeds"].size(), s.width,
              s.height, a.out.c_str(), a.report.empty() ? "" : ", report to ", a.report.c_str());
}

void RunSeeds(const SeedsArgs& a) {
  if (int(a.view >= 0) + int(!a.photo.empty()) + int(!a.view_spec.empty()) != 1)
    throw InputError(
        "give exactly one of --view I (a source view's own points), --view-spec FILE (a view "
        "specification) and --photo IMAGE (a photo that is not in the scene)",
        !a.photo.empty()       ? "photo"
        : !a.view_spec.empty() ? "view-spec"
                               : "view");
  if (!a.report.empty() && a.view_spec.empty()) throw InputError("--report goes with --view-spec");
  if (!a.photo.empty()) {
    const photos::Photo photo = photos::LoadPhoto(a.photo);
    const Scene scene = LoadScene(a.scene_dir);
    const photos::PhotoSeeds seeds = photos::SeedsFromPhoto(scene, photo.bgr, a.sources);
    WriteFileAtomic(a.out, seeds.document.dump(1) + "\n");
    const photos::PhotoSeedsReport& r = seeds.report;
    for (const photos::SourceMatchReport& s : r.sources)
      std::printf(
          "  view %d: %d SIFT matches, %d consistent with F (RMS %.2f px)%s%s\n", s.view, s.matches,
          s.inliers, s.rms_px,
          s.verified ? (", " + std::to_string(s.corner_matches) + " points matched").c_str() : "",
          s.note.empty() ? "" : (" [" + s.note + "]").c_str());
    std::printf(
        "seeds: photo %s (%dx%d) from views %s: %d seeds written to %s (%d points matched; "
        "refused: "
        "%d where sources disagree, %d off an epipolar line, %d seen by one source only) in "
        "%.0f ms\n",
        a.photo.c_str(), r.width, r.height, seeds.document["sources"].dump().c_str(), r.seeds,
        a.out.c_str(), r.candidates, r.disagree, r.off_epipolar, r.single_source, r.ms);
    return;
  }
  LoadSceneOptions lo;
  lo.decode_images = false;
  const Scene scene = LoadScene(a.scene_dir, lo);
  if (!a.view_spec.empty()) return RunViewSpec(a, scene);
  const nlohmann::json doc = SeedsFromView(scene, a.view, a.sources, a.fraction, a.seed);
  WriteFileAtomic(a.out, doc.dump(1) + "\n");
  std::printf("seeds: view %d from views %s: %zu seeds written to %s\n", a.view,
              doc["sources"].dump().c_str(), doc["seeds"].size(), a.out.c_str());
}

}  // namespace

void AddSeedsCommand(CLI::App& app) {
  auto args = std::make_shared<SeedsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "seeds",
      "write the seeds document of a view: a source view from the others (--view), a view "
      "specification (--view-spec), or the viewpoint of a real photo that is not in the scene "
      "(--photo)");
  cmd->add_option("scene_dir", args->scene_dir, "scene directory (scene.json)")->required();
  cmd->add_option("--view", args->view, "the view to make novel (its own points as seeds)");
  cmd->add_option("--view-spec", args->view_spec,
                  "view specification file (proto/view.schema.json): {\"width\", \"height\", "
                  "\"view\": {\"between\": [0, 1], \"t\": 0.5, \"method\": \"rectified\"}} "
                  "or a bare view object");
  cmd->add_option("--report", args->report,
                  "with --view-spec: write the validity report (sources, one-camera residual)");
  cmd->add_option("--photo", args->photo,
                  "a photo of the scene (jpg, png, pgm) whose viewpoint to render: its features "
                  "are matched to the sources and verified by the epipolar geometry");
  cmd->add_option("--sources", args->sources, "source views (default: every other view)")
      ->delimiter(',');
  cmd->add_option("--fraction", args->fraction,
                  "share of the points seen by every source to use as seeds (--view)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed of the selection (--view)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "seeds document to write")->required();
  cmd->callback([args] { RunSeeds(*args); });
}

}  // namespace sv::cli
