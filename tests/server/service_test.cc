// The API v1 handlers called without sockets: every route, every refusal with its status, code and
// field, the token, CORS, and the bounded render queue (503 + Retry-After when full).
#include "server/http/service.h"

#include <gtest/gtest.h>

#include <future>
#include <sstream>

#include "core/util/error.h"
#include "server/http/log.h"
#include "tests/server/quiet_log.h"
#include "tests/server/response_checks.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::sv::testing::TempDir;

struct ServiceFixture {
  explicit ServiceFixture(ServiceOptions so = {}, std::size_t render_capacity = 8)
      : engine(EngineOptions{}),
        store(
            [&] {
              SceneStoreOptions o;
              o.data_dir = data.path();
              o.demo_on_first_start = false;
              return o;
            }(),
            [this](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog()),
        render_queue("render", 1, render_capacity, [this] { return engine.CreateWorkerState(); }),
        upload_queue("upload", 1, 4),
        service(so, store, engine, render_queue, upload_queue, metrics, QuietLog()) {
    store.Open();
    store.LoadAll();
  }

  Response Call(Request req) {
    std::promise<Response> p;
    auto f = p.get_future();
    service.Handle(std::move(req), [&p](Response r) { p.set_value(std::move(r)); });
    return f.get();
  }
  Response Call(const std::string& method, const std::string& target, std::string body = "",
                std::map<std::string, std::string> headers = {}) {
    Request r;
    r.method = method;
    r.target = target;
    r.body = std::move(body);
    r.headers = std::move(headers);
    return Call(std::move(r));
  }
  Response PutScene(const std::string& name, const ::sv::testing::TestSceneSpec& spec,
                    std::map<std::string, std::string> headers = {}) {
    TempDir t;
    ::sv::testing::WriteTestScene(t.path(), spec);
    headers.emplace("content-type", "application/x-tar");
    return Call("PUT", "/v1/scenes/" + name, ::sv::testing::TarOfDirectory(t.path()), headers);
  }

  TempDir data;
  Engine engine;
  SceneStore store;
  WorkQueue render_queue;
  WorkQueue upload_queue;
  Metrics metrics;
  Service service;
};

const json kSeeds = ::sv::testing::TooFewSeeds();

// POST .../seeds takes a view specification (JSON, main's view routes) or a photo (image/*, the
// photo-seeds route of issue 15) on one route: the Content-Type picks the limit and the handler.
TEST(Service, SeedsTakeJsonOrAPhotoByContentType) {
  ServiceOptions so;
  so.json_body_limit = 100;
  so.image_body_limit = 1000;
  ServiceFixture f(so);
  Request json_head{"POST", "/v1/scenes/s/seeds"};
  json_head.headers["content-type"] = "application/json";
  EXPECT_FALSE(f.service.CheckHead(json_head, 100).has_value());
  ExpectError(*f.service.CheckHead(json_head, 101), 413, "payload_too_large", "body");
  Request photo_head{"POST", "/v1/scenes/s/seeds"};
  photo_head.headers["content-type"] = "image/jpeg";
  EXPECT_FALSE(f.service.CheckHead(photo_head, 1000).has_value());
  ExpectError(*f.service.CheckHead(photo_head, 1001), 413, "payload_too_large", "body");
  Request text_head{"POST", "/v1/scenes/s/seeds"};
  text_head.headers["content-type"] = "text/plain";
  const json e = ExpectError(*f.service.CheckHead(text_head, 10), 415, "unsupported_media_type",
                             "content-type");
  const std::string message = e["error"].value("message", "");
  EXPECT_NE(message.find("application/json"), std::string::npos) << message;
  EXPECT_NE(message.find("image/jpeg"), std::string::npos) << message;
  // Each body reaches its own handler: a photo that is not one is refused by the photo decoder,
  // a JSON body that is not a view request by the view-request parser.
  ASSERT_EQ(f.PutScene("s", {}).status, 201);
  const Response photo =
      f.Call("POST", "/v1/scenes/s/seeds", "not a photo", {{"content-type", "image/jpeg"}});
  const std::string photo_message =
      ExpectError(photo, 400, "invalid_input")["error"].value("message", "");
  EXPECT_NE(photo_message.find("the request body"), std::string::npos) << photo_message;
  const Response spec = f.Call("POST", "/v1/scenes/s/seeds", "{\"nonsense\": 1}",
                               {{"content-type", "application/json"}});
  EXPECT_EQ(spec.status, 400) << spec.body;
  EXPECT_EQ(spec.body.find("the request body"), std::string::npos) << spec.body;
}

TEST(Service, HealthListAndMetrics) {
  ServiceFixture f;
  Response h = f.Call("GET", "/healthz");
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(json::parse(h.body)["status"], "ok");
  EXPECT_EQ(json::parse(h.body)["scenes_loaded"], true);
  Response l = f.Call("GET", "/v1/scenes");
  EXPECT_EQ(l.status, 200);
  EXPECT_EQ(json::parse(l.body)["scenes"], json::array());
  f.service.Record(Request{"GET", "/v1/scenes"}, l, 0.002, 0, l.body.size());
  Response m = f.Call("GET", "/metrics");
  EXPECT_EQ(m.status, 200);
  EXPECT_EQ(m.content_type.rfind("text/plain; version=0.0.4", 0), 0u);
  EXPECT_NE(m.body.find("sparseview_http_requests_total{route=\"/v1/scenes\",method=\"GET\","
                        "status=\"200\"} 1"),
            std::string::npos)
      << m.body;
  EXPECT_NE(m.body.find("sparseview_queue_depth{queue=\"render\"} 0"), std::string::npos);
  EXPECT_NE(m.body.find("sparseview_scene_memory_budget_bytes"), std::string::npos);
}

TEST(Service, ReadinessReflectsTheEngine) {
  ServiceFixture f;
  Response r = f.Call("GET", "/readyz");
  if (f.engine.RenderAvailable()) {
    EXPECT_EQ(r.status, 200) << r.body;
  } else {
    // Without a GL context the service cannot do its main job: not ready, and says why.
    const json j = ExpectError(r, 503, "not_ready");
    EXPECT_NE(j["error"]["message"].get<std::string>().find("no OpenGL context"),
              std::string::npos);
  }
  f.service.SetDraining();
  ExpectError(f.Call("GET", "/readyz"), 503, "not_ready");
}

TEST(Service, PutSummaryImageDelete) {
  ServiceFixture f;
  Response created = f.PutScene("house", {.views = 3, .points = 10});
  ASSERT_EQ(created.status, 201) << created.body;
  EXPECT_EQ(HeaderOf(created, "Location"), "/v1/scenes/house");
  Response replaced = f.PutScene("house", {.views = 2, .points = 10});
  ASSERT_EQ(replaced.status, 200) << replaced.body;

  Response s = f.Call("GET", "/v1/scenes/house");
  ASSERT_EQ(s.status, 200);
  const json j = json::parse(s.body);
  EXPECT_EQ(j["name"], "house");
  EXPECT_EQ(j["views"].size(), 2u);
  EXPECT_EQ(j["views"][1]["width"], 64);
  EXPECT_EQ(j["views"][1]["points"], 10);
  EXPECT_EQ(j["points"], 10);
  ASSERT_EQ(j["pairs"].size(), 1u);
  EXPECT_EQ(j["pairs"][0]["views"], json({0, 1}));
  EXPECT_EQ(j["pairs"][0]["shared_points"], 10);
  EXPECT_EQ(j["memory"]["loaded"], true);
  EXPECT_GE(j["memory"]["cpu_bytes"].get<std::size_t>(), 2u * 64 * 48 * 3);

  Response img = f.Call("GET", "/v1/scenes/house/views/1/image");
  ASSERT_EQ(img.status, 200);
  EXPECT_EQ(img.content_type, "image/png");
  EXPECT_EQ(img.body, ::sv::testing::ReadBinary(f.store.Find("house")->dir() / "images/1.png"));

  ExpectError(f.Call("GET", "/v1/scenes/house/views/2/image"), 404, "view_not_found", "i");
  ExpectError(f.Call("GET", "/v1/scenes/house/views/x/image"), 400, "invalid_view", "i");
  EXPECT_EQ(f.Call("DELETE", "/v1/scenes/house").status, 204);
  ExpectError(f.Call("GET", "/v1/scenes/house"), 404, "scene_not_found", "name");
  ExpectError(f.Call("DELETE", "/v1/scenes/house"), 404, "scene_not_found", "name");
}

TEST(Service, RefusesBadUploads) {
  ServiceFixture f;
  ExpectError(f.Call("PUT", "/v1/scenes/s", "x", {{"content-type", "application/json"}}), 415,
              "unsupported_media_type", "content-type");
  ExpectError(f.Call("PUT", "/v1/scenes/s", "x", {}), 415, "unsupported_media_type");
  const std::map<std::string, std::string> tar = {{"content-type", "application/x-tar"}};
  ExpectError(f.Call("PUT", "/v1/scenes/s", std::string(1024, 'x'), tar), 400, "invalid_tar");
  ExpectError(f.Call("PUT", "/v1/scenes/s", ::sv::testing::MakeTar({{"../x", "1"}}), tar), 400,
              "invalid_tar", "tar:../x");
  ExpectError(f.Call("PUT", "/v1/scenes/s", ::sv::testing::MakeTar({{"x", "1"}}), tar), 400,
              "invalid_input");  // No scene.json.
  ExpectError(f.Call("PUT", "/v1/scenes/.hidden", ::sv::testing::MakeTar({{"x", "1"}}), tar), 400,
              "invalid_name", "name");
  EXPECT_EQ(f.store.List().size(), 0u);
}

TEST(Service, TokenGuardsPutAndDeleteOnly) {
  ServiceOptions so;
  so.token = "s3cret-token";
  ServiceFixture f(so);
  ExpectError(f.PutScene("s", {}), 401, "unauthorized");
  Response wrong = f.PutScene("s", {}, {{"authorization", "Bearer s3cret-tokem"}});
  ExpectError(wrong, 401, "unauthorized");
  EXPECT_NE(HeaderOf(wrong, "WWW-Authenticate").find("Bearer"), std::string::npos);
  ExpectError(f.PutScene("s", {}, {{"authorization", "Basic s3cret-token"}}), 401, "unauthorized");
  ASSERT_EQ(f.PutScene("s", {}, {{"authorization", "Bearer s3cret-token"}}).status, 201);
  EXPECT_EQ(f.Call("GET", "/v1/scenes/s").status, 200);  // Reads stay open.
  ExpectError(f.Call("DELETE", "/v1/scenes/s"), 401, "unauthorized");
  EXPECT_EQ(f.Call("DELETE", "/v1/scenes/s", "", {{"authorization", "Bearer s3cret-token"}}).status,
            204);
}

TEST(Service, ConstantTimeEquals) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abd", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("ab", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abcd", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("", ""));  // No token never matches.
}

