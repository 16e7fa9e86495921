// The real `sparseview serve` process on 127.0.0.1 with real HTTP clients (curl, and a socket
// client for slow and partial requests): every endpoint, every error status with its JSON body,
// tar traversal, restart and kill -9 durability, replacement under concurrent requests, the token,
// SIGTERM drain, overload, slowloris, body and header limits, EMFILE, and one log line per request.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <future>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

namespace fs = std::filesystem;

// Nothing of an upload is left in <data>/tmp: it holds only the running replica's own staging
// directory, empty, and the lock file that marks it live (server/http/scene_store.h).
::testing::AssertionResult OnlyAnEmptyStagingDirectory(const fs::path& tmp) {
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(tmp))
    entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  if (entries.size() == 2 && entries[1] == entries[0] + ".lock" &&
      fs::is_directory(tmp / entries[0]) && fs::is_empty(tmp / entries[0]))
    return ::testing::AssertionSuccess();
  std::string listing;
  for (const auto& e : fs::recursive_directory_iterator(tmp))
    listing += " " + fs::relative(e.path(), tmp).string();
  return ::testing::AssertionFailure() << tmp << " holds:" << listing;
}

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Route template of a concrete path, to look its statuses up in proto/openapi.yaml.
std::string RouteOf(const std::string& path) {
  std::vector<std::string> segs;
  std::stringstream ss(path.substr(0, path.find('?')));
  std::string s;
  while (std::getline(ss, s, '/'))
    if (!s.empty()) segs.push_back(s);
  if (segs.size() >= 3 && segs[0] == "v1" && segs[1] == "scenes") segs[2] = "{name}";
  if (segs.size() == 6 && segs[3] == "views") segs[4] = "{i}";
  std::string out;
  for (const auto& x : segs)
    out += "/" + x;
  return out.empty() ? "/" : out;
}

// Every response the tests see is documented: its status is in proto/openapi.yaml for its
// operation (or among the statuses any route can get), and an error has the JSON error body.
void ExpectDocumented(const std::string& method, const std::string& path, const HttpResult& r) {
  static const OpenApiDoc doc = ReadOpenApi(ProtoDir() / "openapi.yaml");
  auto it = doc.operations.find({method, RouteOf(path)});
  const bool listed = (it != doc.operations.end() && it->second.count(r.status)) ||
                      doc.any_route_statuses.count(r.status);
  EXPECT_TRUE(listed) << method << " " << path << " answered " << r.status
                      << ", which proto/openapi.yaml does not list";
  if (r.status >= 400) {
    const json j = r.Json();
    ASSERT_TRUE(j.is_object() && j.contains("error")) << r.body;
    EXPECT_TRUE(j["error"]["code"].is_string()) << r.body;
    EXPECT_TRUE(j["error"]["message"].is_string()) << r.body;
    EXPECT_TRUE(j["error"]["field"].is_string()) << r.body;
    EXPECT_EQ(r.Header("content-type"), "application/json");
  }
}

// A request whose response must have `status` and, for errors, `code`.
HttpResult Expect(int port, const std::string& method, const std::string& path, int status,
                  const std::string& code = "", const std::string& body = "",
                  const Headers& headers = {}) {
  HttpResult r = HttpRequest(port, method, path, body, headers);
  EXPECT_EQ(r.status, status) << method << " " << path << ": " << r.error << " " << r.body;
  ExpectDocumented(method, path, r);
  if (!code.empty()) {
    EXPECT_EQ(r.Json()["error"].value("code", ""), code) << r.body;
  }
  return r;
}

const Headers kTar = {{"Content-Type", "application/x-tar"}};

std::string TarOf(const TestSceneSpec& spec) {
  TempDir t;
  WriteTestScene(t.path(), spec);
  return GnuTarOf(t.path());
}

const json kSeeds = TooFewSeeds();

