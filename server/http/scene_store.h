// The persistent scene store behind /v1/scenes (issues 6 and 18), which several `sparseview serve`
// processes (replicas) may share: one host, or a ReadWriteMany volume (NFS, CephFS). Layout:
//
//   <data>/store.json             written once, last, on first start (after the demo scene)
//   <data>/.lock                  flock, shared by every replica: an older single-server build
//                                 (which locks it exclusively) cannot run beside them
//   <data>/generation             rewritten (atomically) after every publish or removal
//   <data>/locks/<name>.lock      flock: writers of one scene publish one at a time
//   <data>/locks/store.lock       flock: first-start initialisation, one replica at a time
//   <data>/scenes/<name>          symbolic link -> ../versions/<name>.<id>: the current version
//   <data>/versions/<name>.<id>/  one immutable scene directory (scene.json + images)
//   <data>/versions/<name>.<id>.ref  flock, shared by every replica that uses the version
//   <data>/tmp/<replica>/         that process's uploads and staging; <replica>.lock held while
//                                 it runs, so another replica's start removes only dead ones
//
// Crash safety: an upload is extracted into tmp/, validated with LoadScene and fsynced, renamed
// into versions/, and published by renaming a new symbolic link over scenes/<name> (rename(2) is
// atomic, and each directory is fsynced after its change). A crash at any moment leaves the old
// link or the new one, each pointing at a complete directory, so a reader on any replica sees a
// whole scene or none. Start-up removes dead replicas' tmp/ and every version that no link points
// to and no replica holds. A scene that fails to load is logged and skipped (left on disk for the
// operator), never fatal.
//
// Replicas: a PUT or DELETE on one replica takes the scene's lock, publishes and rewrites
// `generation`; every replica watches that file (inotify where the file system delivers events,
// and a poll every `sync_interval_s` for NFS, whose clients see other hosts' writes only by
// asking) and re-reads the links when it changes, so the others serve the new version within
// about one interval. A request for a name this replica does not know yet looks at the link at
// once. Two replicas writing one name concurrently each publish a complete version; the last
// publish wins, never a mix. A superseded version's directory is removed by the last replica to
// drop it (its .ref lock is then free).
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
#include <thread>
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
  // Names this process in logs and in tmp/ (the HTTP header X-Sparseview-Replica says the same).
  std::string replica = "sparseview";
  double sync_interval_s = 0.5;  // Poll of <data>/generation (also when inotify works).
};

// One version of one scene: its directory and metadata. Immutable except for the loaded state,
// which the store manages. When the version is superseded (replaced or deleted) and the last
// snapshot goes away, its directory is removed.
class SceneVersion {
 public:
  // `ref_fd`: this process's shared lock on the version's .ref file (closed by the destructor).
  SceneVersion(std::string name, std::filesystem::path dir, Scene meta, int ref_fd);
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
  int ref_fd_ = -1;
  std::atomic<bool> obsolete_{false};
  std::mutex load_mutex_;  // One loader at a time for this version.
  // Guarded by the store's mutex.
  std::shared_ptr<const LoadedScene> loaded_;
  std::uint64_t last_used_ = 0;
  MemoryEstimate memory_;  // Of the last load (kept for the summary while evicted).
  nlohmann::json engine_summary_ = nlohmann::json::object();
};

using SceneSnapshot = std::shared_ptr<SceneVersion>;

// Removes the version directory `dir` (and its .ref) when no replica holds it and returns true;
// false when one does (it removes it when it lets go) or the removal failed.
bool TryCollectVersion(const std::filesystem::path& dir);

struct StoreStats {
  std::size_t scenes = 0;
  std::size_t loaded = 0;
  std::size_t memory_bytes = 0;  // Of loaded current scenes.
  std::size_t budget_bytes = 0;
  std::uint64_t loads = 0;  // Loads from disk (start, lazy reloads), not counting uploads.
  std::uint64_t evictions = 0;
  std::uint64_t load_failures = 0;
  std::uint64_t syncs = 0;  // Re-reads of the links after another replica changed the store.
};

class SceneStore {
 public:
  using PrepareFn = std::function<std::shared_ptr<const LoadedScene>(Scene)>;

  SceneStore(SceneStoreOptions options, PrepareFn prepare, Logger& log);
  ~SceneStore();
  SceneStore(const SceneStore&) = delete;
  SceneStore& operator=(const SceneStore&) = delete;

  // Creates the layout, takes the shared lock (throws std::runtime_error when an older
  // single-server build holds the directory), removes dead replicas' tmp/ and versions nobody
  // uses. Fast; done before the server listens.
  void Open();
  // Seeds the demo scene on first start (one replica does it), then loads the stored scenes:
  // fully while the budget has room, the metadata of the rest (they load on first use). A scene
  // that fails is logged and skipped. The server runs it on the upload worker while it already
  // answers /healthz; /readyz waits for it.
  void LoadAll();
  // Starts the thread that follows other replicas' changes (after LoadAll). Idempotent.
  void StartSync();
  // Re-reads every link now if `generation` changed since the last look (what the sync thread
  // does); returns whether it changed. Tests call it to avoid waiting.
  bool SyncNow();
  bool opened() const { return opened_.load(); }

