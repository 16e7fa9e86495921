#include "server/http/scene_store.h"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/file.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/fs.h"
#include "server/http/log.h"

namespace sv::server {
namespace fs = std::filesystem;

namespace {

bool IsAsciiAlnum(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}

std::string Errno() {
  return std::strerror(errno);
}

// A loaded scene without its pixels (they are the loaded scene's): what a version keeps.
Scene MetadataOf(const Scene& scene) {
  Scene meta = scene;
  for (auto& v : meta.views)
    v.pixels.release();
  return meta;
}

}  // namespace

bool IsValidSceneName(const std::string& name) {
  if (name.empty() || name.size() > 64 || !IsAsciiAlnum(name[0])) return false;
  for (char c : name)
    if (!IsAsciiAlnum(c) && c != '.' && c != '_' && c != '-') return false;
  return true;
}

SceneVersion::SceneVersion(std::string name, fs::path dir, Scene meta, int ref_fd)
    : name_(std::move(name)), dir_(std::move(dir)), meta_(std::move(meta)), ref_fd_(ref_fd) {}

SceneVersion::~SceneVersion() {
  if (ref_fd_ >= 0) ::close(ref_fd_);  // This process no longer uses the version.
  // The last request using a superseded version is done: its directory is garbage now unless
  // another replica still uses it (then that replica removes it when it lets go).
  if (obsolete_.load()) TryCollectVersion(dir_);
}

namespace {

// Opens (creating with O_CREAT) and flocks `path`; -1 when `nonblocking` and someone else holds
// a conflicting lock. Throws on other errors.
int LockFile(const fs::path& path, int how, bool create = true) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), 0644);
  if (fd < 0) {
    if (!create && errno == ENOENT) return -1;
    throw std::runtime_error("cannot open " + path.string() + ": " + Errno());
  }
  while (::flock(fd, how) != 0) {
    if (errno == EINTR) continue;
    const int e = errno;
    ::close(fd);
    if (e == EWOULDBLOCK) return -1;
    throw std::runtime_error("cannot lock " + path.string() + ": " + std::strerror(e));
  }
  return fd;
}

// True when `fd` is still the file at `path` (not unlinked and recreated by someone who removed
// the lock file while we waited for it).
bool StillAt(int fd, const fs::path& path) {
  struct stat a {
  }, b{};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_ino == b.st_ino &&
         a.st_dev == b.st_dev;
}

struct FdLock {
  int fd = -1;
  ~FdLock() {
    if (fd >= 0) ::close(fd);
  }
};

fs::path RefPath(const fs::path& version_dir) {
  return version_dir.parent_path() / (version_dir.filename().string() + ".ref");
}

}  // namespace

bool TryCollectVersion(const fs::path& version_dir) {
  const fs::path ref = RefPath(version_dir);
  int fd = -1;
  try {
    fd = LockFile(ref, LOCK_EX | LOCK_NB);
  } catch (const std::exception&) {
    return false;
  }
  if (fd < 0) return false;  // A replica still uses it.
  FdLock hold{fd};
  if (!StillAt(fd, ref)) return false;
  std::error_code ec;
  fs::remove_all(version_dir, ec);
  if (ec) return false;
  ::unlink(ref.c_str());
  return true;
}

SceneStore::SceneStore(SceneStoreOptions options, PrepareFn prepare, Logger& log)
    : options_(std::move(options)), prepare_(std::move(prepare)), log_(log) {
  scenes_dir_ = options_.data_dir / "scenes";
  versions_dir_ = options_.data_dir / "versions";
  tmp_root_ = options_.data_dir / "tmp";
  locks_dir_ = options_.data_dir / "locks";
}