TEST(ServerProcess, EveryEndpointThroughCurl) {
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo"}});
  server.WaitLoaded();
  const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
  TempDir scene;
  WriteTestScene(scene.path(), {.views = 3});
  const std::string tar = (root / "scene.tar").string();
  std::ofstream(tar, std::ios::binary) << GnuTarOf(scene.path());

  HttpResult h = Curl({url + "/healthz"});
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.Json()["status"], "ok");
  HttpResult ready = Curl({url + "/readyz"});
  EXPECT_TRUE(ready.status == 200 || ready.status == 503) << ready.body;
  ExpectDocumented("GET", "/readyz", ready);
  EXPECT_EQ(Curl({url + "/v1/scenes"}).Json()["scenes"], json::array());

  // curl -T sends PUT (with Expect: 100-continue for large files).
  HttpResult put =
      Curl({"-T", tar, "-H", "Content-Type: application/x-tar", url + "/v1/scenes/s1"});
  ASSERT_EQ(put.status, 201) << put.body << put.error;
  ExpectDocumented("PUT", "/v1/scenes/s1", put);
  EXPECT_EQ(put.Json()["views"].size(), 3u);
  EXPECT_EQ(put.Header("location"), "/v1/scenes/s1");
  HttpResult again =
      Curl({"-T", tar, "-H", "Content-Type: application/x-tar", url + "/v1/scenes/s1"});
  EXPECT_EQ(again.status, 200) << again.body;

  HttpResult list = Curl({url + "/v1/scenes"});
  ASSERT_EQ(list.Json()["scenes"].size(), 1u);
  EXPECT_EQ(list.Json()["scenes"][0]["name"], "s1");
  HttpResult summary = Curl({url + "/v1/scenes/s1"});
  EXPECT_EQ(summary.status, 200);
  EXPECT_EQ(summary.Json()["pairs"].size(), 3u);
  HttpResult img = Curl({url + "/v1/scenes/s1/views/2/image"});
  EXPECT_EQ(img.status, 200);
  EXPECT_EQ(img.Header("content-type"), "image/png");
  EXPECT_EQ(img.body, ReadBinary(scene / "images/2.png"));

  for (const std::string op : {"transfer", "render"}) {
    HttpResult r = Curl({"-X", "POST", "-H", "Content-Type: application/json", "--data-binary",
                         kSeeds.dump(), url + "/v1/scenes/s1/" + op});
    ExpectDocumented("POST", "/v1/scenes/s1/" + op, r);
    const bool built = r.Json().is_object() && summary.Json()["engine"][op].get<bool>();
    if (built) {
      EXPECT_EQ(r.status, 422) << r.body;  // No seeds: refused by the geometry.
    } else {
      EXPECT_EQ(r.status, 503) << r.body;
      EXPECT_EQ(r.Json()["error"]["code"], "engine_unavailable");
    }
  }

  HttpResult metrics = Curl({url + "/metrics"});
  EXPECT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find("sparseview_http_requests_total{route=\"/v1/scenes/{name}\","
                              "method=\"PUT\",status=\"201\"} 1"),
            std::string::npos)
      << metrics.body;
  EXPECT_NE(metrics.body.find("sparseview_http_request_duration_seconds_bucket"),
            std::string::npos);
  EXPECT_NE(metrics.body.find("sparseview_scenes{state=\"stored\"} 1"), std::string::npos);

  HttpResult del = Curl({"-X", "DELETE", url + "/v1/scenes/s1"});
  EXPECT_EQ(del.status, 204);
  HttpResult gone = Curl({url + "/v1/scenes/s1"});
  EXPECT_EQ(gone.status, 404);
  ExpectDocumented("GET", "/v1/scenes/s1", gone);
}

TEST(ServerProcess, EveryErrorStatusWithItsJsonBody) {
  TempDir root;
  ServerProcess server(root / "data",
                       {.args = {"--no-demo", "--body-limit", "2KiB", "--upload-limit", "1MiB",
                                 "--header-limit", "2048", "--token", "tok"}});
  server.WaitLoaded();
  const int port = server.port();
  const Headers auth = {{"Content-Type", "application/x-tar"}, {"Authorization", "Bearer tok"}};
  ASSERT_EQ(Expect(port, "PUT", "/v1/scenes/s", 201, "", TarOf({}), auth).status, 201);

  Expect(port, "GET", "/v1/scenes/bad..name!", 400, "invalid_name");
  Expect(port, "GET", "/v1/scenes/s/views/one/image", 400, "invalid_view");
  Expect(port, "GET", "/v1/scenes/s/views/9/image", 404, "view_not_found");
  Expect(port, "GET", "/v1/scenes/nope", 404, "scene_not_found");
  Expect(port, "GET", "/nope", 404, "not_found");
  HttpResult m = Expect(port, "POST", "/v1/scenes", 405, "method_not_allowed", "{}");
  EXPECT_EQ(m.Header("allow"), "GET");
  Expect(port, "PUT", "/v1/scenes/s", 401, "unauthorized", TarOf({}), kTar);
  Expect(port, "DELETE", "/v1/scenes/s", 401, "unauthorized");
  Expect(port, "PUT", "/v1/scenes/s", 415, "unsupported_media_type", "x",
         {{"Authorization", "Bearer tok"}, {"Content-Type", "application/zip"}});
  Expect(port, "PUT", "/v1/scenes/s", 400, "invalid_tar", std::string(1024, 'x'), auth);
  Expect(port, "PUT", "/v1/scenes/s", 400, "invalid_input", MakeTar({{"a.txt", "no scene"}}), auth);
  Expect(port, "PUT", "/v1/scenes/s", 413, "payload_too_large", std::string(2 << 20, '\0'), auth);
  Expect(port, "POST", "/v1/scenes/s/render", 400, "invalid_json", "{");
  Expect(port, "POST", "/v1/scenes/s/render", 400, "invalid_field",
         json{{"width", 4}, {"height", 4}, {"seeds", json::array()}, {"format", "bmp"}}.dump());
  Expect(port, "POST", "/v1/scenes/s/transfer", 415, "unsupported_media_type", "{}",
         {{"Content-Type", "text/csv"}});
  Expect(port, "POST", "/v1/scenes/s/transfer", 413, "payload_too_large", std::string(3000, ' '));
  Expect(port, "POST", "/v1/scenes/nope/transfer", 404, "scene_not_found", kSeeds.dump());

  // 431: a header block above --header-limit.
  HttpResult big = HttpRequest(port, "GET", "/healthz", "", {{"X-Big", std::string(4000, 'a')}});
  EXPECT_EQ(big.status, 431) << big.error;
  ExpectDocumented("GET", "/healthz", big);
  // 400: not HTTP at all.
  RawConnection raw(port);
  raw.Send("HELLO\r\n\r\n");
  HttpResult garbage = raw.ReadResponse(5.0);
  EXPECT_EQ(garbage.status, 400) << garbage.error;
  EXPECT_EQ(garbage.Json()["error"]["code"], "bad_request");
  // 413 for a chunked body that grows past the limit (no Content-Length to check up front).
  RawConnection chunked(port);
  std::string req =
      "POST /v1/scenes/s/render HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n"
      "Content-Type: application/json\r\n\r\n";
  for (int i = 0; i < 4; ++i)
    req += "400\r\n" + std::string(1024, ' ') + "\r\n";
  chunked.Send(req);
  HttpResult c = chunked.ReadResponse(5.0);
  EXPECT_EQ(c.status, 413) << c.error << c.body;
  // The server is still fine.
  Expect(port, "GET", "/healthz", 200);
}

