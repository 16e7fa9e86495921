// The persistent scene store behind /v1/scenes (issue 6). Layout of the data directory:
//
//   <data>/store.json             written once, last, on first start (after the demo scene)
//   <data>/.lock                  flock: one server per data directory
//   <data>/scenes/<name>          symbolic link -> ../versions/<name>.<id>: the current version
//   <data>/versions/<name>.<id>/  one immutable scene directory (scene.json + images)
//   <data>/tmp/                   uploads and staging, emptied at start
//
// Crash safety: an upload is extracted into tmp/, validated with LoadScene and fsynced, renamed
// into versions/, and published by renaming a new symbolic link over scenes/<name> (rename(2) is
// atomic, and each directory is fsynced after its change). A crash at any moment leaves the old
// link or the new one, each pointing at a complete directory; start-up removes tmp/ and every
// version no link points to. A scene that fails to load at start is logged and skipped (left on
// disk for the operator), never fatal.
//
// Memory: every stored scene keeps its light metadata (scene.json) in memory; the loaded form
// (pixels, precomputation, textures) is kept for as many scenes as the budget allows, evicted
// least-recently-used and reloaded on the next request that needs it. Requests hold shared_ptr
// snapshots, so a scene replaced or deleted during a render stays alive (and its old directory
// on disk) until the last request using it ends.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <istream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene/scene.h"
#include "core/scene/scene_io.h"
#include "server/http/engine.h"
#include "server/http/tar_reader.h"

namespace sv::server {

class Logger;

// Scene names in URLs and on disk: 1-64 characters of [A-Za-z0-9._-], starting with a letter or
// digit (so never "." or ".." and never hidden).
bool IsValidSceneName(const std::string& name);

struct SceneStoreOptions {
  std::filesystem::path data_dir;
  std::size_t max_memory_bytes = 2048ull << 20;  // Budget for loaded scenes (--max-scene-memory).
  LoadSceneOptions load;                         // Pixel-bomb limit (max_image_pixels).
  TarLimits tar;
  bool demo_on_first_start = true;  // Put the built-in demo scene into a new data directory.
  // Writes the demo scene into an empty directory; false when this build cannot.
  std::function<bool(const std::filesystem::path&)> write_demo;
};

// One version of one scene: its directory and metadata. Immutable except for the loaded state,
// which the store manages. When the version is superseded (replaced or deleted) and the last
// snapshot goes away, its directory is removed.
class SceneVersion {
 public:
  SceneVersion(std::string name, std::filesystem::path dir, Scene meta);
  ~SceneVersion();
  SceneVersion(const SceneVersion&) = delete;
  SceneVersion& operator=(const SceneVersion&) = delete;

  const std::string& name() const { return name_; }
  const std::filesystem::path& dir() const { return dir_; }
  // scene.json as parsed (no pixels).
  const Scene& meta() const { return meta_; }
  std::string version_id() const { return dir_.filename().string(); }

 private:
  friend class SceneStore;
  std::string name_;
  std::filesystem::path dir_;
  Scene meta_;
  std::atomic<bool> obsolete_{false};
  std::mutex load_mutex_;  // One loader at a time for this version.
  // Guarded by the store's mutex.
  std::shared_ptr<const LoadedScene> loaded_;
  std::uint64_t last_used_ = 0;
  MemoryEstimate memory_;  // Of the last load (kept for the summary while evicted).
  nlohmann::json engine_summary_ = nlohmann::json::object();
};

using SceneSnapshot = std::shared_ptr<SceneVersion>;

struct StoreStats {
  std::size_t scenes = 0;
  std::size_t loaded = 0;
  std::size_t memory_bytes = 0;  // Of loaded current scenes.
  std::size_t budget_bytes = 0;
  std::uint64_t loads = 0;  // Loads from disk (start, lazy reloads), not counting uploads.
  std::uint64_t evictions = 0;
  std::uint64_t load_failures = 0;
};

class SceneStore {
 public:
  using PrepareFn = std::function<std::shared_ptr<const LoadedScene>(Scene)>;