SceneStore::~SceneStore() {
  if (sync_thread_.joinable()) {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
    sync_thread_.join();
  }
  if (wake_fd_ >= 0) ::close(wake_fd_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    scenes_.clear();
  }
  if (!tmp_dir_.empty() && tmp_lock_fd_ >= 0) {
    std::error_code ec;
    fs::remove_all(tmp_dir_, ec);
    ::unlink((tmp_dir_.string() + ".lock").c_str());
    ::close(tmp_lock_fd_);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

fs::path SceneStore::NewTempPath(const std::string& prefix) const {
  return tmp_dir_ / (prefix + "-" + UniqueName());
}

void SceneStore::Open() {
  const fs::path& data = options_.data_dir;
  fs::create_directories(data);
  const fs::path lock_path = data / ".lock";
  lock_fd_ = LockFile(lock_path, LOCK_SH | LOCK_NB);
  if (lock_fd_ < 0)
    throw std::runtime_error("data directory " + data.string() +
                             " is in use by an older sparseview server that does not share it (" +
                             lock_path.string() + " is locked exclusively)");
  for (const fs::path& d : {scenes_dir_, versions_dir_, tmp_root_, locks_dir_})
    fs::create_directories(d);

  // Leftovers of dead replicas (crashed during an upload): their tmp/<replica>.lock is free.
  for (const auto& e : fs::directory_iterator(tmp_root_)) {
    const fs::path p = e.path();
    std::error_code ec;
    if (p.extension() == ".lock") {
      const int fd = LockFile(p, LOCK_EX | LOCK_NB);
      if (fd < 0) continue;  // A live replica's.
      FdLock hold{fd};
      fs::remove_all(p.parent_path() / p.stem(), ec);
      ::unlink(p.c_str());
    } else if (!fs::exists(p.string() + ".lock", ec)) {
      fs::remove_all(p, ec);  // Older layout: uploads directly in tmp/.
    }
  }
  const std::string me = "replica-" + std::to_string(::getpid()) + "-" + UniqueName();
  tmp_dir_ = tmp_root_ / me;
  tmp_lock_fd_ = LockFile(tmp_root_ / (me + ".lock"), LOCK_EX);
  fs::create_directories(tmp_dir_);
  Sweep();
  SyncDirectory(tmp_root_);
  SyncDirectory(versions_dir_);
}

bool SceneStore::ProcessAlive(const std::string& id) const {
  if (id == process_id()) return true;
  if (id.rfind("replica-", 0) != 0 || id.find('/') != std::string::npos) return false;
  const fs::path lock = tmp_root_ / (id + ".lock");
  std::error_code ec;
  if (!fs::exists(lock, ec)) return false;  // Removed by the start of a replica after it died.
  const int fd = LockFile(lock, LOCK_SH | LOCK_NB, /*create=*/false);
  if (fd < 0) return fs::exists(lock, ec);  // Held exclusively: it runs (or just went).
  ::close(fd);
  return false;
}

void SceneStore::Sweep() {
  std::set<std::string> linked;
  for (const auto& e : fs::directory_iterator(scenes_dir_)) {
    std::error_code ec;
    if (e.is_symlink(ec)) linked.insert(fs::read_symlink(e.path(), ec).filename().string());
  }
  for (const auto& e : fs::directory_iterator(versions_dir_)) {
    const fs::path p = e.path();
    const bool ref = p.extension() == ".ref";
    const fs::path dir = ref ? p.parent_path() / p.stem() : p;
    if (linked.count(dir.filename().string())) {
      if (!ref && !fs::exists(RefPath(dir))) {
        // A store written before replicas shared it: give the version its .ref.
        const int fd = LockFile(RefPath(dir), LOCK_SH);
        ::close(fd);
      }
      continue;
    }
    std::error_code ec;
    if (ref && fs::exists(dir, ec)) continue;  // Handled with its directory.
    if (TryCollectVersion(dir) && !ref)
      log_.Info("removed unreferenced scene version", {{"path", dir.string()}});
  }
}

void SceneStore::InitializeOnce() {
  const fs::path& data = options_.data_dir;
  FdLock init{LockFile(locks_dir_ / "store.lock", LOCK_EX)};
  if (fs::exists(data / "store.json")) return;  // Another replica, or an earlier start, did it.
  if (options_.demo_on_first_start && options_.write_demo) {
    const fs::path staging = NewTempPath("demo");
    try {
      fs::create_directories(staging);
      if (options_.write_demo(staging)) {
        Commit("demo", staging);
        log_.Info("created the demo scene", {{"scene", "demo"}});
      } else {
        log_.Warn("this build cannot generate the demo scene (core/synth not built in)");
      }
    } catch (const std::exception& e) {
      log_.Error("demo scene failed", {{"error", e.what()}});
    }
    std::error_code ec;
    fs::remove_all(staging, ec);
  }
  WriteFileAtomic(
      data / "store.json",
      nlohmann::json{{"format", "sparseview-store"}, {"version", 1}, {"created", NowRfc3339()}}
              .dump(1) +
          "\n");
}

void SceneStore::LoadAll() {
  InitializeOnce();
  {
    std::lock_guard<std::mutex> g(generation_mutex_);
    generation_seen_ = ReadGeneration();  // Changes from here on are the sync thread's.
  }
  LoadAllAtStart();
  opened_ = true;
}

std::string SceneStore::LinkedVersion(const std::string& name) const {
  const fs::path entry = scenes_dir_ / name;
  std::error_code ec;
  const auto st = fs::symlink_status(entry, ec);
  if (ec || !fs::exists(st)) return "";
  if (!fs::is_symlink(st))
    throw std::runtime_error("not a link into versions/ (the store publishes scenes as links)");
  const fs::path target = fs::read_symlink(entry, ec);
  if (ec) return "";  // Removed meanwhile.
  if (target.parent_path() != fs::path("../versions") || !IsValidSceneName(name))
    throw std::runtime_error("its link does not point to a version directory (" + target.string() +
                             ")");
  return target.filename().string();
}

SceneSnapshot SceneStore::OpenVersion(const std::string& name, const std::string& id, Scene* full) {
  const fs::path dir = versions_dir_ / id;
  // The writer created the .ref before publishing; without it the version was collected.
  const int fd = LockFile(RefPath(dir), LOCK_SH, /*create=*/false);
  if (fd < 0) return nullptr;
  FdLock hold{fd};
  std::error_code ec;
  if (!StillAt(fd, RefPath(dir)) || !fs::is_directory(dir, ec)) return nullptr;
  LoadSceneOptions load = options_.load;
  if (!full) load.decode_images = false;
  Scene meta = LoadScene(dir, load);
  meta.dir = dir;
  if (full) {
    *full = std::move(meta);
    meta = MetadataOf(*full);
  }
  hold.fd = -1;
  return std::make_shared<SceneVersion>(name, dir, std::move(meta), fd);
}

void SceneStore::LoadAllAtStart() {
  std::lock_guard<std::recursive_mutex> commit(commit_mutex_);
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(scenes_dir_))
    entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& entry : entries) {
    const std::string name = entry.filename().string();
    if (!IsValidSceneName(name)) {
      log_.Warn("scene skipped: not a valid scene name", {{"path", entry.string()}});
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (scenes_.count(name)) continue;  // The demo, committed above.
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::string id;
    try {
      id = LinkedVersion(name);
    } catch (const std::exception& e) {
      // Placed there by hand: left for the operator, not a scene that failed to load.
      log_.Error("scene skipped", {{"scene", name}, {"error", e.what()}});
      continue;
    }
    if (id.empty()) continue;  // Removed meanwhile by another replica.
    try {
      bool room = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        room = loaded_bytes_ < options_.max_memory_bytes;
      }
      // Fully loaded while the budget has room; beyond it, only the metadata (validated at
      // publish; the pixels load on first use).
      Scene full;
      SceneSnapshot v = OpenVersion(name, id, room ? &full : nullptr);
      if (!v) continue;
      const auto t_read = std::chrono::steady_clock::now();
      std::shared_ptr<const LoadedScene> loaded;
      if (room) loaded = prepare_(std::move(full));
      const bool is_loaded = loaded != nullptr;
      std::lock_guard<std::mutex> lock(mutex_);
      scenes_[name] = v;
      if (loaded) {
        ++loads_;
        SetLoadedLocked(*v, std::move(loaded));
        EvictLocked(v.get());
      }
      log_.Info(
          is_loaded ? "scene loaded" : "scene indexed (loads on first use)",
          {{"scene", name},
           {"views", v->meta().views.size()},
           {"memory_bytes", v->memory_.total()},
           {"read_ms", std::chrono::duration<double, std::milli>(t_read - t0).count()},
           {"ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                      .count()}});
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++load_failures_;
      broken_[name] = id;
      log_.Error("scene skipped: it does not load", {{"scene", name}, {"error", e.what()}});
    }
  }
}

SceneStore::Prepared SceneStore::LoadDir(const fs::path& dir, const fs::path& final_dir) const {
  Scene scene = LoadScene(dir, options_.load);
  scene.dir = final_dir;
  Prepared p;
  p.meta = MetadataOf(scene);
  p.loaded = prepare_(std::move(scene));
  return p;
}

std::vector<SceneSnapshot> SceneStore::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<SceneSnapshot> out;
  out.reserve(scenes_.size());
  for (const auto& [name, v] : scenes_)
    out.push_back(v);
  return out;
}

SceneSnapshot SceneStore::Find(const std::string& name) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = scenes_.find(name);
    if (it != scenes_.end()) return it->second;
  }
  // Not known here: another replica may have published it since the last sync.
  if (!opened_ || !IsValidSceneName(name)) return nullptr;
  std::error_code ec;
  if (!fs::is_symlink(fs::symlink_status(scenes_dir_ / name, ec))) return nullptr;
  std::lock_guard<std::recursive_mutex> commit(commit_mutex_);
  SyncNameLocked(name);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scenes_.find(name);
  return it == scenes_.end() ? nullptr : it->second;
}