  std::vector<SceneSnapshot> List() const;
  // nullptr when absent. A name this replica does not have is looked up on disk at once (another
  // replica may have just published it).
  SceneSnapshot Find(const std::string& name);

  // The loaded form of `version`, loading it from disk when it was evicted. Throws
  // std::runtime_error when the stored copy no longer loads (logged).
  std::shared_ptr<const LoadedScene> Acquire(const SceneSnapshot& version);
  struct LoadInfo {
    bool loaded = false;    // In memory now.
    MemoryEstimate memory;  // Of the last load (scenes are loaded at least once when stored).
    nlohmann::json engine_summary = nlohmann::json::object();  // LoadedScene::engine_summary.
  };
  LoadInfo Info(const SceneSnapshot& version) const;
  // Re-counts `loaded` (this version's loaded form) at `memory` after a request grew its caches,
  // and evicts others beyond the budget. Ignored when `loaded` is no longer the loaded form.
  void Remeasure(const SceneSnapshot& version, const LoadedScene* loaded, MemoryEstimate memory);

  struct PutResult {
    bool created = false;  // false: replaced an existing scene.
    SceneSnapshot version;
    TarStats tar;
  };
  // Extracts, validates, prepares and publishes a tar archive as scene `name`, completely or not
  // at all. Throws TarError / InputError (400), GeometryError (422).
  PutResult Put(const std::string& name, std::istream& tar);
  // The first half of Put: extracts the archive into a fresh directory inside this replica's
  // tmp/ directory and returns it (removed again when extraction throws). The caller commits it
  // or removes it.
  std::filesystem::path Extract(std::istream& tar, TarStats* stats);
  // Publishes an already-written scene directory `staging` (inside tmp_dir()) as `name`: the
  // second half of Put, also used for the demo scene.
  PutResult Commit(const std::string& name, const std::filesystem::path& staging);
  // Removes scene `name`; false when it does not exist (on disk: another replica may have
  // created or removed it).
  bool Remove(const std::string& name);

  // A fresh, unique path inside this replica's tmp/ directory (not created), for uploads spooled
  // to disk.
  std::filesystem::path NewTempPath(const std::string& prefix) const;
  const std::filesystem::path& tmp_dir() const { return tmp_dir_; }
  // This process among the replicas: the name of its tmp/ directory, unique to each start (Open).
  std::string process_id() const { return tmp_dir_.filename().string(); }
  // Whether the process `id` (a process_id()) still runs: its tmp/<id>.lock is held. Used for
  // work a replica owns beyond a request (server/http/jobs.h), which another replica must not
  // take for abandoned while its owner runs.
  bool ProcessAlive(const std::string& id) const;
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
  void InitializeOnce();  // store.json and the demo, under locks/store.lock.
  // The version directory scenes/<name> links to now ("" when there is none); throws on a link
  // that does not point into versions/.
  std::string LinkedVersion(const std::string& name) const;
  // A SceneVersion for versions/<id> with metadata only (no pixels) and its .ref lock, or null
  // when the version went away meanwhile (superseded and collected).
  // With `full`: the scene with its images decoded is stored there as well (one read of the
  // version for the metadata and the load).
  SceneSnapshot OpenVersion(const std::string& name, const std::string& id, Scene* full = nullptr);
  // Brings this replica's entry for `name` in line with the link on disk. commit_mutex_ held.
  void SyncNameLocked(const std::string& name);
  // Replaces (or removes, when `v` is null) this replica's entry; mutex_ held.
  void ReplaceLocked(const std::string& name, SceneSnapshot v, SceneSnapshot* old);
  void BumpGeneration();
  std::string ReadGeneration() const;
  void Sweep();  // Removes versions no link points to and no replica holds.
  void SyncLoop();

  SceneStoreOptions options_;
  PrepareFn prepare_;
  Logger& log_;
  std::filesystem::path scenes_dir_, versions_dir_, tmp_root_, tmp_dir_, locks_dir_;
  int lock_fd_ = -1, tmp_lock_fd_ = -1;
  std::atomic<bool> opened_{false};

  std::thread sync_thread_;
  int wake_fd_ = -1;  // eventfd: stops the sync thread.
  std::string generation_seen_;
  std::mutex generation_mutex_;

  mutable std::mutex mutex_;  // scenes_, LRU state, counters.
  std::map<std::string, SceneSnapshot> scenes_;
  std::map<std::string, std::string> broken_;  // Name -> the linked version that did not load.
  std::uint64_t tick_ = 0;
  std::size_t loaded_bytes_ = 0;
  std::uint64_t loads_ = 0, evictions_ = 0, load_failures_ = 0, syncs_ = 0;
  std::atomic<std::uint64_t> released_{0};  // Loaded scenes let go (evicted, replaced, removed).

  // Serializes, within this process, the renames that publish or remove a scene and the re-reads
  // of the links (other processes: the per-scene lock files).
  std::recursive_mutex commit_mutex_;
};

}  // namespace sv::server