TEST(Service, RoutingErrors) {
  ServiceFixture f;
  ExpectError(f.Call("GET", "/v2/scenes"), 404, "not_found");
  Response r = f.Call("PATCH", "/v1/scenes/a");
  ExpectError(r, 405, "method_not_allowed");
  EXPECT_EQ(HeaderOf(r, "Allow"), "DELETE, GET, PUT");
  ExpectError(f.Call("POST", "/healthz"), 405, "method_not_allowed");
  ExpectError(f.Call("GET", "/v1/scenes/a/b"), 404, "not_found");
  ExpectError(f.Call("GET", "/v1/scenes/bad%2Fname"), 400, "invalid_name");
}

TEST(Service, BodyLimitsAreCheckedFromTheHeader) {
  ServiceOptions so;
  so.json_body_limit = 100;
  so.upload_limit = 1000;
  ServiceFixture f(so);
  Request head{"POST", "/v1/scenes/s/render"};
  EXPECT_FALSE(f.service.CheckHead(head, 100).has_value());
  auto big = f.service.CheckHead(head, 101);
  ASSERT_TRUE(big.has_value());
  ExpectError(*big, 413, "payload_too_large", "body");
  Request put{"PUT", "/v1/scenes/s"};
  put.headers["content-type"] = "application/x-tar";
  EXPECT_FALSE(f.service.CheckHead(put, 1000).has_value());
  ExpectError(*f.service.CheckHead(put, 1001), 413, "payload_too_large");
  // The same limit applies to a complete request handed to Handle.
  ExpectError(f.Call("POST", "/v1/scenes/s/render", std::string(101, ' ')), 413,
              "payload_too_large");
}