SceneStore::LoadInfo SceneStore::Info(const SceneSnapshot& version) const {
  std::lock_guard<std::mutex> lock(mutex_);
  LoadInfo info;
  info.loaded = version->loaded_ != nullptr;
  info.memory = version->memory_;
  info.engine_summary = version->engine_summary_;
  return info;
}

std::shared_ptr<const LoadedScene> SceneStore::Acquire(const SceneSnapshot& v) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (v->loaded_) {
      v->last_used_ = ++tick_;
      return v->loaded_;
    }
  }
  std::lock_guard<std::mutex> loading(v->load_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (v->loaded_) {  // Loaded by the request we waited for.
      v->last_used_ = ++tick_;
      return v->loaded_;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  Prepared p;
  try {
    p = LoadDir(v->dir(), v->dir());
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++load_failures_;
    log_.Error("scene reload failed", {{"scene", v->name()}, {"error", e.what()}});
    throw std::runtime_error("scene \"" + v->name() +
                             "\" could not be reloaded from disk: " + e.what());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++loads_;
  SetLoadedLocked(*v, p.loaded);
  EvictLocked(v.get());
  log_.Info(
      "scene reloaded",
      {{"scene", v->name()},
       {"memory_bytes", v->memory_.total()},
       {"ms",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()}});
  return p.loaded;
}

void SceneStore::Remeasure(const SceneSnapshot& v, const LoadedScene* loaded,
                           MemoryEstimate memory) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!loaded || v->loaded_.get() != loaded || v->obsolete_) return;
  if (memory.total() == v->memory_.total()) return;
  loaded_bytes_ = loaded_bytes_ - v->memory_.total() + memory.total();
  v->memory_ = memory;
  EvictLocked(v.get());
}