TEST(ServerProcess, TarTraversalWritesNothingOutsideTheDataDirectory) {
  TempDir root;
  const fs::path data = root / "data";
  ServerProcess server(data, {.args = {"--no-demo"}});
  server.WaitLoaded();
  const int port = server.port();
  ASSERT_EQ(Expect(port, "PUT", "/v1/scenes/s", 201, "", TarOf({}), kTar).status, 201);
  const auto root_before = ListTree(root.path());
  const auto data_before = ListTree(data);
  const std::vector<std::vector<TarMember>> evil = {
      {{"../../escaped.txt", "x"}},
      {{"/tmp/sparseview-escaped.txt", "x"}},
      {{"link", "", '2', "/tmp"}, {"link/escaped.txt", "x"}},
      {{"hard", "", '1', "/etc/passwd"}},
      {{"dev", "", '3'}},
      {{"fifo", "", '6'}},
      {{"scene.json", "{}"}, {"images/../../../escaped.txt", "x"}},
  };
  for (const auto& members : evil) {
    SCOPED_TRACE(members.back().name);
    Expect(port, "PUT", "/v1/scenes/s", 400, "invalid_tar", MakeTar(members), kTar);
    Expect(port, "PUT", "/v1/scenes/t", 400, "invalid_tar", MakeTar(members), kTar);
  }
  EXPECT_FALSE(fs::exists("/tmp/sparseview-escaped.txt"));
  auto root_after = ListTree(root.path());
  std::erase_if(root_after, [](const std::string& p) { return p.find("server-") == 0; });
  auto root_expected = root_before;
  std::erase_if(root_expected, [](const std::string& p) { return p.find("server-") == 0; });
  EXPECT_EQ(root_after, root_expected);
  EXPECT_EQ(ListTree(data), data_before);  // tmp/ cleaned, the stored scene untouched.
  Expect(port, "GET", "/v1/scenes/t", 404, "scene_not_found");
}

TEST(ServerProcess, RestartKeepsScenes) {
  TempDir root;
  const fs::path data = root / "data";
  std::string image;
  {
    ServerProcess server(data, {.args = {"--no-demo"}});
    server.WaitLoaded();
    Expect(server.port(), "PUT", "/v1/scenes/a", 201, "", TarOf({.views = 2, .seed = 1}), kTar);
    Expect(server.port(), "PUT", "/v1/scenes/b", 201, "", TarOf({.views = 3, .seed = 2}), kTar);
    image = server.Get("/v1/scenes/b/views/2/image").body;
    server.Signal(SIGTERM);
    EXPECT_EQ(server.Wait(10.0), 0);
  }
  ServerProcess server(data, {.args = {"--no-demo"}});
  server.WaitLoaded();
  const json list = server.Get("/v1/scenes").Json();
  ASSERT_EQ(list["scenes"].size(), 2u);
  EXPECT_EQ(server.Get("/v1/scenes/b").Json()["views"].size(), 3u);
  EXPECT_EQ(server.Get("/v1/scenes/b/views/2/image").body, image);
}

