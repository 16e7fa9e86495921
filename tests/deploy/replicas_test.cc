// Two real `sparseview serve` processes on one --data directory (server/http/scene_store.h): a
// scene PUT on one is rendered by the other; a replacement and a DELETE on one are served by the
// other within 2 s; concurrent PUTs of one name on both leave one complete scene that both serve.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

using Clock = std::chrono::steady_clock;

ServerProcess::Options Replica(const std::string& name) {
  ServerProcess::Options o;
  o.args = {"--replica-name", name, "--sync-interval", "0.5"};
  return o;
}

HttpResult Put(int port, const std::string& name, const std::string& tar) {
  return HttpRequest(port, "PUT", "/v1/scenes/" + name, tar,
                     {{"Content-Type", "application/x-tar"}}, 60.0);
}

// Seconds until `done` holds, polling; -1 when it does not within `limit_s`.
double SecondsUntil(const std::function<bool()>& done, double limit_s = 5.0) {
  const auto t0 = Clock::now();
  for (;;) {
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (done()) return s;
    if (s > limit_s) return -1.0;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

struct TwoReplicas {
  TempDir home;
  ServerProcess a{home / "data", Replica("replica-a")};
  ServerProcess b{home / "data", Replica("replica-b")};
  TwoReplicas() {
    a.WaitLoaded(60.0);
    b.WaitLoaded(60.0);
  }
};

TEST(Replicas, APutOnOneIsRenderedByTheOtherAndChangesReachItWithinTwoSeconds) {
  TwoReplicas r;
  // The demo scene, created once by whichever replica started first, is served by both.
  ASSERT_EQ(r.a.Get("/v1/scenes/demo").status, 200);
  ASSERT_EQ(r.b.Get("/v1/scenes/demo").status, 200);
  // A copy of the demo scene as a new scene, PUT on a, rendered at once by b.
  TempDir scene;
  ASSERT_EQ(RunCli({"synth", "--preset", "house-occluded", "--tjunctions", "--out",
                    scene.path().string()})
                .exit_code,
            0);
  ASSERT_EQ(Put(r.a.port(), "house", GnuTarOf(scene.path())).status, 201);
  const HttpResult seeds = r.b.Get("/v1/scenes/house/views/0/seeds");
  ASSERT_EQ(seeds.status, 200) << seeds.body << r.b.Log();
  EXPECT_EQ(seeds.Header("x-sparseview-replica"), "replica-b");
  const HttpResult img = r.b.Post("/v1/scenes/house/render", seeds.body);
  ASSERT_EQ(img.status, 200) << img.body << r.b.Log();
  EXPECT_EQ(img.Header("content-type"), "image/png");
  EXPECT_EQ(img.Header("x-sparseview-replica"), "replica-b");

  // Replaced on a by a scene of 2 views: b follows within 2 s.
  TempDir small;
  WriteTestScene(small.path(), {.views = 2, .seed = 5});
  ASSERT_EQ(Put(r.a.port(), "house", TarOfDirectory(small.path())).status, 200);
  const double replaced = SecondsUntil([&] {
    const HttpResult s = r.b.Get("/v1/scenes/house");
    return s.status == 200 && s.Json()["views"].size() == 2;
  });
  EXPECT_GE(replaced, 0.0) << r.b.Log();
  EXPECT_LT(replaced, 2.0);
  // The image b serves is the new one, byte for byte.
  EXPECT_EQ(r.b.Get("/v1/scenes/house/views/1/image").body,
            ReadBinary(small.path() / "images/1.png"));

  // Deleted on b: a answers 404 within 2 s, and the store keeps no version of it.
  ASSERT_EQ(HttpRequest(r.b.port(), "DELETE", "/v1/scenes/house").status, 204);
  const double deleted = SecondsUntil([&] { return r.a.Get("/v1/scenes/house").status == 404; });
  EXPECT_GE(deleted, 0.0) << r.a.Log();
  EXPECT_LT(deleted, 2.0);
  EXPECT_EQ(HttpRequest(r.a.port(), "DELETE", "/v1/scenes/house").status, 404);
  EXPECT_EQ(r.a.Get("/metrics").body.find("sparseview_store_syncs_total 0\n"), std::string::npos);
  std::printf("a replacement reached the other replica in %.3f s, a deletion in %.3f s\n", replaced,
              deleted);
}

TEST(Replicas, ConcurrentPutsOfOneNameLeaveOneCompleteSceneOnBoth) {
  TwoReplicas r;
  TempDir one, two;
  WriteTestScene(one.path(), {.views = 2, .seed = 21, .name = "upload-one"});
  WriteTestScene(two.path(), {.views = 3, .seed = 22, .name = "upload-two"});
  const std::string tar_one = TarOfDirectory(one.path()), tar_two = TarOfDirectory(two.path());
  for (int round = 0; round < 4; ++round) {
    int status_a = 0;
    std::thread t([&] { status_a = Put(r.a.port(), "c", tar_one).status; });
    const int status_b = Put(r.b.port(), "c", tar_two).status;
    t.join();
    EXPECT_TRUE(status_a == 200 || status_a == 201) << status_a;
    EXPECT_TRUE(status_b == 200 || status_b == 201) << status_b;
  }
  // Both replicas settle on the same version, and it is one upload, whole: its name, its views,
  // each image byte for byte.
  std::string version;
  const double settled = SecondsUntil([&] {
    const HttpResult sa = r.a.Get("/v1/scenes/c"), sb = r.b.Get("/v1/scenes/c");
    if (sa.status != 200 || sb.status != 200) return false;
    version = sa.Json().value("version", "");
    return version == sb.Json().value("version", "");
  });
  ASSERT_GE(settled, 0.0);
  EXPECT_LT(settled, 2.0);
  const nlohmann::json summary = r.b.Get("/v1/scenes/c").Json();
  const bool is_two = summary["views"].size() == 3;
  const std::filesystem::path source = is_two ? two.path() : one.path();
  for (size_t i = 0; i < summary["views"].size(); ++i)
    for (ServerProcess* s : {&r.a, &r.b})
      EXPECT_EQ(s->Get("/v1/scenes/c/views/" + std::to_string(i) + "/image").body,
                ReadBinary(source / "images" / (std::to_string(i) + ".png")))
          << "view " << i;
}

}  // namespace
}  // namespace sv::testing
