// The browser viewer (GET /, server/viewer) in Debian's real Chromium, headless, driven through
// the DevTools protocol by playwright-core (tests/js/viewer_test.mjs) against one running
// `sparseview serve` with its demo scene. Each test runs one scenario of the script, which prints
// what it measured in the browser (render requests in flight from the browser's network events,
// frames shown from the <img>'s src changes, images by SHA-256), and checks the issue's Done-when
// lines on it: a link opens its view; 10 slider positions give 10 different frames with at most
// one render request in flight; a camera drag changes the view and the fragment; a three-keyframe
// path downloads an MP4 that FFmpeg decodes here; bad links show inline errors; dragging keeps
// >= 15 interactive frames per second; the 375 px touch layout; axe-core finds no violation.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>

#include "core/movie/mp4.h"
#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kToken = "viewer-test-token";

class ViewerBrowser : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    home_ = new TempDir;
    ServerProcess::Options options;
    options.args = {"--token", kToken};
    server_ = new ServerProcess(home_->path() / "data", options);
    server_->WaitLoaded(60.0);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    delete home_;
    home_ = nullptr;
  }

  // Runs one scenario of tests/js/viewer_test.mjs; its JSON line, or a test failure.
  static json Run(const std::string& scenario, const fs::path& out, const Headers& env = {}) {
    std::vector<std::string> argv = {"/usr/bin/env"};
    for (const auto& [k, v] : env)
      argv.push_back(k + "=" + v);
    argv.insert(argv.end(),
                {"node", (ProtoDir() / ".." / "tests" / "js" / "viewer_test.mjs").string(),
                 "http://127.0.0.1:" + std::to_string(server_->port()), scenario, out.string()});
    const CommandResult r = RunCommand(argv);
    EXPECT_EQ(r.exit_code, 0) << scenario << ": " << r.out << "\n" << server_->Log();
    if (r.exit_code != 0) return json();
    // The last line is the scenario's JSON.
    const size_t end = r.out.find_last_not_of('\n');
    if (end == std::string::npos) return json();
    const size_t nl = r.out.rfind('\n', end);
    const size_t start = nl == std::string::npos ? 0 : nl + 1;
    return json::parse(r.out.substr(start, end - start + 1), nullptr, false);
  }

  static TempDir* home_;
  static ServerProcess* server_;
  TempDir out_;
};
TempDir* ViewerBrowser::home_ = nullptr;
ServerProcess* ViewerBrowser::server_ = nullptr;

TEST_F(ViewerBrowser, LinkOpensThatView) {
  const json r = Run("link", out_.path());
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["shown"]["view"], json::parse(R"({"between": [0, 1], "t": 0.5})"));
  EXPECT_EQ(r["shown"]["width"], 768);
  EXPECT_EQ(r["shown"]["height"], 576);
  // The frame shown is the server's render of that view, byte for byte, and not view 0 itself.
  EXPECT_EQ(r["direct"]["status"], 200);
  EXPECT_EQ(r["hash"], r["direct"]["hash"]);
  EXPECT_NE(r["hash"], r["view0"]["hash"]);
  EXPECT_EQ(r["hashAfter"], "#scene=demo&between=0,1&t=0.5");
  EXPECT_EQ(r["slider"], "0.5");
  EXPECT_EQ(r["error"], "");
  // Server-Timing stages and the plan's triangle counts, read from the response headers.
  EXPECT_TRUE(std::regex_search(r["timing"].get<std::string>(), std::regex(R"(draw [0-9.]+)")))
      << r["timing"];
  EXPECT_TRUE(std::regex_search(r["triangles"].get<std::string>(),
                                std::regex(R"(drawn=[1-9][0-9]*.*total=[1-9])")))
      << r["triangles"];
  EXPECT_LE(r["net"]["maxInFlight"], 1);
  // A rectified link: the method selected, view morphing's frame (not the direct one).
  EXPECT_EQ(r["rectified"], json::parse(R"({"between": [0, 1], "t": 0.5, "method": "rectified"})"));
  EXPECT_EQ(r["rectifiedMethod"], "rectified");
  EXPECT_NE(r["rectifiedHash"], r["hash"]);
}