TEST(Service, TransferAndRenderValidateThenUseTheEngine) {
  ServiceFixture f;
  ASSERT_EQ(f.PutScene("s", {}).status, 201);
  for (const std::string op : {"transfer", "render"}) {
    SCOPED_TRACE(op);
    const std::string url = "/v1/scenes/s/" + op;
    ExpectError(f.Call("POST", "/v1/scenes/nope/" + op, kSeeds.dump()), 404, "scene_not_found");
    ExpectError(f.Call("POST", url, "{not json"), 400, "invalid_json", "body");
    ExpectError(f.Call("POST", url, "[1, 2]"), 400, "invalid_json", "body");
    // 100000 nested arrays under "format": refused at the parse, not a stack overflow when the
    // error message prints the value (fuzz/request_body, issue 19).
    ExpectError(f.Call("POST", url,
                       "{\"format\": " + std::string(100000, '[') + std::string(100000, ']') + "}"),
                400, "invalid_json", "body");
    ExpectError(f.Call("POST", url, kSeeds.dump(), {{"content-type", "text/plain"}}), 415,
                "unsupported_media_type");
    Response r = f.Call("POST", url, kSeeds.dump(), {{"content-type", "application/json"}});
    const bool available = op == "render" ? f.engine.RenderAvailable() : true;
    if (!available) {
      const json j = ExpectError(r, 503, "engine_unavailable");
      EXPECT_NE(j["error"]["message"].get<std::string>().find("no OpenGL context"),
                std::string::npos);
      EXPECT_EQ(HeaderOf(r, "Retry-After"), "");  // Not an overload: retrying will not help.
      EXPECT_TRUE(r.body.find("png") == std::string::npos || r.content_type == "application/json");
    } else {
      // Three seeds: the geometry refuses (every method needs more).
      ExpectError(r, 422, "geometry_refused");
    }
  }
}