void SceneStore::SetLoadedLocked(SceneVersion& v, std::shared_ptr<const LoadedScene> loaded) {
  v.memory_ = loaded->memory;
  v.engine_summary_ = loaded->engine_summary;
  v.loaded_ = std::move(loaded);
  v.last_used_ = ++tick_;
  if (!v.obsolete_) loaded_bytes_ += v.memory_.total();
}

void SceneStore::EvictLocked(const SceneVersion* keep) {
  while (loaded_bytes_ > options_.max_memory_bytes) {
    SceneVersion* victim = nullptr;
    for (const auto& [name, v] : scenes_)
      if (v->loaded_ && v.get() != keep && (!victim || v->last_used_ < victim->last_used_))
        victim = v.get();
    if (!victim) {
      log_.Warn("scene memory above the budget with one scene loaded",
                {{"memory_bytes", loaded_bytes_}, {"budget_bytes", options_.max_memory_bytes}});
      return;
    }
    loaded_bytes_ -= victim->memory_.total();
    victim->loaded_.reset();  // Requests holding it keep their snapshot.
    ++evictions_;
    ++released_;
    log_.Info("scene evicted", {{"scene", victim->name()},
                                {"memory_bytes", loaded_bytes_},
                                {"budget_bytes", options_.max_memory_bytes}});
  }
}