TEST(ServerProcess, KillDashNineDuringAPutLeavesThePreviousVersion) {
  TempDir root;
  const fs::path data = root / "data";
  const std::string v1 = TarOf({.views = 2, .seed = 1});
  const std::string v2 = TarOf({.views = 4, .width = 400, .height = 300, .seed = 2});
  std::string v1_image, v2_image;
  {
    ServerProcess server(data, {.args = {"--no-demo"}});
    server.WaitLoaded();
    Expect(server.port(), "PUT", "/v1/scenes/s", 201, "", v1, kTar);
    v1_image = server.Get("/v1/scenes/s/views/1/image").body;
    server.Signal(SIGKILL);
    server.Wait(10.0);
  }
  std::mt19937 rng(static_cast<unsigned>(TestSeed()));
  SCOPED_TRACE("seed " + std::to_string(TestSeed()));
  int saw_v2 = 0;
  for (int round = 0; round < 6; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ServerProcess server(data, {.args = {"--no-demo"}});
    server.WaitLoaded();
    const json before = server.Get("/v1/scenes/s").Json();
    ASSERT_TRUE(before.is_object());
    RawConnection c(server.port());
    c.Send(
        "PUT /v1/scenes/s HTTP/1.1\r\nHost: x\r\nContent-Type: application/x-tar\r\n"
        "Content-Length: " +
        std::to_string(v2.size()) + "\r\n\r\n");
    if (round < 2) {
      c.Send(std::string_view(v2).substr(0, v2.size() / 2));  // Killed mid-upload.
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } else {
      // Killed at a random moment before, during or after extraction, validation and commit
      // (processing this upload takes a few hundred ms here).
      c.Send(v2);
      std::this_thread::sleep_for(
          std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 150 * (round - 1))(rng)));
    }
    server.Signal(SIGKILL);
    EXPECT_EQ(server.Wait(10.0), 128 + SIGKILL);
    ServerProcess after(data, {.args = {"--no-demo"}});
    after.WaitLoaded();
    const json s = after.Get("/v1/scenes/s").Json();
    ASSERT_TRUE(s.is_object()) << after.Log();
    const size_t views = s["views"].size();
    const std::string img = after.Get("/v1/scenes/s/views/1/image").body;
    if (round < 2) {
      EXPECT_EQ(views, before["views"].size());
    }
    // Never a mix: either the old version or the new one, complete.
    if (views == 2u) {
      EXPECT_EQ(img, v1_image);
    } else {
      ASSERT_EQ(views, 4u);
      EXPECT_EQ(s["views"][1]["width"], 400);
      EXPECT_EQ(after.Get("/v1/scenes/s/views/3/image").status, 200);
      ++saw_v2;
      // Put v1 back so the next round can tell them apart again.
      Expect(after.port(), "PUT", "/v1/scenes/s", 200, "", v1, kTar);
    }
    // Leftovers of the killed upload were removed.
    EXPECT_TRUE(OnlyAnEmptyStagingDirectory(data / "tmp"));
    after.Signal(SIGTERM);
    EXPECT_EQ(after.Wait(10.0), 0);
  }
  std::cout << "kill -9 rounds that published the new version before dying: " << saw_v2 << "/4\n";
}

TEST(ServerProcess, ConcurrentRequestsWhileTheSceneIsReplaced) {
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo"}});
  server.WaitLoaded();
  const int port = server.port();
  const std::string v1 = TarOf({.views = 2, .seed = 1});
  const std::string v2 = TarOf({.views = 3, .seed = 2});
  Expect(port, "PUT", "/v1/scenes/s", 201, "", v1, kTar);
  const std::string img1 = server.Get("/v1/scenes/s/views/0/image").body;
  Expect(port, "PUT", "/v1/scenes/s", 200, "", v2, kTar);
  const std::string img2 = server.Get("/v1/scenes/s/views/0/image").body;
  ASSERT_NE(img1, img2);

  std::atomic<bool> stop{false};
  std::atomic<int> requests{0}, failures{0};
  auto reader = [&] {
    while (!stop) {
      HttpResult s = HttpRequest(port, "GET", "/v1/scenes/s");
      HttpResult i = HttpRequest(port, "GET", "/v1/scenes/s/views/0/image");
      HttpResult t = HttpRequest(port, "POST", "/v1/scenes/s/transfer", kSeeds.dump());
      requests += 3;
      const size_t views = s.Json().is_object() ? s.Json()["views"].size() : 0;
      if (s.status != 200 || (views != 2 && views != 3)) ++failures;
      if (i.status != 200 || (i.body != img1 && i.body != img2)) ++failures;
      if (t.status != 503 && t.status != 422) ++failures;  // A refusal, never a 500.
    }
  };
  std::vector<std::thread> readers;
  for (int k = 0; k < 3; ++k)
    readers.emplace_back(reader);
  for (int k = 0; k < 12; ++k) {
    HttpResult r = HttpRequest(port, "PUT", "/v1/scenes/s", k % 2 ? v2 : v1, kTar);
    EXPECT_EQ(r.status, 200) << r.body;
  }
  stop = true;
  for (auto& t : readers)
    t.join();
  EXPECT_GT(requests.load(), 30);
  EXPECT_EQ(failures.load(), 0);
  // Superseded versions are gone once no request holds them.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(ListTree(root / "data/versions").size() > 0, true);
  // The current version's directory and its .ref (the lock file replicas sharing the store hold
  // while they use it), nothing else.
  const std::string current = server.Get("/v1/scenes/s").Json().value("version", "");
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(root / "data/versions"))
    entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{current, current + ".ref"}));
}