TEST(Service, RenderOptionsAreValidated) {
  ServiceFixture f;
  ASSERT_EQ(f.PutScene("s", {}).status, 201);
  auto with = [&](const char* key, json value) {
    json body = kSeeds;
    body[key] = std::move(value);
    return f.Call("POST", "/v1/scenes/s/render", body.dump());
  };
  ExpectError(with("format", "gif"), 400, "invalid_field", "format");
  ExpectError(with("quality", 0), 400, "invalid_field", "quality");
  ExpectError(with("quality", 101), 400, "invalid_field", "quality");
  ExpectError(with("quality", 50.5), 400, "invalid_field", "quality");
  ExpectError(with("overlay", json::array({"triangles", "bogus"})), 400, "invalid_field",
              "overlay");
  ExpectError(with("overlay", 3), 400, "invalid_field", "overlay");
  ExpectError(with("background", "#12345"), 400, "invalid_field", "background");
  ExpectError(with("background", json::array({0, 0, 256})), 400, "invalid_field", "background");
  ExpectError(with("interactive", 1), 400, "invalid_field", "interactive");
  ExpectError(with("interactive", "yes"), 400, "invalid_field", "interactive");
  EXPECT_TRUE(ParseRenderOptions({{"interactive", true}}).interactive);
  EXPECT_FALSE(ParseRenderOptions(json::object()).interactive);
  EXPECT_EQ(ParseRenderOptions(json::object()).quality, 0);  // The mode's default.
  const RenderOptions o = ParseRenderOptions({{"format", "jpeg"},
                                              {"quality", 75},
                                              {"overlay", "triangles,gaps"},
                                              {"background", "#ff8000"}});
  EXPECT_EQ(o.format, "jpeg");
  EXPECT_EQ(o.quality, 75);
  EXPECT_EQ(o.overlay, (std::vector<std::string>{"triangles", "gaps"}));
  EXPECT_EQ(o.background, (std::array<int, 3>{255, 128, 0}));
  EXPECT_EQ(ParseRenderOptions(json::object()).format, "png");
}