TEST_F(ViewerBrowser, BlendPadSetsTheWeights) {
  const json r = Run("blend", out_.path());
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["linked"], json::parse(R"({"blend": [0.2, 0.3, 0.5]})"));
  // The dot on corner A (view 0): all the weight on view 0, in the fragment too.
  EXPECT_EQ(r["corner"], json::parse(R"({"blend": [1, 0, 0]})"));
  EXPECT_EQ(r["cornerFragment"], "#scene=demo&blend=1,0,0");
  EXPECT_NE(r["cornerHash"], r["linkedHash"]);
  // Past the edge B-C: A's weight negative (extrapolation); every blend sums to 1.
  EXPECT_LT(r["beyond"]["blend"][0].get<double>(), 0.0);
  for (const char* key : {"beyond", "typed"}) {
    double sum = 0.0;
    for (const json& w : r[key]["blend"])
      sum += w.get<double>();
    EXPECT_NEAR(sum, 1.0, 1e-9) << key;
  }
  EXPECT_EQ(r["typed"]["blend"][0], 0.6);  // The weight typed in the field.
  EXPECT_EQ(r["error"], "");
  EXPECT_LE(r["maxInFlight"], 1);
}

TEST_F(ViewerBrowser, TenSliderPositionsShowTenFramesOneRequestInFlight) {
  const json r = Run("slider", out_.path());
  ASSERT_TRUE(r.is_object());
  ASSERT_EQ(r["hashes"].size(), 10u);
  EXPECT_EQ(r["distinct"], 10) << r["hashes"];
  for (size_t k = 0; k < 10; ++k) {
    const std::string frag = r["fragments"][k];
    const double t = r["positions"][k];
    EXPECT_NE(frag.find("between=0,1&t=" + json(t).dump()), std::string::npos) << frag;
  }
  // The browser's own network events: never two render requests at once, also while 41 slider
  // inputs came 5 ms apart (fewer requests than inputs: the newest position won), and the
  // release shows the last position's still.
  EXPECT_EQ(r["maxInFlight"], 1);
  EXPECT_EQ(r["pageStats"]["maxInFlight"], 1);
  EXPECT_LT(r["sweep"]["renders"], r["sweep"]["inputs"]);
  EXPECT_EQ(r["sweep"]["last"]["view"]["t"], 1.5);
  // The fragment is replaced, not pushed: no history entry per move.
  EXPECT_EQ(r["historyAfter"], r["historyBefore"]);
}

TEST_F(ViewerBrowser, CameraDragChangesTheViewAndTheFragment) {
  const json r = Run("drag", out_.path());
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["start"]["view"], json::parse(R"({"orbit": {"from": 0}})"));
  EXPECT_NE(r["startHash"], r["endHash"]);
  EXPECT_NE(r["startFragment"], r["endFragment"]);
  const std::string frag = r["endFragment"];
  EXPECT_EQ(frag.rfind("#scene=demo&camera=", 0), 0u) << frag;
  const json& orbit = r["cameraSpec"]["orbit"];
  EXPECT_EQ(orbit["from"], 0);
  EXPECT_LT(orbit["azimuth_deg"].get<double>(), -1.0);  // Dragged right: the camera turns left.
  EXPECT_EQ(r["cameraSpec"], r["end"]["view"]);
  // The fragment is a working link: a fresh page shows the same frame.
  EXPECT_EQ(r["reopenedHash"], r["endHash"]);
  // W dollies forward, 2 jumps to source view 2, the wheel dollies back, right-drag pans,
  // the focal length is set.
  EXPECT_GT(r["dollied"]["orbit"]["dolly"].get<double>(), 0.0);
  EXPECT_EQ(r["jumped"], json::parse(R"({"orbit": {"from": 2}})"));
  EXPECT_LT(r["wheeled"]["orbit"]["dolly"].get<double>(), 0.0);
  EXPECT_NE(r["panned"]["orbit"]["pan"][0].get<double>(), 0.0);
  EXPECT_EQ(r["focal"]["orbit"]["focal_px"], 500);
  EXPECT_EQ(r["error"], "");
  EXPECT_LE(r["maxInFlight"], 1);
}