TEST(ServerProcess, TokenOnAndOff) {
  TempDir root;
  {
    ServerProcess open(root / "open", {.args = {"--no-demo"}});
    open.WaitLoaded();
    Expect(open.port(), "PUT", "/v1/scenes/s", 201, "", TarOf({}), kTar);
    Expect(open.port(), "DELETE", "/v1/scenes/s", 204);
  }
  ServerProcess server(root / "guarded",
                       {.args = {"--no-demo"}, .env = {{"SPARSEVIEW_TOKEN", "env-token"}}});
  server.WaitLoaded();
  const int port = server.port();
  HttpResult none = Expect(port, "PUT", "/v1/scenes/s", 401, "unauthorized", TarOf({}), kTar);
  EXPECT_NE(none.Header("www-authenticate").find("Bearer"), std::string::npos);
  Headers wrong = kTar;
  wrong.push_back({"Authorization", "Bearer env-tokem"});
  Expect(port, "PUT", "/v1/scenes/s", 401, "unauthorized", TarOf({}), wrong);
  Headers right = kTar;
  right.push_back({"Authorization", "Bearer env-token"});
  Expect(port, "PUT", "/v1/scenes/s", 201, "", TarOf({}), right);
  Expect(port, "GET", "/v1/scenes/s", 200);  // Reads stay open.
  Expect(port, "DELETE", "/v1/scenes/s", 401, "unauthorized");
  Expect(port, "DELETE", "/v1/scenes/s", 204, "", "", {{"Authorization", "Bearer env-token"}});
  EXPECT_EQ(server.Log().find("env-token"), std::string::npos);  // Never logged.
}

TEST(ServerProcess, SigtermDrainsTheInFlightRequestAndExitsZero) {
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo"}});
  server.WaitLoaded();
  const int port = server.port();
  const std::string tar = TarOf({.views = 3});
  RawConnection idle(port);  // A keep-alive connection with no request: closed by the drain.
  RawConnection c(port);
  c.Send(
      "PUT /v1/scenes/drained HTTP/1.1\r\nHost: x\r\nContent-Type: application/x-tar\r\n"
      "Content-Length: " +
      std::to_string(tar.size()) + "\r\n\r\n");
  c.Send(std::string_view(tar).substr(0, tar.size() / 2));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server.Signal(SIGTERM);
  // Stops accepting: new connections are refused soon after.
  const auto t0 = Clock::now();
  while (CanConnect(port) && MsSince(t0) < 2000)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_FALSE(CanConnect(port));
  bool idle_closed = false;
  idle.ReadUntilClose(2.0, &idle_closed);
  EXPECT_TRUE(idle_closed);
  // The in-flight upload still completes.
  c.Send(std::string_view(tar).substr(tar.size() / 2));
  HttpResult r = c.ReadResponse(10.0);
  EXPECT_EQ(r.status, 201) << r.error << r.body;
  EXPECT_EQ(r.Header("connection"), "close");
  EXPECT_EQ(server.Wait(10.0), 0);
  const std::string log = server.Log();
  EXPECT_NE(log.find("\"msg\":\"draining\""), std::string::npos) << log;
  EXPECT_NE(log.find("\"msg\":\"stopped\",\"connections_cut\":0"), std::string::npos) << log;
  // And the drained upload was stored.
  ServerProcess again(root / "data", {.args = {"--no-demo"}});
  again.WaitLoaded();
  EXPECT_EQ(again.Get("/v1/scenes/drained").status, 200);
}