// Render answers carry a strong ETag (scene version, normalized request, renderer) and
// Cache-Control; the tag in If-None-Match gets 304 without a render, a repeat without it the
// cached bytes; a replaced scene, another request or the interactive mode get other tags.
TEST(Service, RenderAnswersHaveETagsA304AndACache) {
  ServiceFixture f;
  if (!f.engine.RenderAvailable()) GTEST_SKIP() << "no GL context";
  TempDir demo;
  ASSERT_TRUE(Engine::WriteDemoScene(demo.path()));
  const std::string tar = ::sv::testing::TarOfDirectory(demo.path());
  const auto put = [&] {
    return f.Call("PUT", "/v1/scenes/s", tar, {{"content-type", "application/x-tar"}}).status;
  };
  ASSERT_EQ(put(), 201);
  const Response seeds = f.Call("GET", "/v1/scenes/s/views/0/seeds");
  ASSERT_EQ(seeds.status, 200) << seeds.body;
  json body = json::parse(seeds.body);
  body["format"] = "jpeg";
  const std::string url = "/v1/scenes/s/render";
  const Response first = f.Call("POST", url, body.dump());
  ASSERT_EQ(first.status, 200) << first.body;
  const std::string etag = HeaderOf(first, "ETag");
  ASSERT_EQ(etag.size(), 34u) << etag;
  EXPECT_EQ(etag.front(), '"');
  EXPECT_EQ(etag.back(), '"');
  EXPECT_EQ(HeaderOf(first, "Cache-Control"), "no-cache");
  EXPECT_EQ(HeaderOf(first, "Server-Timing").find("cache;"), std::string::npos);

  // The same request, keys in another order and the ignored "report" added: same tag, served
  // from the cache with the same bytes and headers.
  json same = json::object();
  same["report"] = {{"anything", 1}};
  for (auto it = body.begin(); it != body.end(); ++it)
    same[it.key()] = it.value();
  const Response again = f.Call("POST", url, same.dump());
  ASSERT_EQ(again.status, 200);
  EXPECT_EQ(HeaderOf(again, "ETag"), etag);
  EXPECT_EQ(again.body, first.body);
  EXPECT_EQ(again.content_type, "image/jpeg");
  EXPECT_EQ(HeaderOf(again, "X-Sparseview-Triangles"), HeaderOf(first, "X-Sparseview-Triangles"));
  EXPECT_EQ(HeaderOf(again, "Server-Timing").rfind("cache;dur=", 0), 0u)
      << HeaderOf(again, "Server-Timing");

  for (const std::string& inm : {etag, "W/" + etag, "\"0000\", " + etag, std::string("*")}) {
    SCOPED_TRACE(inm);
    const Response nm = f.Call("POST", url, body.dump(), {{"if-none-match", inm}});
    EXPECT_EQ(nm.status, 304);
    EXPECT_TRUE(nm.body.empty());
    EXPECT_EQ(HeaderOf(nm, "ETag"), etag);
    EXPECT_EQ(HeaderOf(nm, "Cache-Control"), "no-cache");
  }
  // Another tag: the cached answer (a second hit).
  const Response stale = f.Call("POST", url, body.dump(), {{"if-none-match", "\"0000\""}});
  EXPECT_EQ(stale.status, 200);

  json interactive = body;
  interactive["interactive"] = true;
  const Response fast = f.Call("POST", url, interactive.dump());
  ASSERT_EQ(fast.status, 200) << fast.body;
  EXPECT_NE(HeaderOf(fast, "ETag"), etag);
  EXPECT_NE(fast.body, first.body);  // No MSAA, another JPEG quality: other bytes.

  // A bad request is refused before any tag: errors carry none.
  json bad = body;
  bad["quality"] = 0;
  const Response refused = f.Call("POST", url, bad.dump(), {{"if-none-match", "*"}});
  ExpectError(refused, 400, "invalid_field", "quality");
  EXPECT_EQ(HeaderOf(refused, "ETag"), "");

  // The scene replaced under the same name: a new version, so the old tag no longer matches.
  ASSERT_EQ(put(), 200);
  const Response replaced = f.Call("POST", url, body.dump(), {{"if-none-match", etag}});
  ASSERT_EQ(replaced.status, 200) << replaced.body;
  EXPECT_NE(HeaderOf(replaced, "ETag"), etag);

  const std::string metrics = f.Call("GET", "/metrics").body;
  EXPECT_NE(metrics.find("sparseview_render_cache_requests_total{result=\"hit\"} 2"),
            std::string::npos)
      << metrics;
  EXPECT_NE(metrics.find("sparseview_render_cache_requests_total{result=\"not_modified\"} 4"),
            std::string::npos);
  EXPECT_NE(metrics.find("sparseview_render_cache_entries 3"), std::string::npos);
}

