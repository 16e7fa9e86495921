// The view-specification routes called without sockets, on the demo scene (synthetic house,
// 3 views, known focal length 700 px): POST /seeds answers the seeds document and its report, and
// that answer renders as it is; POST /render with "view"; strict bodies (unknown fields 400 naming
// the field, on every route that takes a JSON body); POST /movie answers an MP4 that FFmpeg
// decodes with the expected frames, and is refused with 413 above the movie limit before it is
// queued; the scene summary carries the self-calibration.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <future>
#include <opencv2/imgcodecs.hpp>

#include "core/movie/mp4.h"
#include "core/synth/synth.h"
#include "server/http/log.h"
#include "server/http/service.h"
#include "tests/server/quiet_log.h"
#include "tests/server/response_checks.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::server {
namespace {

using nlohmann::json;
using ::sv::testing::TempDir;

struct Fixture {
  explicit Fixture(ServiceOptions so = {})
      : engine(EngineOptions{}),
        store(
            [&] {
              SceneStoreOptions o;
              o.data_dir = data.path();
              o.demo_on_first_start = false;
              return o;
            }(),
            [this](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog()),
        render_queue("render", 1, 8, [this] { return engine.CreateWorkerState(); }),
        upload_queue("upload", 1, 4),
        service(so, store, engine, render_queue, upload_queue, metrics, QuietLog()) {
    store.Open();
    store.LoadAll();
    TempDir demo;
    Engine::WriteDemoScene(demo.path());
    const Response put = Call("PUT", "/v1/scenes/demo", ::sv::testing::TarOfDirectory(demo.path()),
                              {{"content-type", "application/x-tar"}});
    EXPECT_EQ(put.status, 201) << put.body;
  }
  Response Call(const std::string& method, const std::string& target, std::string body = "",
                std::map<std::string, std::string> headers = {}) {
    Request r;
    r.method = method;
    r.target = target;
    r.body = std::move(body);
    r.headers = std::move(headers);
    std::promise<Response> p;
    auto f = p.get_future();
    service.Handle(std::move(r), [&p](Response x) { p.set_value(std::move(x)); });
    return f.get();
  }
  Response Post(const std::string& op, const json& body) {
    return Call("POST", "/v1/scenes/demo/" + op, body.dump(),
                {{"content-type", "application/json"}});
  }

  TempDir data;
  Engine engine;
  SceneStore store;
  WorkQueue render_queue;
  WorkQueue upload_queue;
  Metrics metrics;
  Service service;
};

const json kRectified = {{"width", 384},
                         {"height", 288},
                         {"view", {{"between", {0, 1}}, {"t", 0.5}, {"method", "rectified"}}}};

TEST(ViewRoutes, SummaryCarriesTheSelfCalibration) {
  Fixture f;
  // The demo scene has no noise but carries T-junction marks (core/synth/tjunctions.h): points
  // where an edge disappears behind another, matched like corners although they are not images
  // of one 3-D point, so its reprojection RMS is not zero; its focal length is still the true
  // 700 px. The same house without the marks: every point a 3-D point, RMS zero.
  TempDir plain;
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouseOccluded;
  synth::WriteSynthScene(synth::Synthesize(o), plain.path());
  const Response put =
      f.Call("PUT", "/v1/scenes/plain", ::sv::testing::TarOfDirectory(plain.path()),
             {{"content-type", "application/x-tar"}});
  ASSERT_EQ(put.status, 201) << put.body;
  for (const std::string name : {"demo", "plain"}) {
    SCOPED_TRACE(name);
    const Response r = f.Call("GET", "/v1/scenes/" + name);
    ASSERT_EQ(r.status, 200);
    const json c = json::parse(r.body)["self_calibration"];
    ASSERT_TRUE(c["ok"].get<bool>()) << c.dump();
    ASSERT_EQ(c["views"].size(), 3u);
    for (const auto& v : c["views"])
      EXPECT_NEAR(v["focal_px"].get<double>(), 700.0, 0.7) << c.dump();
    std::printf("%s: self-calibration RMS %.3f px, %d outliers dropped\n", name.c_str(),
                c["rms_px"].get<double>(), c["outliers"].get<int>());
    if (name == "plain") {
      EXPECT_LT(c["rms_px"].get<double>(), 0.01);
    }
  }
}

// Beyond 6 views the self-calibration is left to the first request that needs it: the summary
// says so, and a camera view still gets seeds (computed then).
TEST(ViewRoutes, ALargerSceneCalibratesOnFirstUse) {
  Fixture f;
  TempDir seven;
  synth::SynthOptions o;
  o.preset = synth::Preset::kHouse;
  o.path.num_views = 7;
  synth::WriteSynthScene(synth::Synthesize(o), seven.path());
  ASSERT_EQ(f.Call("PUT", "/v1/scenes/seven", ::sv::testing::TarOfDirectory(seven.path()),
                   {{"content-type", "application/x-tar"}})
                .status,
            201);
  const json summary = json::parse(f.Call("GET", "/v1/scenes/seven").body);
  EXPECT_TRUE(summary["self_calibration"]["deferred"].get<bool>()) << summary.dump();
  EXPECT_TRUE(summary["self_calibration"]["ok"].is_null());
  EXPECT_TRUE(summary["engine"]["precompute_ms"].contains("self_calibration"));
  const json body = {{"width", 384},
                     {"height", 288},
                     {"view",
                      {{"camera",
                        {{"relative_to", 0},
                         {"rotation", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
                         {"translation", {0.5, 0, 0}},
                         {"unit_view", 1}}}}}};
  const Response r =
      f.Call("POST", "/v1/scenes/seven/seeds", body.dump(), {{"content-type", "application/json"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_GE(json::parse(r.body)["seeds"].size(), 20u);
}

TEST(ViewRoutes, SeedsAnswerRendersAsItIs) {
  Fixture f;
  const Response s = f.Post("seeds", kRectified);
  ASSERT_EQ(s.status, 200) << s.body;
  EXPECT_NE(HeaderOf(s, "Server-Timing").find("seeds;dur="), std::string::npos);
  const json doc = json::parse(s.body);
  EXPECT_EQ(doc["width"], 384);
  EXPECT_GE(doc["seeds"].size(), 20u);
  EXPECT_EQ(doc["sources"], json({0, 1}));
  const json& report = doc["report"];
  EXPECT_EQ(report["form"], "between");
  EXPECT_EQ(report["method"], "rectified");
  EXPECT_TRUE(report["physically_valid"].get<bool>()) << report.dump();
  EXPECT_LT(report["one_camera"]["rms_px"].get<double>(), 0.05);
  EXPECT_FALSE(report["sources_reason"].get<std::string>().empty());

  const Response by_seeds = f.Post("render", doc);
  const Response by_view = f.Post("render", kRectified);
  if (!f.engine.RenderAvailable()) {
    EXPECT_EQ(by_view.status, 503);
    GTEST_SKIP() << "no GL context: renders answer 503";
  }
  ASSERT_EQ(by_seeds.status, 200) << by_seeds.body;
  ASSERT_EQ(by_view.status, 200) << by_view.body;
  EXPECT_EQ(by_view.content_type, "image/png");
  const cv::Mat a = cv::imdecode(std::vector<uchar>(by_seeds.body.begin(), by_seeds.body.end()),
                                 cv::IMREAD_UNCHANGED);
  const cv::Mat b = cv::imdecode(std::vector<uchar>(by_view.body.begin(), by_view.body.end()),
                                 cv::IMREAD_UNCHANGED);
  EXPECT_EQ(a.cols, 384);
  EXPECT_EQ(a.rows, 288);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);  // The same seeds: the same pixels.
  EXPECT_EQ(HeaderOf(by_view, "X-Sparseview-Sources"), "0, 1");
}

TEST(ViewRoutes, UnknownFieldsAre400NamingTheField) {
  Fixture f;
  json body = kRectified;
  body["view"]["methd"] = "direct";
  ExpectError(f.Post("seeds", body), 400, "invalid_input", "view.methd");
  ExpectError(f.Post("render", body), 400, "invalid_input", "view.methd");
  body = kRectified;
  body["colour"] = "red";
  ExpectError(f.Post("seeds", body), 400, "invalid_input", "colour");
  ExpectError(f.Post("render", body), 400, "invalid_input", "colour");
  body = kRectified;
  body["format"] = "png";  // A render option is not a seeds field.
  ExpectError(f.Post("seeds", body), 400, "invalid_input", "format");
  // Seeds documents too, on /transfer and /render.
  json seeds = ::sv::testing::TooFewSeeds();
  seeds["sorces"] = json::array({0, 1});
  ExpectError(f.Post("transfer", seeds), 400, "invalid_input", "sorces");
  ExpectError(f.Post("render", seeds), 400, "invalid_input", "sorces");
  // A view index past the scene's views is the geometry's refusal, naming the field.
  body = kRectified;
  body["view"]["between"] = {0, 7};
  ExpectError(f.Post("seeds", body), 422, "geometry_refused", "view.between[1]");
  body = {{"view",
           {{"camera", {{"relative_to", 0}, {"rotation", {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}}}}}}};
  ExpectError(f.Post("seeds", body), 400, "invalid_input", "view.camera.rotation");
  // Looking away from the scene: no points in front of the camera.
  body = {{"view",
           {{"camera", {{"relative_to", 0}, {"rotation", {{-1, 0, 0}, {0, 1, 0}, {0, 0, -1}}}}}}}};
  ExpectError(f.Post("seeds", body), 422, "geometry_refused", "view");
}

json Movie(int width, int height, double fps, double seconds) {
  return {
      {"width", width},
      {"height", height},
      {"fps", fps},
      {"keyframes",
       {{{"time", 0}, {"view", {{"between", {0, 1}}, {"t", 0}, {"method", "rectified"}}}},
        {{"time", seconds / 2}, {"view", {{"between", {0, 1}}, {"t", 1}, {"method", "rectified"}}}},
        {{"time", seconds}, {"view", {{"orbit", {{"from", 1}, {"azimuth_deg", 6}}}}}}}}};
}

TEST(ViewRoutes, MovieIsAnMp4WithTheFramesAsked) {
  Fixture f;
  const Response r = f.Post("movie", Movie(192, 144, 8, 1.0));
  if (!f.engine.RenderAvailable()) {
    EXPECT_EQ(r.status, 503);
    GTEST_SKIP() << "no GL context";
  }
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "video/mp4");
  EXPECT_EQ(HeaderOf(r, "X-Sparseview-Frames"), "9");
  TempDir dir;
  { std::ofstream(dir / "m.mp4", std::ios::binary) << r.body; }
  const movie::VideoInfo info = movie::ProbeVideo(dir / "m.mp4");
  EXPECT_EQ(info.frames, 9);
  EXPECT_EQ(info.width, 192);
  EXPECT_EQ(info.height, 144);
  EXPECT_TRUE(info.faststart);
}

TEST(ViewRoutes, MovieLimitsAreCheckedBeforeQueueing) {
  ServiceOptions so;
  so.movie.max_megapixels = 1.0;
  so.movie.max_frames = 50;
  Fixture f(so);
  // 64x48 at 24 fps for 14 s: 337 frames, 1.04 megapixels.
  ExpectError(f.Post("movie", Movie(64, 48, 24, 14.0)), 413, "movie_too_large", "keyframes");
  ExpectError(f.Post("movie", Movie(64, 48, 24, 3.0)), 413, "movie_too_large", "keyframes");
  EXPECT_EQ(f.render_queue.depth(), 0u);  // Nothing was queued.
  EXPECT_EQ(f.render_queue.busy(), 0);
  ExpectError(f.Post("movie", Movie(65, 48, 4, 1.0)), 400, "invalid_input", "width");
  json bad = Movie(64, 48, 4, 1.0);
  bad["keyframes"][1]["time"] = 0;
  ExpectError(f.Post("movie", bad), 400, "invalid_input", "keyframes[1].time");
  bad = Movie(64, 48, 4, 1.0);
  bad["keyframes"][2]["view"]["orbit"]["azimuth"] = 6;
  ExpectError(f.Post("movie", bad), 400, "invalid_input", "keyframes[2].view.orbit.azimuth");
}

}  // namespace
}  // namespace sv::server