TEST(ServerProcess, OverloadAnswers503Quickly) {
  TempDir root;
  // One upload worker and no waiting slot: concurrent uploads beyond one are refused at once.
  ServerProcess server(root / "data", {.args = {"--no-demo", "--upload-queue", "0"}});
  server.WaitLoaded();
  const int port = server.port();
  // Cheap to send (smooth images compress well), not instant to decode and validate.
  const std::string tar =
      TarOf({.views = 6, .width = 1600, .height = 1200, .points = 20, .smooth = true});
  // Each client measures from its last byte sent to the answer: a refusal must not wait.
  std::vector<std::future<std::pair<HttpResult, double>>> results;
  for (int k = 0; k < 6; ++k)
    results.push_back(std::async(std::launch::async, [&, k] {
      RawConnection c(port);
      c.Send("PUT /v1/scenes/s" + std::to_string(k) +
             " HTTP/1.1\r\nHost: x\r\nContent-Type: application/x-tar\r\nContent-Length: " +
             std::to_string(tar.size()) + "\r\n\r\n");
      c.Send(tar);
      const auto sent = Clock::now();
      HttpResult r = c.ReadResponse(30.0);
      return std::pair{r, MsSince(sent)};
    }));
  int ok = 0, refused = 0;
  double slowest_refusal = 0, fastest_success = 1e9;
  for (auto& f : results) {
    auto [r, ms] = f.get();
    ExpectDocumented("PUT", "/v1/scenes/s", r);
    if (r.status == 201) {
      ++ok;
      fastest_success = std::min(fastest_success, ms);
    } else {
      ASSERT_EQ(r.status, 503) << r.body;
      EXPECT_EQ(r.Json()["error"]["code"], "overloaded");
      EXPECT_EQ(r.Header("retry-after"), "1");
      ++refused;
      slowest_refusal = std::max(slowest_refusal, ms);
    }
  }
  std::cout << ok << " stored, " << refused << " refused; slowest refusal " << slowest_refusal
            << " ms, fastest store " << fastest_success << " ms\n";
  EXPECT_GE(ok, 1);
  EXPECT_GE(refused, 1);
  // A refusal does not wait for the worker: every one comes back before even the one accepted
  // upload is stored. (Absolute times vary with the machine's load; the handler test checks the
  // refusal itself takes < 50 ms.)
  EXPECT_LT(slowest_refusal, fastest_success);
  EXPECT_LT(slowest_refusal, 2000.0);
  const std::string metrics = server.Get("/metrics").body;
  EXPECT_NE(
      metrics.find("sparseview_queue_rejected_total{queue=\"upload\"} " + std::to_string(refused)),
      std::string::npos);
}