SceneStore::PutResult SceneStore::Put(const std::string& name, std::istream& tar) {
  TarStats stats;
  const fs::path staging = Extract(tar, &stats);
  try {
    PutResult r = Commit(name, staging);
    r.tar = stats;
    return r;
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);
    throw;
  }
}

fs::path SceneStore::Extract(std::istream& tar, TarStats* stats) {
  const fs::path staging = NewTempPath("put");
  fs::create_directories(staging);
  try {
    *stats = ExtractTar(tar, staging, options_.tar);
    return staging;
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);
    throw;
  }
}

void SceneStore::ReplaceLocked(const std::string& name, SceneSnapshot v, SceneSnapshot* old) {
  auto it = scenes_.find(name);
  if (it != scenes_.end()) {
    *old = it->second;
    (*old)->obsolete_ = true;
    if ((*old)->loaded_) {
      loaded_bytes_ -= (*old)->memory_.total();
      (*old)->loaded_.reset();
      ++released_;
    }
    if (v) {
      it->second = std::move(v);
    } else {
      scenes_.erase(it);
    }
  } else if (v) {
    scenes_[name] = std::move(v);
  }
}

SceneStore::PutResult SceneStore::Commit(const std::string& name, const fs::path& staging) {
  if (!IsValidSceneName(name)) throw InputError("invalid scene name \"" + name + "\"", "name");
  const fs::path final_dir = versions_dir_ / (name + "." + UniqueName());
  Prepared p = LoadDir(staging, final_dir);  // Validates completely before anything is published.

  SceneSnapshot old;  // Destroyed after the locks below: may remove a directory.
  PutResult result;
  std::lock_guard<std::recursive_mutex> commit(commit_mutex_);
  // Our hold on the new version exists before its directory does, so that no replica's sweep
  // takes it for garbage between the rename and the link.
  // Another replica's sweep may take the new .ref for a leftover between its creation and the
  // flock (no directory yet) and unlink it: then the lock is on a file nobody else can find, and
  // the version would be invisible to them. Create it again until the lock is on the file there.
  FdLock ref;
  for (int attempt = 0; ref.fd < 0 || !StillAt(ref.fd, RefPath(final_dir)); ++attempt) {
    if (ref.fd >= 0) ::close(ref.fd);
    ref.fd = -1;
    if (attempt == 10)
      throw std::runtime_error("cannot create " + RefPath(final_dir).string() +
                               ": another process keeps removing it");
    ref.fd = ::open(RefPath(final_dir).c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (ref.fd < 0 || ::flock(ref.fd, LOCK_SH) != 0)
      throw std::runtime_error("cannot create " + RefPath(final_dir).string() + ": " + Errno());
  }
  FdLock scene_lock{LockFile(locks_dir_ / (name + ".lock"), LOCK_EX)};
  if (::rename(staging.c_str(), final_dir.c_str()) != 0) {
    const std::string err = Errno();
    ::unlink(RefPath(final_dir).c_str());
    throw std::runtime_error("cannot rename " + staging.string() + " to " + final_dir.string() +
                             ": " + err);
  }
  SyncDirectory(versions_dir_);
  SyncDirectory(staging.parent_path());
  std::string previous;
  try {
    previous = LinkedVersion(name);
  } catch (const std::exception&) {
    // Not a link (placed by hand): replaced like any version.
  }
  const fs::path link_tmp = NewTempPath("link");
  const std::string target = "../versions/" + final_dir.filename().string();
  if (::symlink(target.c_str(), link_tmp.c_str()) != 0 ||
      ::rename(link_tmp.c_str(), (scenes_dir_ / name).c_str()) != 0) {
    const std::string err = Errno();
    ::unlink(link_tmp.c_str());
    std::error_code ec;
    fs::remove_all(final_dir, ec);
    ::unlink(RefPath(final_dir).c_str());
    throw std::runtime_error("cannot publish scene " + name + ": " + err);
  }
  SyncDirectory(scenes_dir_);
  BumpGeneration();
  ::close(scene_lock.fd);
  scene_lock.fd = -1;

  auto v = std::make_shared<SceneVersion>(name, final_dir, std::move(p.meta), ref.fd);
  ref.fd = -1;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // Created, unless it replaces a version that loads (a broken one was never served).
    auto b = broken_.find(name);
    result.created = previous.empty() || (b != broken_.end() && b->second == previous);
    if (b != broken_.end()) broken_.erase(b);
    ReplaceLocked(name, v, &old);
    SetLoadedLocked(*v, std::move(p.loaded));
    EvictLocked(v.get());
  }
  // The version this replaced, when this replica never held it (another replica published it
  // and no sync ran since): nobody else may hold it either.
  if (!previous.empty() && (!old || old->dir().filename() != previous))
    TryCollectVersion(versions_dir_ / previous);
  result.version = v;
  return result;
}

