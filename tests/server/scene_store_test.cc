// The persistent scene store: uploads are published completely or not at all, survive a restart,
// crash leftovers are cleaned, corrupt scenes are skipped, memory stays within the budget (LRU with
// lazy reload), and snapshots keep a replaced version alive while requests use it.
#include "server/http/scene_store.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/util/error.h"
#include "server/http/log.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::server {
namespace {

namespace fs = std::filesystem;
using ::sv::testing::ListTree;
using ::sv::testing::TempDir;
using ::sv::testing::TestSceneSpec;

Logger& QuietLog() {
  static Logger log(2, false);
  return log;
}

// A store as the server builds it, with the engine of this build preparing scenes.
struct StoreFixture {
  explicit StoreFixture(const fs::path& data, std::size_t budget = 1u << 30)
      : engine(EngineOptions{}),
        store(
            [&] {
              SceneStoreOptions o;
              o.data_dir = data;
              o.max_memory_bytes = budget;
              o.demo_on_first_start = false;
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
  fs::create_directories(data / "tmp/put-crashed/images");
  ::sv::testing::WriteTestScene(data / "versions/live.orphan", {});
  StoreFixture f(data.path());
  EXPECT_TRUE(fs::is_empty(data / "tmp"));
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

TEST(SceneStore, OneServerPerDataDirectory) {
  TempDir data;
  StoreFixture f(data.path());
  Engine engine(EngineOptions{});
  SceneStoreOptions o;
  o.data_dir = data.path();
  SceneStore second(
      o, [&](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog());
  try {
    second.Open();
    FAIL() << "a second store opened a locked data directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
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
