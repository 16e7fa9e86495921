// `import colmap` against ground truth: a COLMAP model written from a synthetic scene's true
// cameras (the observations projected by COLMAP's own pinhole convention, the centre of the
// top-left pixel at (0.5, 0.5)) must import to the synthetic scene's ids and exact positions in
// sparseview's convention (centre at (0, 0)) to 1e-6 px; the text and binary forms give the same
// scene; corrupt models are refused naming the file and the line (or record).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/colmap/colmap_import.h"
#include "core/colmap/colmap_model.h"
#include "core/scene/scene_io.h"
#include "core/synth/synth.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "tests/testing/testing.h"

namespace sv::colmap {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  synth::SynthScene synth;
  ::sv::testing::TempDir dir;
  Model model;
  fs::path images() const { return dir.path() / "images"; }
};

// Image ids 30, 20, 10 for views 0, 1, 2 (COLMAP's ids need not follow the names); point ids =
// world ids + 100 (not contiguous from 0); every view also has observations without a 3-D point.
std::unique_ptr<Fixture> MakeFixture() {
  auto f = std::make_unique<Fixture>();
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.render = false;
  f->synth = synth::Synthesize(o);
  fs::create_directories(f->images());
  Model& m = f->model;
  for (size_t v = 0; v < f->synth.views.size(); ++v) {
    const synth::PinholeCamera& cam = f->synth.views[v].camera;
    const std::uint32_t image_id = std::uint32_t(30 - 10 * v), camera_id = std::uint32_t(v + 1);
    // COLMAP's pinhole: x = fx X/Z + cx with the top-left pixel centre at (0.5, 0.5), so its cx
    // is sparseview's plus 0.5.
    Camera c{camera_id,
             "PINHOLE",
             std::uint64_t(cam.width),
             std::uint64_t(cam.height),
             {cam.K(0, 0), cam.K(1, 1), cam.K(0, 2) + 0.5, cam.K(1, 2) + 0.5}};
    m.cameras[camera_id] = c;
    const Eigen::Quaterniond q(cam.R);
    Image im;
    im.id = image_id;
    im.qvec = {q.w(), q.x(), q.y(), q.z()};
    im.tvec = cam.t;
    im.camera_id = camera_id;
    im.name = "view_" + std::to_string(v) + ".png";
    for (const ViewPoint& p : f->synth.views[v].points_exact) {
      const Eigen::Vector3d& X = f->synth.world.points[size_t(p.id)];
      const Eigen::Vector3d Xc = cam.R * X + cam.t;
      const double x = c.params[0] * Xc.x() / Xc.z() + c.params[2];
      const double y = c.params[1] * Xc.y() / Xc.z() + c.params[3];
      const std::uint64_t pid = std::uint64_t(p.id) + 100;
      im.points2D.push_back({x + 3.0, y, kInvalidPoint3D});  // A keypoint with no 3-D point.
      auto& pt = m.points3D[pid];
      pt.id = pid;
      pt.xyz = X;
      pt.track.push_back({image_id, std::uint32_t(im.points2D.size())});
      im.points2D.push_back({x, y, std::int64_t(pid)});
    }
    m.images[image_id] = im;
    cv::imwrite((f->images() / im.name).string(),
                cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar(90, 120, 150)));
  }
  return f;
}

ImportOptions NoEdges() {
  ImportOptions o;
  o.edges = false;
  return o;
}

TEST(ColmapImport, IdsAndPositionsRoundTripWithTheHalfPixelConvention) {
  const auto f = MakeFixture();
  WriteModelText(f->model, f->dir / "text");
  const ImportedScene imported = ImportModel(f->dir / "text", f->images(), NoEdges());
  const Scene& scene = imported.scene;
  ASSERT_EQ(scene.views.size(), 3u);
  double worst = 0.0;
  for (size_t v = 0; v < 3; ++v) {
    const auto& truth = f->synth.views[v].points_exact;  // sparseview convention.
    ASSERT_EQ(scene.views[v].points.size(), truth.size()) << "view " << v;
    for (size_t k = 0; k < truth.size(); ++k) {
      const ViewPoint& p = scene.views[v].points[k];
      EXPECT_EQ(p.id, truth[k].id + 100);
      worst = std::max({worst, std::abs(p.x - truth[k].x), std::abs(p.y - truth[k].y)});
    }
    EXPECT_EQ(scene.views[v].image, "00" + std::to_string(v) + ".png");
  }
  std::printf("[colmap] worst position error %.3g px over %d observations\n", worst,
              imported.report.observations);
  EXPECT_LE(worst, 1e-6);
  // The views follow the NAMEs, not the image ids (30, 20, 10).
  EXPECT_EQ(scene.extra["imported_from"]["images"][0]["image_id"], 30);
}