bool SceneStore::Remove(const std::string& name) {
  if (!IsValidSceneName(name)) return false;
  SceneSnapshot old;
  std::lock_guard<std::recursive_mutex> commit(commit_mutex_);
  std::string previous;
  {
    FdLock scene_lock{LockFile(locks_dir_ / (name + ".lock"), LOCK_EX)};
    try {
      previous = LinkedVersion(name);
    } catch (const std::exception&) {
      previous = "?";  // Not a link: removed all the same.
    }
    if (!previous.empty()) {
      const fs::path link = scenes_dir_ / name;
      if (::unlink(link.c_str()) != 0 && errno != ENOENT)
        throw std::runtime_error("cannot remove " + link.string() + ": " + Errno());
      SyncDirectory(scenes_dir_);
      BumpGeneration();
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ReplaceLocked(name, nullptr, &old);
    broken_.erase(name);
  }
  if (!previous.empty() && previous != "?" && (!old || old->dir().filename() != previous))
    TryCollectVersion(versions_dir_ / previous);
  return !previous.empty();
}

void SceneStore::BumpGeneration() {
  // A unique token, not a counter: writers need no common lock, and readers only compare.
  const std::string token = options_.replica + " " + UniqueName() + "\n";
  WriteFileAtomic(options_.data_dir / "generation", token);
  std::lock_guard<std::mutex> g(generation_mutex_);
  generation_seen_.clear();  // Our own change: the next sync re-reads once (harmless).
}

std::string SceneStore::ReadGeneration() const {
  // open + read (not stat): an NFS client revalidates its cache on open (close-to-open
  // consistency), while attributes may be cached for up to a minute.
  std::string text;
  try {
    text = ReadFile(options_.data_dir / "generation");
  } catch (const std::exception&) {
    text = "";  // Nothing published yet.
  }
  return text.empty() ? "none" : text;
}

void SceneStore::SyncNameLocked(const std::string& name) {
  std::string id;
  try {
    id = LinkedVersion(name);
  } catch (const std::exception& e) {
    log_.Error("scene skipped", {{"scene", name}, {"error", e.what()}});
    id.clear();
  }
  SceneSnapshot current;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = scenes_.find(name);
    if (it != scenes_.end()) current = it->second;
    // A version that did not load is not tried again (every request for its name would); a new
    // version, or none, forgets it.
    auto b = broken_.find(name);
    if (b != broken_.end()) {
      if (!id.empty() && b->second == id) return;
      broken_.erase(b);
    }
  }
  if (current && current->dir().filename() == id) return;
  SceneSnapshot v;
  if (!id.empty()) {
    try {
      v = OpenVersion(name, id);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++load_failures_;
      broken_[name] = id;
      log_.Error("scene skipped: it does not load", {{"scene", name}, {"error", e.what()}});
    }
    if (!v && !current) return;  // Superseded again meanwhile: the next sync sees the newer one.
  }
  SceneSnapshot old;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ReplaceLocked(name, v, &old);
  }
  log_.Info(v ? (old ? "scene replaced by another replica" : "scene added by another replica")
              : "scene removed by another replica",
            {{"scene", name}, {"version", v ? v->version_id() : std::string()}});
}