TEST(ServerProcess, SlowlorisIsCutByTheTimeouts) {
  TempDir root;
  ServerProcess server(
      root / "data", {.args = {"--no-demo", "--read-timeout", "0.5", "--request-timeout", "1.2"}});
  server.WaitLoaded();
  const int port = server.port();
  // Trickles `data` a byte every 100 ms on `c` (each byte well within the read timeout).
  auto trickle = [](RawConnection& c, const std::string& data, std::atomic<bool>& stop) {
    for (char ch : data) {
      if (stop || !c.Send(std::string_view(&ch, 1))) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  };
  // 1. A header trickling in: the header must be whole within the read timeout -> 408.
  {
    RawConnection slow(port);
    std::atomic<bool> stop{false};
    const auto t0 = Clock::now();
    std::thread t(
        trickle, std::ref(slow),
        "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " + std::string(40, 'z') + "\r\n\r\n",
        std::ref(stop));
    Expect(port, "GET", "/healthz", 200);  // Meanwhile other clients are served.
    bool closed = false;
    const std::string got = slow.ReadUntilClose(5.0, &closed);
    stop = true;
    t.join();
    const double ms = MsSince(t0);
    EXPECT_TRUE(closed);
    EXPECT_EQ(ParseHttpResponse(got).status, 408) << got;
    EXPECT_GT(ms, 450.0);
    EXPECT_LT(ms, 1500.0);
  }
  // 2. A body trickling in: every read is in time, the request deadline cuts it -> 408.
  {
    RawConnection slow(port);
    slow.Send("POST /v1/scenes/x/render HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n");
    std::atomic<bool> stop{false};
    const auto t0 = Clock::now();
    std::thread t(trickle, std::ref(slow), std::string(100, ' '), std::ref(stop));
    bool closed = false;
    const std::string got = slow.ReadUntilClose(5.0, &closed);
    stop = true;
    t.join();
    const double ms = MsSince(t0);
    EXPECT_EQ(ParseHttpResponse(got).status, 408) << got;
    EXPECT_GT(ms, 1000.0);
    EXPECT_LT(ms, 2500.0);
  }
  // 3. A connection that sends nothing is closed after the read timeout, without a response.
  {
    RawConnection silent(port);
    const auto t1 = Clock::now();
    bool closed = false;
    EXPECT_EQ(silent.ReadUntilClose(5.0, &closed), "");
    EXPECT_TRUE(closed);
    EXPECT_LT(MsSince(t1), 1500.0);
  }
  // 4. A body that stalls after its header: 408 after the read timeout.
  {
    RawConnection stall(port);
    stall.Send("POST /v1/scenes/x/render HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{");
    const auto t2 = Clock::now();
    EXPECT_EQ(stall.ReadResponse(5.0).status, 408);
    EXPECT_LT(MsSince(t2), 1500.0);
  }
  EXPECT_NE(server.Get("/metrics").body.find("sparseview_http_timeouts_total 4"),
            std::string::npos);
}

TEST(ServerProcess, OversizedBodiesAre413BeforeTheBodyIsSent) {
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo", "--upload-limit", "64KiB"}});
  server.WaitLoaded();
  // The header alone is enough to refuse: the client never sends the body.
  RawConnection c(server.port());
  c.Send(
      "PUT /v1/scenes/s HTTP/1.1\r\nHost: x\r\nContent-Type: application/x-tar\r\n"
      "Content-Length: 1000000000\r\n\r\n");
  HttpResult r = c.ReadResponse(5.0);
  EXPECT_EQ(r.status, 413) << r.error;
  EXPECT_EQ(r.Json()["error"]["field"], "body");
  // curl with Expect: 100-continue gets the same answer.
  const std::string big = (root / "big.tar").string();
  std::ofstream(big, std::ios::binary) << std::string(200000, 'x');
  HttpResult viacurl = Curl({"-T", big, "-H", "Content-Type: application/x-tar",
                             "http://127.0.0.1:" + std::to_string(server.port()) + "/v1/scenes/s"});
  EXPECT_EQ(viacurl.status, 413) << viacurl.error;
  EXPECT_TRUE(OnlyAnEmptyStagingDirectory(root / "data/tmp"));
}

TEST(ServerProcess, AcceptLoopSurvivesRunningOutOfDescriptors) {
  // Under the sanitize preset (which sets SPARSEVIEW_SANITIZE_RUN) the sanitizer runtimes need
  // descriptors of their own: UBSan's vptr check probes the vtable's memory through pipe(2), which
  // fails while the server has none left, and reports a valid object as "invalid vptr" (seen in
  // shared_ptr_base.h under Asio's strand, 2026-12-18); its symbolizer cannot start either.
  if (std::getenv("SPARSEVIEW_SANITIZE_RUN") != nullptr)
    GTEST_SKIP() << "sanitizer runtimes need file descriptors that this test takes away";
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo"}, .nofile_limit = 64});
  server.WaitLoaded();
  {
    std::vector<std::unique_ptr<RawConnection>> flood;
    for (int k = 0; k < 120; ++k)
      flood.push_back(std::make_unique<RawConnection>(server.port()));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  // Once the flood is gone the server accepts and answers again.
  HttpResult r;
  const auto t0 = Clock::now();
  do {
    r = server.Get("/healthz");
  } while (r.status != 200 && MsSince(t0) < 5000);
  EXPECT_EQ(r.status, 200);
  const std::string metrics = server.Get("/metrics").body;
  EXPECT_NE(metrics.find("sparseview_accept_errors_total{reason=\"Too many open files\"}"),
            std::string::npos)
      << metrics.substr(0, 2000);
}

TEST(ServerProcess, OneJsonLogLinePerRequest) {
  TempDir root;
  ServerProcess server(root / "data", {.args = {"--no-demo"}});
  server.WaitLoaded();
  const int before = [&] {
    int n = 0;
    std::istringstream in(server.Log());
    for (std::string line; std::getline(in, line);)
      n += line.find("\"msg\":\"request\"") != std::string::npos;
    return n;
  }();
  for (int k = 0; k < 5; ++k)
    server.Get("/v1/scenes");
  server.Get("/v1/scenes/none", {{"X-Request-Id", "trace-me-42"}});
  server.Signal(SIGTERM);
  ASSERT_EQ(server.Wait(10.0), 0);
  int requests = 0;
  bool traced = false;
  std::istringstream in(server.Log());
  for (std::string line; std::getline(in, line);) {
    const json j = json::parse(line, nullptr, false);
    ASSERT_TRUE(j.is_object()) << "not a JSON line: " << line;
    EXPECT_TRUE(j.contains("ts") && j.contains("level") && j.contains("msg")) << line;
    if (j["msg"] != "request") continue;
    ++requests;
    for (const char* key : {"method", "path", "route", "status", "ms", "remote", "request_id"})
      EXPECT_TRUE(j.contains(key)) << key << " missing: " << line;
    if (j["request_id"] == "trace-me-42") {
      traced = true;
      EXPECT_EQ(j["status"], 404);
      EXPECT_EQ(j["error"], "scene_not_found");
      EXPECT_EQ(j["route"], "/v1/scenes/{name}");
    }
  }
  EXPECT_EQ(requests - before, 6);
  EXPECT_TRUE(traced);
}

TEST(ServerProcess, CorruptStoredSceneIsSkippedAtStart) {
  TempDir root;
  const fs::path data = root / "data";
  {
    ServerProcess server(data, {.args = {"--no-demo"}});
    server.WaitLoaded();
    Expect(server.port(), "PUT", "/v1/scenes/good", 201, "", TarOf({.seed = 1}), kTar);
    Expect(server.port(), "PUT", "/v1/scenes/bad", 201, "", TarOf({.seed = 2}), kTar);
    server.Signal(SIGTERM);
    ASSERT_EQ(server.Wait(10.0), 0);
  }
  std::ofstream(fs::canonical(data / "scenes/bad") / "images/0.png", std::ios::trunc) << "junk";
  ServerProcess server(data, {.args = {"--no-demo"}});
  server.WaitLoaded();
  EXPECT_EQ(server.Get("/v1/scenes/good").status, 200);
  EXPECT_EQ(server.Get("/v1/scenes/bad").status, 404);
  EXPECT_NE(server.Log().find("scene skipped"), std::string::npos);
}

TEST(ServerProcess, DemoSceneOnFirstStartAndDefaultDataDirectory) {
  TempDir home;
  // No --data: the default directory under $XDG_DATA_HOME.
  ServerProcess server(home / "unused",
                       {.env = {{"XDG_DATA_HOME", (home / "xdg").string()}}, .data_flag = false});
  server.WaitLoaded(60.0);
  EXPECT_TRUE(fs::exists(home / "xdg/sparseview/store.json"));
  const json list = server.Get("/v1/scenes").Json();
  ASSERT_EQ(list["scenes"].size(), 1u) << server.Log();
  EXPECT_EQ(list["scenes"][0]["name"], "demo");

  // The URL the run command prints answers with the viewer page.
  const HttpResult page = server.Get("/");
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.Header("content-type").rfind("text/html", 0), 0u);
  EXPECT_NE(page.body.find("/v1/scenes"), std::string::npos);
  ExpectDocumented("GET", "/", page);

  // What the viewer does: view 1's own points as seeds, rendered from views 0 and 2, through the
  // real engine (GL on this machine), as PNG and JPEG.
  const HttpResult seeds = server.Get("/v1/scenes/demo/views/1/seeds");
  ASSERT_EQ(seeds.status, 200) << seeds.body;
  ExpectDocumented("GET", "/v1/scenes/demo/views/1/seeds", seeds);
  json doc = seeds.Json();
  EXPECT_EQ(doc["sources"], json::array({0, 2}));
  EXPECT_GT(doc["seeds"].size(), 20u);
  EXPECT_EQ(server.Get("/v1/scenes/demo/views/9/seeds").status, 404);
  for (const std::string format : {"png", "jpeg"}) {
    doc["format"] = format;
    const HttpResult r = server.Post("/v1/scenes/demo/render", doc.dump());
    ASSERT_EQ(r.status, 200) << r.body.substr(0, 300) << server.Log();
    EXPECT_EQ(r.Header("content-type"), "image/" + format);
    const cv::Mat img =
        cv::imdecode(cv::Mat(1, int(r.body.size()), CV_8U, const_cast<char*>(r.body.data())),
                     cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, doc["width"].get<int>());
    EXPECT_EQ(img.rows, doc["height"].get<int>());
    for (const char* stage : {"transfer", "plan", "draw", "readback", "encode", "total"})
      EXPECT_NE(r.Header("server-timing").find(std::string(stage) + ";dur="), std::string::npos)
          << stage << ": " << r.Header("server-timing");
    // The plan's counts: every field of the report's "triangles", drawn > 0 and <= total.
    std::map<std::string, int> counts;
    std::istringstream items(r.Header("x-sparseview-triangles"));
    for (std::string item; std::getline(items, item, ',');) {
      const size_t eq = item.find('=');
      ASSERT_NE(eq, std::string::npos) << r.Header("x-sparseview-triangles");
      counts[item.substr(item.find_first_not_of(' '), eq - item.find_first_not_of(' '))] =
          std::stoi(item.substr(eq + 1));
    }
    for (const char* k : {"total", "drawn", "culled_backfacing", "tjunctions",
                          "order_cycles_broken", "degenerate_dropped", "replanned", "invalid"})
      EXPECT_TRUE(counts.count(k)) << k << ": " << r.Header("x-sparseview-triangles");
    EXPECT_GT(counts["drawn"], 0);
    EXPECT_LE(counts["drawn"], counts["total"]);
    EXPECT_EQ(r.Header("x-sparseview-sources"), "0, 2");
  }

  // The answer's ETag sent back in If-None-Match: 304 with no body and no Content-Length, on a
  // kept-alive connection that still frames the next answer (the cached bytes) right.
  doc["format"] = "jpeg";
  const HttpResult tagged = server.Post("/v1/scenes/demo/render", doc.dump());
  ASSERT_EQ(tagged.status, 200);
  const std::string etag = tagged.Header("etag");
  ASSERT_FALSE(etag.empty());
  EXPECT_EQ(tagged.Header("cache-control"), "no-cache");
  const std::string body = doc.dump();
  const auto request = [&](const std::string& extra) {
    return "POST /v1/scenes/demo/render HTTP/1.1\r\nHost: localhost\r\n"
           "Content-Type: application/json\r\n" +
           extra + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  };
  RawConnection c(server.port());
  ASSERT_TRUE(c.Send(request("If-None-Match: " + etag + "\r\n")));
  const HttpResult nm = c.ReadResponse(10.0);
  EXPECT_EQ(nm.status, 304) << nm.error;
  EXPECT_EQ(nm.Header("content-length"), "");
  EXPECT_EQ(nm.Header("etag"), etag);
  EXPECT_TRUE(nm.body.empty());
  ExpectDocumented("POST", "/v1/scenes/demo/render", nm);
  ASSERT_TRUE(c.Send(request("")));
  const HttpResult again = c.ReadResponse(10.0);
  EXPECT_EQ(again.status, 200) << again.error;
  EXPECT_EQ(again.body, tagged.body);
  EXPECT_EQ(again.Header("server-timing").rfind("cache;dur=", 0), 0u);
}

}  // namespace
}  // namespace sv::testing