TEST(ColmapImport, TextAndBinaryGiveTheSameScene) {
  const auto f = MakeFixture();
  WriteModelText(f->model, f->dir / "text");
  WriteModelBinary(f->model, f->dir / "bin");
  Format used = Format::kAuto;
  const Model text = ReadModel(f->dir / "text", Format::kAuto, &used);
  EXPECT_EQ(used, Format::kText);
  const Model bin = ReadModel(f->dir / "bin", Format::kAuto, &used);
  EXPECT_EQ(used, Format::kBinary);
  EXPECT_EQ(text.images.size(), bin.images.size());
  EXPECT_EQ(text.points3D.size(), bin.points3D.size());
  // The default scene name is the model folder's ("text", "bin"): give both the same one.
  ImportOptions o = NoEdges();
  o.name = "same";
  nlohmann::json a = SceneToJson(ImportModel(f->dir / "text", f->images(), o).scene);
  nlohmann::json b = SceneToJson(ImportModel(f->dir / "bin", f->images(), o).scene);
  EXPECT_EQ(a["imported_from"]["model"], "text");
  EXPECT_EQ(b["imported_from"]["model"], "binary");
  a["imported_from"].erase("model");
  b["imported_from"].erase("model");
  EXPECT_EQ(a, b);
}

// The message of the InputError `fn` throws.
template <class Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Replaces line `line` (1-based) of `file`.
void ReplaceLine(const fs::path& file, int line, const std::string& text) {
  std::ifstream in(file);
  std::string all, l;
  for (int k = 1; std::getline(in, l); ++k)
    all += (k == line ? text : l) + "\n";
  in.close();
  WriteFileAtomic(file, all);
}

TEST(ColmapImport, CorruptModelsAreRefusedNamingFileAndLine) {
  const auto f = MakeFixture();
  const fs::path t = f->dir / "text";
  const auto import = [&] { ImportModel(t, f->images(), NoEdges()); };
  // Line 5 of images.txt is the first image (after 4 comment lines); line 6 its observations.
  WriteModelText(f->model, t);
  ReplaceLine(t / "images.txt", 5, "10 1 0 0 zero 0 0 0 3 view_2.png");
  std::string e = ErrorOf(import);
  EXPECT_NE(e.find("images.txt:5"), std::string::npos) << e;
  EXPECT_NE(e.find("QZ"), std::string::npos) << e;

  WriteModelText(f->model, t);
  ReplaceLine(t / "images.txt", 6, "1.5 2.5 -1 3.5");
  e = ErrorOf(import);
  EXPECT_NE(e.find("images.txt:6"), std::string::npos) << e;
  EXPECT_NE(e.find("multiple of 3"), std::string::npos) << e;

  WriteModelText(f->model, t);
  ReplaceLine(t / "cameras.txt", 4, "1 PINHOLE_SQUARE 768 576 700 700 384 288");
  e = ErrorOf(import);
  EXPECT_NE(e.find("cameras.txt:4"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown camera model"), std::string::npos) << e;

  WriteModelText(f->model, t);
  ReplaceLine(t / "points3D.txt", 4,
              std::to_string(f->model.points3D.begin()->first) + " 0 0 0 1 2 3 0.5 99 0");
  e = ErrorOf(import);
  EXPECT_NE(e.find("points3D.txt:4"), std::string::npos) << e;
  EXPECT_NE(e.find("image 99"), std::string::npos) << e;

  // An observation off its image.
  Model off = f->model;
  off.images.begin()->second.points2D[1].x = 5000;
  WriteModelText(off, t);
  e = ErrorOf(import);
  EXPECT_NE(e.find("images.txt:5"), std::string::npos) << e;
  EXPECT_NE(e.find("outside"), std::string::npos) << e;

  // Binary: truncated images.bin names the record it stopped in.
  const fs::path b = f->dir / "bin";
  WriteModelBinary(f->model, b);
  const std::string bytes = ReadFile(b / "images.bin");
  WriteFileAtomic(b / "images.bin", bytes.substr(0, bytes.size() - 100));
  e = ErrorOf([&] { ImportModel(b, f->images(), NoEdges()); });
  EXPECT_NE(e.find("images.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("image 3 of 3"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;

  // A missing image names the NAME and where the model gives it.
  WriteModelText(f->model, t);
  fs::remove(f->images() / "view_1.png");
  e = ErrorOf(import);
  EXPECT_NE(e.find("view_1.png"), std::string::npos) << e;
  EXPECT_NE(e.find("images.txt:"), std::string::npos) << e;
}

TEST(ColmapCli, ImportWritesALoadableSceneAndRefusesACorruptModel) {
  const auto f = MakeFixture();
  WriteModelBinary(f->model, f->dir / "sparse" / "0");
  const fs::path out = f->dir / "scene";
  auto r = ::sv::testing::RunCli({"import", "colmap", (f->dir / "sparse" / "0").string(),
                                  "--images", f->images().string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("COLMAP binary model: 3 images"), std::string::npos) << r.out;
  const Scene scene = LoadScene(out);
  EXPECT_EQ(scene.views.size(), 3u);
  EXPECT_EQ(scene.views[0].points.size(), f->synth.views[0].points_exact.size());

  WriteModelText(f->model, f->dir / "bad");
  ReplaceLine(f->dir / "bad" / "points3D.txt", 5, "oops");
  r = ::sv::testing::RunCli({"import", "colmap", (f->dir / "bad").string(), "--images",
                             f->images().string(), "--out", (f->dir / "scene2").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("points3D.txt:5"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f->dir / "scene2"));
}

}  // namespace
}  // namespace sv::colmap