TEST_F(ViewerBrowser, DraggingKeepsFifteenInteractiveFramesPerSecond) {
  const json r = Run("fps", out_.path());
  ASSERT_TRUE(r.is_object());
  std::string load = ReadBinary("/proc/loadavg");
  load = load.substr(0, load.find('\n'));
  std::cout << "viewer drag: " << r["shown"] << " frames shown in " << r["seconds"]
            << " s = " << r["fps"] << " fps (sizes " << r["sizes"].dump() << ", median latency "
            << r["latencyMedianMs"] << " ms, server " << r["serverMedianMs"] << " ms), "
            << r["renders"] << " render requests for " << r["moves"]
            << " mouse moves; load average " << load << "\n";
  RecordProperty("fps", std::to_string(r["fps"].get<double>()));
  // The frame rate is the product's, not an instrumented build's: the sanitize preset (which
  // sets SPARSEVIEW_SANITIZE_RUN) runs the server about 5x slower (measured 5.5 fps, 162 ms per
  // frame on the server); there the rest of the drag is still checked.
  if (std::getenv("SPARSEVIEW_SANITIZE_RUN") == nullptr) {
    EXPECT_GE(r["fps"].get<double>(), 15.0) << r;
  }
  EXPECT_GT(r["shown"].get<int>(), 0) << r;
  // Interactive frames: the server's interactive mode at half the still's size (768x576) or less
  // (dynamic resolution), never below a quarter.
  EXPECT_LE(r["largest"], 384);
  EXPECT_GE(r["smallest"], 192);
  EXPECT_EQ(r["interactiveFrames"], r["shown"]);
  // Every request during the drag asked for the server's interactive mode (issue 16); the one
  // left is the still requested at the release.
  EXPECT_GE(r["interactiveRequests"].get<int>(), r["renders"].get<int>() - 1);
  EXPECT_EQ(r["maxInFlight"], 1);
}

TEST_F(ViewerBrowser, ThreeKeyframePathDownloadsAnMp4) {
  const json r = Run("path", out_.path());
  ASSERT_TRUE(r.is_object());
  ASSERT_EQ(r["keyframes"].size(), 3u);
  EXPECT_EQ(r["downloadName"], "demo-path.mp4");
  EXPECT_EQ(r["progress"], 1);
  EXPECT_EQ(r["error"], "");
  // FFmpeg decodes every frame: 2 s + 2 s at 12 fps is 49 frames, half the demo's size.
  const movie::VideoInfo v = movie::ProbeVideo(r["movie"].get<std::string>());
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.width, 384);
  EXPECT_EQ(v.height, 288);
  EXPECT_EQ(v.frames, 49);
  EXPECT_TRUE(v.faststart);
  EXPECT_NE(r["status"].get<std::string>().find("49 frames at 12 fps"), std::string::npos);
  // The saved path is the movie request; reordering and deleting work; loading restores it.
  const json& saved = r["pathJson"];
  ASSERT_EQ(saved["keyframes"].size(), 3u);
  EXPECT_EQ(saved["keyframes"][0]["view"], json::parse(R"({"between": [0, 1], "t": 0})"));
  EXPECT_EQ(saved["keyframes"][2]["time"], 4);
  EXPECT_EQ(saved["keyframes"][2]["view"], json::parse(R"({"orbit": {"from": 2}})"));
  EXPECT_EQ(r["reordered"][0], r["keyframes"][1]);
  EXPECT_EQ(r["afterDelete"], 2);
  EXPECT_EQ(r["loaded"], r["keyframes"]);
  // The preview plays in the page: a quarter of the demo's size, 4 s.
  EXPECT_EQ(r["preview"]["width"], 192);
  EXPECT_EQ(r["preview"]["height"], 144);
  EXPECT_NEAR(r["preview"]["duration"].get<double>(), 4.0, 0.2);
  EXPECT_TRUE(r["pageErrors"].empty()) << r["pageErrors"];
}

TEST_F(ViewerBrowser, BadLinksShowInlineErrors) {
  const json r = Run("badlinks", out_.path());
  ASSERT_TRUE(r.is_object());
  const std::map<std::string, std::string> expected = {
      {"unknownScene", "scene \"nope\" not found (stored scenes: demo)"},
      {"tNotANumber", "t=abc: t must be a number"},
      {"unknownField", "unknown link field \"betwen\" (accepted: scene, between"},
      {"badCamera", "camera=: not the base64url of a JSON camera specification"},
      {"viewOutOfRange", "view 7 does not exist (scene \"demo\" has views 0..2)"},
  };
  for (const auto& [name, text] : expected) {
    SCOPED_TRACE(name);
    const json& c = r[name];
    const std::string error = c["error"];
    EXPECT_EQ(error.rfind("Bad link: ", 0), 0u) << error;
    EXPECT_NE(error.find(text), std::string::npos) << error;
    EXPECT_TRUE(c["errorVisible"].get<bool>());
    // Not a blank page: the scene list and a frame of a scene that exists.
    EXPECT_EQ(c["scenes"], json::parse(R"js(["demo (3 views, 100 points)"])js"));
    EXPECT_TRUE(c["frameShown"].get<bool>());
    EXPECT_TRUE(c["pageErrors"].empty()) << c["pageErrors"];
  }
  // A view the server refuses: its 422 message inline, the page intact.
  const json& refused = r["renderRefused"];
  const std::string error = refused["error"];
  EXPECT_EQ(error.rfind("Could not render camera orbiting from view 0", 0), 0u) << error;
  EXPECT_NE(error.find("at least 6 are needed"), std::string::npos) << error;
  EXPECT_NE(error.find("[422 geometry_refused]"), std::string::npos) << error;
  EXPECT_TRUE(refused["errorVisible"].get<bool>());
  EXPECT_EQ(refused["scenes"], json::parse(R"js(["demo (3 views, 100 points)"])js"));
  // The bad link stays in the address bar to be corrected.
  EXPECT_EQ(r["tNotANumber"]["hash"], "#scene=demo&between=0,1&t=abc");
}

