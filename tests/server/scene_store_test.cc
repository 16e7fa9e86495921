// The persistent scene store: uploads are published completely or not at all, survive a restart,
// crash leftovers are cleaned, corrupt scenes are skipped, memory stays within the budget (LRU with
// lazy reload), and snapshots keep a replaced version alive while requests use it. Several stores
// (replicas) share one data directory: each follows the others' changes, concurrent writers of
// one name leave one complete scene, and a version is removed by the last replica to let go.
#include "server/http/scene_store.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <thread>

#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "server/http/log.h"
#include "tests/server/quiet_log.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::server {
namespace {

namespace fs = std::filesystem;
using ::sv::testing::ListTree;
using ::sv::testing::TempDir;
using ::sv::testing::TestSceneSpec;

// A store as the server builds it, with the engine of this build preparing scenes.
struct StoreFixture {
  explicit StoreFixture(const fs::path& data, std::size_t budget = 1u << 30,
                        const std::string& replica = "test")
      : engine(EngineOptions{}),
        store(
            [&] {
              SceneStoreOptions o;
              o.data_dir = data;
              o.max_memory_bytes = budget;
              o.demo_on_first_start = false;
              o.replica = replica;
              o.sync_interval_s = 0.1;
              return o;
            }(),
            [this](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog()) {
    store.Open();
    store.LoadAll();
  }
  Engine engine;
  SceneStore store;
};

std::string SceneTar(const TestSceneSpec& spec) {
  TempDir t;
  ::sv::testing::WriteTestScene(t.path(), spec);
  return ::sv::testing::TarOfDirectory(t.path());
}

SceneStore::PutResult Put(SceneStore& store, const std::string& name, const std::string& tar) {
  std::istringstream in(tar);
  return store.Put(name, in);
}

TEST(SceneStore, PutCreatesThenReplacesAndRemoves) {
  TempDir data;
  StoreFixture f(data.path());
  auto r1 = Put(f.store, "a", SceneTar({.views = 2}));
  EXPECT_TRUE(r1.created);
  auto r2 = Put(f.store, "a", SceneTar({.views = 3}));
  EXPECT_FALSE(r2.created);
  ASSERT_NE(f.store.Find("a"), nullptr);
  EXPECT_EQ(f.store.Find("a")->meta().views.size(), 3u);
  EXPECT_EQ(f.store.List().size(), 1u);
  EXPECT_TRUE(fs::is_symlink(data / "scenes/a"));
  EXPECT_TRUE(f.store.Remove("a"));
  EXPECT_FALSE(f.store.Remove("a"));
  EXPECT_EQ(f.store.Find("a"), nullptr);
  EXPECT_FALSE(fs::exists(fs::symlink_status(data / "scenes/a")));
}

TEST(SceneStore, ScenesSurviveARestart) {
  TempDir data;
  std::string image_before;
  {
    StoreFixture f(data.path());
    Put(f.store, "kept", SceneTar({.views = 3, .seed = 7}));
    image_before = ::sv::testing::ReadBinary(f.store.Find("kept")->dir() / "images/0.png");
  }
  StoreFixture f(data.path());
  auto v = f.store.Find("kept");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->meta().views.size(), 3u);
  EXPECT_EQ(::sv::testing::ReadBinary(v->dir() / "images/0.png"), image_before);
  EXPECT_EQ(f.store.Stats().loaded, 1u);
}

TEST(SceneStore, AnInvalidUploadLeavesThePreviousVersionAndNoDebris) {
  TempDir data;
  StoreFixture f(data.path());
  Put(f.store, "s", SceneTar({.views = 2}));
  const auto before = f.store.Find("s");
  const auto tree_before = ListTree(data.path());
  // A tar without scene.json, one whose image is missing, and one that is not a tar.
  EXPECT_THROW(Put(f.store, "s", ::sv::testing::MakeTar({{"x.txt", "x"}})), InputError);
  EXPECT_THROW(
      Put(f.store, "s", ::sv::testing::MakeTar({{"scene.json", R"({"version":1,"name":"n","views":[
        {"image":"a.png","width":4,"height":4,"points":[]},
        {"image":"b.png","width":4,"height":4,"points":[]}]})"}})),
      InputError);
  EXPECT_THROW(Put(f.store, "s", std::string(4096, 'z')), TarError);
  EXPECT_EQ(f.store.Find("s"), before);
  EXPECT_EQ(ListTree(data.path()), tree_before);  // tmp/ is empty again, versions/ unchanged.
}

TEST(SceneStore, StartCleansCrashLeftoversAndKeepsPublishedScenes) {
  TempDir data;
  fs::path live_dir;
  {
    StoreFixture f(data.path());
    Put(f.store, "live", SceneTar({}));
    live_dir = f.store.Find("live")->dir();
  }
  // What a crash can leave: a half-extracted upload in tmp/, a version renamed into versions/
  // whose link was never published.
  // A dead replica's staging directory (its lock file free) and an older build's upload directly
  // in tmp/.
  fs::create_directories(data / "tmp/put-crashed/images");
  fs::create_directories(data / "tmp/replica-dead/put-x/images");
  std::ofstream(data / "tmp/replica-dead.lock") << "";
  ::sv::testing::WriteTestScene(data / "versions/live.orphan", {});
  StoreFixture f(data.path());
  // Only this store's own (empty) staging directory and its lock remain.
  const fs::path own = f.store.tmp_dir().filename();
  EXPECT_EQ(ListTree(data / "tmp"),
            (std::vector<std::string>{own.string(), own.string() + ".lock"}));
  EXPECT_FALSE(fs::exists(data / "versions/live.orphan"));
  ASSERT_NE(f.store.Find("live"), nullptr);
  EXPECT_EQ(f.store.Find("live")->dir(), live_dir);
}

TEST(SceneStore, ACorruptStoredSceneIsSkippedNotFatal) {
  TempDir data;
  {
    StoreFixture f(data.path());
    Put(f.store, "good", SceneTar({.seed = 1}));
    Put(f.store, "bad", SceneTar({.seed = 2}));
    std::ofstream(f.store.Find("bad")->dir() / "scene.json") << "{ not json";
  }
  fs::create_directories(data / "scenes/plain-dir");  // Not a link: refused as well.
  StoreFixture f(data.path());
  EXPECT_NE(f.store.Find("good"), nullptr);
  EXPECT_EQ(f.store.Find("bad"), nullptr);
  EXPECT_EQ(f.store.Find("plain-dir"), nullptr);
  EXPECT_EQ(f.store.Stats().load_failures, 1u);
  // The corrupt scene can be replaced by a good upload.
  EXPECT_TRUE(Put(f.store, "bad", SceneTar({.seed = 3})).created);
}

TEST(SceneStore, AnOlderSingleServerBuildKeepsReplicasOut) {
  TempDir data;
  fs::create_directories(data.path());
  // What the single-server build did: an exclusive flock on <data>/.lock for its lifetime.
  const int fd = ::open((data / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  Engine engine(EngineOptions{});
  SceneStoreOptions o;
  o.data_dir = data.path();
  SceneStore store(
      o, [&](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog());
  try {
    store.Open();
    FAIL() << "a store opened a directory an older server holds exclusively";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("older sparseview server"), std::string::npos) << e.what();
  }
  ::close(fd);
}

TEST(SceneStore, TwoReplicasShareOneDataDirectory) {
  TempDir data;
  StoreFixture a(data.path(), 1u << 30, "a");
  StoreFixture b(data.path(), 1u << 30, "b");
  // Created on a: b finds it at once (a miss looks at the link), with the same version.
  Put(a.store, "s", SceneTar({.views = 2, .seed = 1}));
  SceneSnapshot in_b = b.store.Find("s");
  ASSERT_NE(in_b, nullptr);
  EXPECT_EQ(in_b->dir(), a.store.Find("s")->dir());
  auto loaded = b.store.Acquire(in_b);  // b loads its own copy from the shared directory.
  EXPECT_FALSE(loaded->scene.views[1].pixels.empty());
  const fs::path v1 = in_b->dir();
  // Replaced on a: b serves the new version after its next sync; the old directory stays while
  // b's request still holds it, and goes with the last holder.
  Put(a.store, "s", SceneTar({.views = 3, .seed = 2}));
  EXPECT_TRUE(fs::exists(v1 / "scene.json"));
  EXPECT_TRUE(b.store.SyncNow());
  EXPECT_EQ(b.store.Find("s")->meta().views.size(), 3u);
  EXPECT_EQ(b.store.Find("s")->dir(), a.store.Find("s")->dir());
  EXPECT_TRUE(fs::exists(v1 / "scene.json"));  // b's snapshot.
  in_b.reset();
  EXPECT_FALSE(fs::exists(v1));
  EXPECT_FALSE(fs::exists(v1.string() + ".ref"));
  // Replacing on b what a published: a drops its copy at the next sync.
  EXPECT_FALSE(Put(b.store, "s", SceneTar({.views = 2, .seed = 3})).created);
  EXPECT_TRUE(a.store.SyncNow());
  EXPECT_EQ(a.store.Find("s")->dir(), b.store.Find("s")->dir());
  // Deleted on b: a no longer has it after its sync; deleting again on a is a 404.
  EXPECT_TRUE(b.store.Remove("s"));
  EXPECT_TRUE(a.store.SyncNow());
  EXPECT_EQ(a.store.Find("s"), nullptr);
  EXPECT_FALSE(a.store.Remove("s"));
  EXPECT_FALSE(a.store.SyncNow());  // Nothing changed since.
  // A name b never saw is deleted there all the same (the link is the truth).
  Put(a.store, "t", SceneTar({}));
  EXPECT_TRUE(b.store.Remove("t"));
  EXPECT_TRUE(a.store.SyncNow());
  EXPECT_EQ(a.store.Find("t"), nullptr);
  // Nothing left on disk of either scene.
  std::vector<std::string> versions;
  for (const auto& e : fs::directory_iterator(data / "versions"))
    versions.push_back(e.path().filename().string());
  EXPECT_TRUE(versions.empty()) << ::testing::PrintToString(versions);
}

TEST(SceneStore, TheSyncThreadFollowsAnotherReplicaWithinTwoSeconds) {
  TempDir data;
  StoreFixture a(data.path(), 1u << 30, "a");
  StoreFixture b(data.path(), 1u << 30, "b");
  b.store.StartSync();
  const auto listed = [&](std::size_t views) {
    for (const SceneSnapshot& v : b.store.List())  // List() never looks at the disk itself.
      if (v->name() == "s" && v->meta().views.size() == views) return true;
    return false;
  };
  const auto wait = [&](const std::function<bool()>& done) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!done() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return done();
  };
  Put(a.store, "s", SceneTar({.views = 2}));
  EXPECT_TRUE(wait([&] { return listed(2); }));
  Put(a.store, "s", SceneTar({.views = 3}));
  EXPECT_TRUE(wait([&] { return listed(3); }));
  a.store.Remove("s");
  EXPECT_TRUE(wait([&] { return b.store.List().empty(); }));
  EXPECT_GE(b.store.Stats().syncs, 3u);
}

TEST(SceneStore, ConcurrentWritersOfOneNameLeaveOneCompleteScene) {
  // Two replicas publish different scenes under one name at the same time, over and over, while a
  // reader on each checks that whatever it finds is one of the uploads, whole.
  TempDir data;
  StoreFixture a(data.path(), 1u << 30, "a");
  StoreFixture b(data.path(), 1u << 30, "b");
  const std::string tar_a = SceneTar({.views = 2, .seed = 11, .name = "from-a"});
  const std::string tar_b = SceneTar({.views = 3, .seed = 12, .name = "from-b"});
  std::map<std::string, std::vector<std::string>> images;  // scene name -> image bytes per view.
  for (const auto& [label, tar] : {std::pair{"from-a", tar_a}, std::pair{"from-b", tar_b}}) {
    TempDir t;
    std::istringstream in(tar);
    ExtractTar(in, t.path(), TarLimits{});
    const Scene sc = LoadScene(t.path(), {.decode_images = false});
    for (const auto& v : sc.views)
      images[label].push_back(::sv::testing::ReadBinary(t.path() / v.image));
  }
  const auto check = [&](StoreFixture& f, std::string* problem) {
    SceneSnapshot v = f.store.Find("s");
    if (!v) return;
    const Scene sc = LoadScene(v->dir(), {.decode_images = false});
    const auto it = images.find(sc.name);
    if (it == images.end() || it->second.size() != sc.views.size() || v->meta().name != sc.name) {
      *problem = "unexpected scene " + sc.name;
      return;
    }
    for (size_t i = 0; i < sc.views.size(); ++i)
      if (::sv::testing::ReadBinary(v->dir() / sc.views[i].image) != it->second[i])
        *problem = "view " + std::to_string(i) + " of " + sc.name + " is not the uploaded one";
  };
  std::atomic<bool> stop{false};
  std::string problem_a, problem_b;
  std::thread reader([&] {
    while (!stop) {
      check(a, &problem_a);
      check(b, &problem_b);
      b.store.SyncNow();
    }
  });
  std::thread writer_b([&] {
    for (int i = 0; i < 6; ++i)
      Put(b.store, "s", tar_b);
  });
  for (int i = 0; i < 6; ++i)
    Put(a.store, "s", tar_a);
  writer_b.join();
  stop = true;
  reader.join();
  EXPECT_EQ(problem_a, "");
  EXPECT_EQ(problem_b, "");
  a.store.SyncNow();
  b.store.SyncNow();
  std::string final_problem;
  check(a, &final_problem);
  EXPECT_EQ(final_problem, "");
  EXPECT_EQ(a.store.Find("s")->dir(), b.store.Find("s")->dir());
  // Every superseded version is gone: the current directory and its .ref remain.
  std::vector<std::string> versions;
  for (const auto& e : fs::directory_iterator(data / "versions"))
    versions.push_back(e.path().filename().string());
  const std::string current = a.store.Find("s")->dir().filename().string();
  std::sort(versions.begin(), versions.end());
  EXPECT_EQ(versions, (std::vector<std::string>{current, current + ".ref"}));
}

TEST(SceneStore, EvictsLeastRecentlyUsedBeyondTheBudgetAndReloadsLazily) {
  // Each scene: 2 views of 200x150 pixels, decoded (180,000 bytes), as GL textures with mipmaps
  // when GL is present, plus the precomputation. Measured once, then a budget with room for two.
  const TestSceneSpec spec{.views = 2, .width = 200, .height = 150};
  std::size_t one = 0;
  {
    TempDir probe;
    StoreFixture p(probe.path(), std::size_t(1) << 30);
    Put(p.store, "a", SceneTar(spec));
    one = p.store.Stats().memory_bytes;
  }
  ASSERT_GT(one, 180'000u);
  TempDir data;
  StoreFixture f(data.path(), one * 5 / 2);
  Put(f.store, "a", SceneTar(spec));
  Put(f.store, "b", SceneTar(spec));
  EXPECT_EQ(f.store.Stats().loaded, 2u);
  f.store.Acquire(f.store.Find("a"));  // a is now more recent than b.
  Put(f.store, "c", SceneTar(spec));
  StoreStats st = f.store.Stats();
  EXPECT_EQ(st.loaded, 2u);
  EXPECT_EQ(st.evictions, 1u);
  EXPECT_LE(st.memory_bytes, st.budget_bytes);
  EXPECT_FALSE(f.store.Info(f.store.Find("b")).loaded);  // The least recently used one.
  EXPECT_TRUE(f.store.Info(f.store.Find("a")).loaded);
  // b comes back on demand, with its pixels, and pushes out the now least recent (a).
  auto b = f.store.Acquire(f.store.Find("b"));
  ASSERT_EQ(b->scene.views.size(), 2u);
  EXPECT_FALSE(b->scene.views[0].pixels.empty());
  EXPECT_EQ(f.store.Stats().loads, 1u);
  EXPECT_FALSE(f.store.Info(f.store.Find("a")).loaded);
  EXPECT_LE(f.store.Stats().memory_bytes, f.store.Stats().budget_bytes);
}

TEST(SceneStore, ASnapshotOutlivesReplacementAndDeletion) {
  TempDir data;
  StoreFixture f(data.path());
  Put(f.store, "s", SceneTar({.views = 2}));
  SceneSnapshot old = f.store.Find("s");
  auto loaded = f.store.Acquire(old);
  const fs::path old_dir = old->dir();
  Put(f.store, "s", SceneTar({.views = 3}));
  // The request that holds the old version still reads its files and pixels.
  EXPECT_TRUE(fs::exists(old_dir / "scene.json"));
  EXPECT_EQ(loaded->scene.views.size(), 2u);
  EXPECT_FALSE(loaded->scene.views[1].pixels.empty());
  old.reset();
  EXPECT_FALSE(fs::exists(old_dir));  // Gone with the last snapshot.
  SceneSnapshot current = f.store.Find("s");
  const fs::path current_dir = current->dir();
  EXPECT_TRUE(f.store.Remove("s"));
  EXPECT_TRUE(fs::exists(current_dir));
  current.reset();
  EXPECT_FALSE(fs::exists(current_dir));
}

TEST(SceneStore, PixelBombsAreRefusedBeforeDecoding) {
  TempDir data;
  Engine engine(EngineOptions{});
  SceneStoreOptions o;
  o.data_dir = data.path();
  o.load.max_image_pixels = 100 * 100;
  SceneStore store(
      o, [&](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog());
  store.Open();
  store.LoadAll();
  try {
    Put(store, "big", SceneTar({.width = 200, .height = 100}));
    FAIL() << "accepted a 200x100 image with a 10,000 pixel limit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than the limit"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.Find("big"), nullptr);
}

TEST(SceneStore, SceneNames) {
  EXPECT_TRUE(IsValidSceneName("merton_college"));
  EXPECT_TRUE(IsValidSceneName("a.b-c_9"));
  EXPECT_FALSE(IsValidSceneName(""));
  EXPECT_FALSE(IsValidSceneName("."));
  EXPECT_FALSE(IsValidSceneName(".."));
  EXPECT_FALSE(IsValidSceneName(".hidden"));
  EXPECT_FALSE(IsValidSceneName("a/b"));
  EXPECT_FALSE(IsValidSceneName("a%2fb"));
  EXPECT_FALSE(IsValidSceneName(std::string(65, 'a')));
}

}  // namespace
}  // namespace sv::server