  SceneStore(SceneStoreOptions options, PrepareFn prepare, Logger& log);
  ~SceneStore();
  SceneStore(const SceneStore&) = delete;
  SceneStore& operator=(const SceneStore&) = delete;

  // Creates the layout, takes the lock (throws std::runtime_error when another server holds it),
  // cleans tmp/ and unreferenced versions. Fast; done before the server listens.
  void Open();
  // Seeds the demo scene on first start, then loads every stored scene (the budget evicts beyond
  // it; a scene that fails is logged and skipped). The server runs it on the upload worker while
  // it already answers /healthz; /readyz waits for it.
  void LoadAll();
  bool opened() const { return opened_.load(); }

  std::vector<SceneSnapshot> List() const;
  SceneSnapshot Find(const std::string& name) const;  // nullptr when absent.

  // The loaded form of `version`, loading it from disk when it was evicted. Throws
  // std::runtime_error when the stored copy no longer loads (logged).
  std::shared_ptr<const LoadedScene> Acquire(const SceneSnapshot& version);
  struct LoadInfo {
    bool loaded = false;    // In memory now.
    MemoryEstimate memory;  // Of the last load (scenes are loaded at least once when stored).
    nlohmann::json engine_summary = nlohmann::json::object();  // LoadedScene::engine_summary.
  };
  LoadInfo Info(const SceneSnapshot& version) const;

  struct PutResult {
    bool created = false;  // false: replaced an existing scene.
    SceneSnapshot version;
    TarStats tar;
  };
  // Extracts, validates, prepares and publishes a tar archive as scene `name`, completely or not
  // at all. Throws TarError / InputError (400), GeometryError (422).
  PutResult Put(const std::string& name, std::istream& tar);
  // The first half of Put: extracts the archive into a fresh directory inside tmp/ and returns
  // it (removed again when extraction throws). The caller commits it or removes it.
  std::filesystem::path Extract(std::istream& tar, TarStats* stats);
  // Publishes an already-written scene directory `staging` (inside tmp_dir()) as `name`: the
  // second half of Put, also used for the demo scene.
  PutResult Commit(const std::string& name, const std::filesystem::path& staging);
  // Removes scene `name`; false when it does not exist.
  bool Remove(const std::string& name);

  // A fresh, unique path inside tmp/ (not created), for uploads spooled to disk.
  std::filesystem::path NewTempPath(const std::string& prefix) const;
  StoreStats Stats() const;
  const SceneStoreOptions& options() const { return options_; }

 private:
  struct Prepared {
    Scene meta;
    std::shared_ptr<const LoadedScene> loaded;
  };
  // LoadScene(dir) + prepare, with Scene::dir set to `final_dir` (where it will live).
  Prepared LoadDir(const std::filesystem::path& dir, const std::filesystem::path& final_dir) const;
  void SetLoadedLocked(SceneVersion& v, std::shared_ptr<const LoadedScene> loaded);
  void EvictLocked(const SceneVersion* keep);
  void LoadAllAtStart();

  SceneStoreOptions options_;
  PrepareFn prepare_;
  Logger& log_;
  std::filesystem::path scenes_dir_, versions_dir_, tmp_dir_;
  int lock_fd_ = -1;
  bool first_start_ = false;
  std::atomic<bool> opened_{false};

  mutable std::mutex mutex_;  // scenes_, LRU state, counters.
  std::map<std::string, SceneSnapshot> scenes_;
  std::uint64_t tick_ = 0;
  std::size_t loaded_bytes_ = 0;
  std::uint64_t loads_ = 0, evictions_ = 0, load_failures_ = 0;

  std::mutex commit_mutex_;  // Serializes the renames that publish or remove a scene.
};

}  // namespace sv::server