TEST_F(ViewerBrowser, TouchLayoutAt375Pixels) {
  const json r = Run("mobile", out_.path());
  ASSERT_TRUE(r.is_object());
  const json& l = r["layout"];
  EXPECT_EQ(l["innerWidth"], 375);
  EXPECT_LE(l["scrollWidth"], 375);  // No horizontal scrolling.
  EXPECT_GE(l["stageWidth"].get<double>(), 330.0);
  EXPECT_TRUE(l["bad"].empty()) << l["bad"];  // Every control >= 44 px tall, inside the width.
  EXPECT_NE(r["orbit"]["orbit"]["azimuth_deg"].get<double>(), 0.0);  // One finger orbits.
  EXPECT_GT(r["pinch"]["orbit"]["dolly"].get<double>(), 0.0);        // Spreading dollies in.
  EXPECT_LE(r["maxInFlight"], 1);
  EXPECT_TRUE(r["pageErrors"].empty()) << r["pageErrors"];
}

TEST_F(ViewerBrowser, UploadPhotosWithJobProgressAndDeleteWithToken) {
  const fs::path photos = out_.path() / "photos";
  fs::create_directories(photos);
  for (const auto& e :
       fs::directory_iterator(home_->path() / "data" / "scenes" / "demo" / "images"))
    fs::copy_file(e.path(), photos / e.path().filename());
  const json r =
      Run("upload", out_.path(),
          {{"SPARSEVIEW_VIEWER_PHOTOS", photos.string()}, {"SPARSEVIEW_VIEWER_TOKEN", kToken}});
  ASSERT_TRUE(r.is_object());
  EXPECT_NE(r["refused"].get<std::string>().find("401 unauthorized"), std::string::npos);
  // The import job's progress as the page showed it: stages in order, the bar at 1 at the end.
  std::set<std::string> stages;
  double last = -1.0;
  for (const json& s : r["status"]) {
    const std::string text = s[0];
    std::smatch m;
    if (std::regex_search(text, m, std::regex(R"(Importing the photos \(job [^)]+\): \w+, (\w+))")))
      stages.insert(m[1]);
    if (text.rfind("Importing", 0) == 0) {
      EXPECT_GE(s[1].get<double>(), last);  // Never decreases.
      last = s[1].get<double>();
    }
  }
  EXPECT_TRUE(stages.count("features")) << r["status"];
  EXPECT_TRUE(stages.count("done")) << r["status"];
  EXPECT_EQ(last, 1.0);
  EXPECT_EQ(r["current"], "photos");
  EXPECT_NE(r["deleteRefused"].get<std::string>().find("401"), std::string::npos);
  EXPECT_EQ(r["after"], json::parse(R"js(["demo (3 views, 100 points)"])js"));
  EXPECT_EQ(server_->Get("/v1/scenes/photos").status, 404);
}

TEST_F(ViewerBrowser, AxeFindsNoAccessibilityViolation) {
  const json r = Run("axe", out_.path());
  ASSERT_TRUE(r.is_object());
  ASSERT_EQ(r.size(), 6u);  // between, blend, error; wide and 375 px.
  for (const auto& [state, result] : r.items()) {
    SCOPED_TRACE(state);
    EXPECT_TRUE(result["violations"].empty()) << result["violations"].dump(1);
    std::set<std::string> checked(result["checked"].begin(), result["checked"].end());
    for (const char* rule : {"color-contrast", "label", "button-name", "image-alt"})
      EXPECT_TRUE(checked.count(rule)) << rule << " was not checked";
  }
}

}  // namespace
}  // namespace sv::testing