TEST(Service, AFullRenderQueueAnswers503AtOnce) {
  ServiceFixture f({}, /*render_capacity=*/1);
  ASSERT_EQ(f.PutScene("s", {}).status, 201);
  // Occupy the one worker and the one queue slot with jobs that wait for us.
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> started;
  ASSERT_TRUE(f.render_queue.TrySubmit([&, released](WorkerState*) {
    started.set_value();
    released.wait();
  }));
  started.get_future().wait();
  ASSERT_TRUE(f.render_queue.TrySubmit([released](WorkerState*) { released.wait(); }));
  const auto t0 = std::chrono::steady_clock::now();
  Response r = f.Call("POST", "/v1/scenes/s/render", kSeeds.dump());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ExpectError(r, 503, "overloaded");
  EXPECT_EQ(HeaderOf(r, "Retry-After"), std::to_string(kRetryAfterSeconds));
  EXPECT_LT(ms, 50.0);  // Refused at once, not after waiting.
  ExpectError(f.Call("POST", "/v1/scenes/s/transfer", kSeeds.dump()), 503, "overloaded");
  EXPECT_EQ(f.render_queue.rejected(), 2u);
  release.set_value();
  // Once the queue drains, requests are accepted again (and reach the engine).
  f.render_queue.Shutdown();
}

TEST(Service, CorsIsOffByDefaultAndAllowsConfiguredOrigins) {
  {
    ServiceFixture f;
    Response r = f.Call("GET", "/v1/scenes", "", {{"origin", "http://viewer.example"}});
    EXPECT_EQ(HeaderOf(r, "Access-Control-Allow-Origin"), "");
  }
  ServiceOptions so;
  so.cors_origins = {"http://viewer.example"};
  ServiceFixture f(so);
  Response r = f.Call("GET", "/v1/scenes", "", {{"origin", "http://viewer.example"}});
  EXPECT_EQ(HeaderOf(r, "Access-Control-Allow-Origin"), "http://viewer.example");
  EXPECT_NE(HeaderOf(r, "Access-Control-Expose-Headers").find("Server-Timing"), std::string::npos);
  Response other = f.Call("GET", "/v1/scenes", "", {{"origin", "http://evil.example"}});
  EXPECT_EQ(HeaderOf(other, "Access-Control-Allow-Origin"), "");
  Response pre =
      f.Call("OPTIONS", "/v1/scenes/s/render", "",
             {{"origin", "http://viewer.example"}, {"access-control-request-method", "POST"}});
  EXPECT_EQ(pre.status, 204);
  EXPECT_NE(HeaderOf(pre, "Access-Control-Allow-Methods").find("POST"), std::string::npos);
  EXPECT_NE(HeaderOf(pre, "Access-Control-Allow-Headers").find("Authorization"), std::string::npos);
}

TEST(Service, ErrorsMapToTheirStatuses) {
  auto status_of = [](auto ex) { return ErrorFromException(std::make_exception_ptr(ex)); };
  ExpectError(status_of(GeometryError("too few seeds", "seeds")), 422, "geometry_refused", "seeds");
  ExpectError(status_of(InputError("bad x", "seeds[0].x")), 400, "invalid_input", "seeds[0].x");
  ExpectError(status_of(TarError("bad", "tar:x")), 400, "invalid_tar", "tar:x");
  ExpectError(status_of(EngineUnavailable("no GL")), 503, "engine_unavailable");
  ExpectError(status_of(std::runtime_error("boom")), 500, "internal");
}

TEST(Service, EveryRouteStatusIsInTheTable) {
  // Each route's statuses are sorted and unique, and the route table matches its own patterns.
  for (const RouteSpec& r : Routes()) {
    SCOPED_TRACE(r.pattern);
    EXPECT_TRUE(std::is_sorted(r.statuses.begin(), r.statuses.end()));
    std::string path = r.pattern;
    for (auto [from, to] : {std::pair{"{name}", "x"}, std::pair{"{i}", "0"}})
      if (auto p = path.find(from); p != std::string::npos) path.replace(p, std::strlen(from), to);
    EXPECT_EQ(MatchRoute(r.method, path).route, &r);
  }
}

}  // namespace
}  // namespace sv::server
