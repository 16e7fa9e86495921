#include "server/http/scene_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <random>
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

std::string UniqueId() {
  static std::atomic<std::uint64_t> counter{0};
  thread_local std::mt19937_64 rng{std::random_device{}()};
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  std::ostringstream s;
  s << std::hex << ns << "-" << (rng() & 0xffffffffu) << "-" << counter.fetch_add(1);
  return s.str();
}

std::string Errno() {
  return std::strerror(errno);
}

}  // namespace

bool IsValidSceneName(const std::string& name) {
  if (name.empty() || name.size() > 64 || !IsAsciiAlnum(name[0])) return false;
  for (char c : name)
    if (!IsAsciiAlnum(c) && c != '.' && c != '_' && c != '-') return false;
  return true;
}

SceneVersion::SceneVersion(std::string name, fs::path dir, Scene meta)
    : name_(std::move(name)), dir_(std::move(dir)), meta_(std::move(meta)) {}

SceneVersion::~SceneVersion() {
  // The last request using a superseded version is done: its directory is garbage now (and
  // start-up would remove it anyway, since no link points to it).
  if (obsolete_.load()) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
}

SceneStore::SceneStore(SceneStoreOptions options, PrepareFn prepare, Logger& log)
    : options_(std::move(options)), prepare_(std::move(prepare)), log_(log) {
  scenes_dir_ = options_.data_dir / "scenes";
  versions_dir_ = options_.data_dir / "versions";
  tmp_dir_ = options_.data_dir / "tmp";
}

SceneStore::~SceneStore() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    scenes_.clear();
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

fs::path SceneStore::NewTempPath(const std::string& prefix) const {
  return tmp_dir_ / (prefix + "-" + UniqueId());
}

void SceneStore::Open() {
  const fs::path& data = options_.data_dir;
  fs::create_directories(data);
  const fs::path lock_path = data / ".lock";
  lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw std::runtime_error("cannot open " + lock_path.string() + ": " + Errno());
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0)
    throw std::runtime_error("data directory " + data.string() +
                             " is in use by another sparseview server (" + lock_path.string() +
                             " is locked)");
  first_start_ = !fs::exists(data / "store.json");
  for (const fs::path& d : {scenes_dir_, versions_dir_, tmp_dir_})
    fs::create_directories(d);

  // Leftovers of uploads interrupted by a crash.
  for (const auto& e : fs::directory_iterator(tmp_dir_)) {
    std::error_code ec;
    fs::remove_all(e.path(), ec);
  }
  // Versions no link points to: superseded, or renamed into place just before a crash.
  std::set<std::string> referenced;
  for (const auto& e : fs::directory_iterator(scenes_dir_)) {
    std::error_code ec;
    if (e.is_symlink(ec)) referenced.insert(fs::read_symlink(e.path(), ec).filename().string());
  }
  for (const auto& e : fs::directory_iterator(versions_dir_)) {
    if (referenced.count(e.path().filename().string())) continue;
    std::error_code ec;
    fs::remove_all(e.path(), ec);
    log_.Info("removed unreferenced scene version", {{"path", e.path().string()}});
  }
  SyncDirectory(tmp_dir_);
  SyncDirectory(versions_dir_);
}

void SceneStore::LoadAll() {
  const fs::path& data = options_.data_dir;
  if (first_start_) {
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
  LoadAllAtStart();
  opened_ = true;
}

void SceneStore::LoadAllAtStart() {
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
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(entry, ec))) {
      log_.Error("scene skipped: not a link into versions/ (the store publishes scenes as links)",
                 {{"scene", name}, {"path", entry.string()}});
      continue;
    }
    const fs::path target = fs::read_symlink(entry, ec);
    const fs::path dir = versions_dir_ / target.filename();
    if (ec || target.parent_path() != fs::path("../versions") || !fs::is_directory(dir, ec)) {
      log_.Error("scene skipped: its link does not point to a version directory",
                 {{"scene", name}, {"target", target.string()}});
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      Prepared p = LoadDir(dir, dir);
      auto v = std::make_shared<SceneVersion>(name, dir, std::move(p.meta));
      std::lock_guard<std::mutex> lock(mutex_);
      scenes_[name] = v;
      ++loads_;
      SetLoadedLocked(*v, std::move(p.loaded));
      EvictLocked(v.get());
      log_.Info(
          "scene loaded",
          {{"scene", name},
           {"views", v->meta().views.size()},
           {"memory_bytes", v->memory_.total()},
           {"ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                      .count()}});
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++load_failures_;
      log_.Error("scene skipped: it does not load", {{"scene", name}, {"error", e.what()}});
    }
  }
}

SceneStore::Prepared SceneStore::LoadDir(const fs::path& dir, const fs::path& final_dir) const {
  Scene scene = LoadScene(dir, options_.load);
  scene.dir = final_dir;
  Prepared p;
  p.meta = scene;
  for (auto& v : p.meta.views)
    v.pixels.release();  // The metadata copy shares nothing heavy.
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

SceneSnapshot SceneStore::Find(const std::string& name) const {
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

SceneStore::PutResult SceneStore::Commit(const std::string& name, const fs::path& staging) {
  if (!IsValidSceneName(name)) throw InputError("invalid scene name \"" + name + "\"", "name");
  const fs::path final_dir = versions_dir_ / (name + "." + UniqueId());
  Prepared p = LoadDir(staging, final_dir);  // Validates completely before anything is published.

  SceneSnapshot old;  // Destroyed after the locks below: may remove a directory.
  PutResult result;
  std::lock_guard<std::mutex> commit(commit_mutex_);
  if (::rename(staging.c_str(), final_dir.c_str()) != 0)
    throw std::runtime_error("cannot rename " + staging.string() + " to " + final_dir.string() +
                             ": " + Errno());
  SyncDirectory(versions_dir_);
  SyncDirectory(tmp_dir_);
  const fs::path link_tmp = NewTempPath("link");
  const std::string target = "../versions/" + final_dir.filename().string();
  if (::symlink(target.c_str(), link_tmp.c_str()) != 0 ||
      ::rename(link_tmp.c_str(), (scenes_dir_ / name).c_str()) != 0) {
    const std::string err = Errno();
    ::unlink(link_tmp.c_str());
    std::error_code ec;
    fs::remove_all(final_dir, ec);
    throw std::runtime_error("cannot publish scene " + name + ": " + err);
  }
  SyncDirectory(scenes_dir_);

  auto v = std::make_shared<SceneVersion>(name, final_dir, std::move(p.meta));
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scenes_.find(name);
  result.created = it == scenes_.end();
  if (!result.created) {
    old = it->second;
    old->obsolete_ = true;
    if (old->loaded_) {
      loaded_bytes_ -= old->memory_.total();
      old->loaded_.reset();
    }
  }
  scenes_[name] = v;
  SetLoadedLocked(*v, std::move(p.loaded));
  EvictLocked(v.get());
  result.version = v;
  return result;
}

bool SceneStore::Remove(const std::string& name) {
  SceneSnapshot old;
  std::lock_guard<std::mutex> commit(commit_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!scenes_.count(name)) return false;
  }
  const fs::path link = scenes_dir_ / name;
  if (::unlink(link.c_str()) != 0 && errno != ENOENT)
    throw std::runtime_error("cannot remove " + link.string() + ": " + Errno());
  SyncDirectory(scenes_dir_);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scenes_.find(name);
  old = it->second;
  scenes_.erase(it);
  old->obsolete_ = true;
  if (old->loaded_) {
    loaded_bytes_ -= old->memory_.total();
    old->loaded_.reset();
  }
  return true;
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
  return s;
}

}  // namespace sv::server