bool SceneStore::SyncNow() {
  const std::string now = ReadGeneration();
  {
    std::lock_guard<std::mutex> g(generation_mutex_);
    if (now == generation_seen_) return false;
    generation_seen_ = now;
  }
  std::lock_guard<std::recursive_mutex> commit(commit_mutex_);
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(scenes_dir_))
    if (IsValidSceneName(e.path().filename().string())) names.insert(e.path().filename().string());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [name, v] : scenes_)
      names.insert(name);
    ++syncs_;
  }
  for (const std::string& name : names)
    SyncNameLocked(name);
  Sweep();  // Versions a dead replica left behind.
  return true;
}

void SceneStore::StartSync() {
  if (sync_thread_.joinable()) return;
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::runtime_error("eventfd: " + Errno());
  sync_thread_ = std::thread([this] { SyncLoop(); });
}

void SceneStore::SyncLoop() {
  // inotify on the data directory: `generation` is renamed into it after every change. NFS
  // delivers no events for other hosts' writes, hence the poll as well.
  int in = ::inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
  if (in >= 0 && ::inotify_add_watch(in, options_.data_dir.c_str(), IN_MOVED_TO) < 0) {
    ::close(in);
    in = -1;  // Not polled below (a closed descriptor's number may be reused by then).
  }
  if (in < 0) {
    log_.Warn("inotify unavailable on the data directory; polling only",
              {{"interval_s", options_.sync_interval_s}});
  }
  const int timeout_ms = std::max(10, int(options_.sync_interval_s * 1000));
  std::uint64_t trimmed_at = 0;
  int trims_left = 0;
  for (;;) {
    pollfd fds[2] = {{wake_fd_, POLLIN, 0}, {in, POLLIN, 0}};
    const int n = ::poll(fds, in >= 0 ? 2 : 1, timeout_ms);
    if (n > 0 && (fds[0].revents & POLLIN)) break;
    if (n > 0 && in >= 0 && (fds[1].revents & POLLIN)) {
      alignas(inotify_event) char buf[4096];
      while (::read(in, buf, sizeof buf) > 0) {
      }
    }
    try {
      SyncNow();
    } catch (const std::exception& e) {
      log_.Error("store sync failed", {{"error", e.what()}});
    }
    // Scenes were evicted or dropped: hand the free pages inside glibc's heaps back to the kernel
    // (malloc_trim releases whole free pages anywhere in them, not only the top). Twice, a tick
    // apart: a request may still hold the scene at the first. Off the request path; about a
    // millisecond per hundred MB of heap.
    const std::uint64_t released = released_.load();
    if (released != trimmed_at) {
      trimmed_at = released;
      trims_left = 2;
    }
    if (trims_left > 0) {
      --trims_left;
      ::malloc_trim(0);
    }
  }
  if (in >= 0) ::close(in);
}

StoreStats SceneStore::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  StoreStats s;
  s.scenes = scenes_.size();
  for (const auto& [name, v] : scenes_)
    if (v->loaded_) ++s.loaded;
  s.memory_bytes = loaded_bytes_;
  s.budget_bytes = options_.max_memory_bytes;
  s.loads = loads_;
  s.evictions = evictions_;
  s.load_failures = load_failures_;
  s.syncs = syncs_;
  return s;
}

}  // namespace sv::server
