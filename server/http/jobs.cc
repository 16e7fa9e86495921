#include "server/http/jobs.h"

#include <algorithm>
#include <chrono>
#include <sstream>

#include "core/photos/photo_import.h"
#include "core/photos/photo_io.h"
#include "core/scene/scene_dir_writer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "server/http/log.h"
#include "server/http/service.h"

namespace sv::server {
namespace fs = std::filesystem;
using nlohmann::json;

bool IsValidJobId(const std::string& id) {
  if (id.size() < 17 || id.size() > 41 || id[0] != 'j') return false;
  return std::all_of(id.begin() + 1, id.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || c == '-';
  });
}

json Job::ToJson() const {
  json j = {{"id", id},
            {"kind", kind},
            {"scene", scene},
            {"state", state},
            {"stage", stage},
            {"progress", progress},
            {"message", message},
            {"photos", photos},
            {"created", created},
            {"updated", updated},
            {"url", "/v1/jobs/" + id},
            {"replica", replica}};
  if (!result.is_null()) j["result"] = result;
  if (!error.is_null()) j["error"] = error;
  return j;
}

json Job::ToFile() const {
  json j = ToJson();
  j["owner"] = owner;
  return j;
}

Job Job::FromJson(const json& j) {
  Job job;
  job.id = j.at("id").get<std::string>();
  job.kind = j.value("kind", job.kind);
  job.scene = j.value("scene", "");
  job.state = j.value("state", "failed");
  job.stage = j.value("stage", "");
  job.progress = j.value("progress", 0.0);
  job.message = j.value("message", "");
  job.photos = j.value("photos", 0);
  job.created = j.value("created", "");
  job.updated = j.value("updated", "");
  if (j.contains("result")) job.result = j["result"];
  if (j.contains("error")) job.error = j["error"];
  job.replica = j.value("replica", "");
  job.owner = j.value("owner", "");
  return job;
}

JobStore::JobStore(fs::path dir, const SceneStore& store, Logger& log)
    : dir_(std::move(dir)), store_(store), log_(log) {}

bool JobStore::FailIfOrphanedLocked(Job& job) {
  if (job.state != "queued" && job.state != "running") return false;
  if (store_.ProcessAlive(job.owner)) return false;  // Ours, or another live replica's.
  // Its photos were in its process's tmp/ directory, which goes with the process; the scene was
  // never published.
  job.state = "failed";
  job.error = {{"code", "interrupted"},
               {"message", "the server stopped during the import (at stage \"" + job.stage +
                               "\"); the scene was not changed: upload the photos again"},
               {"field", ""}};
  job.updated = NowRfc3339();
  WriteLocked(job);
  log_.Warn("job marked failed: the server stopped during it",
            {{"job", job.id}, {"scene", job.scene}, {"replica", job.replica}});
  return true;
}

void JobStore::Open() {
  fs::create_directories(dir_);
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& e : fs::directory_iterator(dir_)) {
    const fs::path& p = e.path();
    if (p.extension() != ".json" || !IsValidJobId(p.stem().string())) {
      // A temporary of a write that never completed; one that may still be in flight on
      // another replica (seconds old at most) is left alone.
      std::error_code ec;
      const auto age = fs::file_time_type::clock::now() - fs::last_write_time(p, ec);
      if (!ec && p.filename().string().rfind(".", 0) == 0 && age > std::chrono::minutes(10))
        fs::remove(p, ec);
      continue;
    }
    try {
      Job job = Job::FromJson(json::parse(ReadFile(p)));
      if (job.id != p.stem().string()) throw std::runtime_error("id does not match the file name");
      FailIfOrphanedLocked(job);
      jobs_[job.id] = std::move(job);
    } catch (const std::exception& ex) {
      log_.Error("job file skipped: it does not parse",
                 {{"path", p.string()}, {"error", ex.what()}});
    }
  }
  PruneLocked();
}

void JobStore::WriteLocked(const Job& job) const {
  WriteFileAtomic(dir_ / (job.id + ".json"), job.ToFile().dump(1) + "\n");
}

void JobStore::PruneLocked() {
  std::vector<const Job*> finished;
  for (const auto& [id, j] : jobs_)
    if (j.state == "succeeded" || j.state == "failed") finished.push_back(&j);
  if (finished.size() <= kMaxFinishedJobs) return;
  std::sort(finished.begin(), finished.end(),
            [](const Job* a, const Job* b) { return a->updated < b->updated; });
  std::vector<std::string> drop;
  for (size_t k = 0; k + kMaxFinishedJobs < finished.size(); ++k)
    drop.push_back(finished[k]->id);
  for (const std::string& id : drop) {
    std::error_code ec;
    fs::remove(dir_ / (id + ".json"), ec);
    jobs_.erase(id);
  }
}

Job JobStore::Create(const std::string& kind, const std::string& scene, int photos) {
  Job job;
  job.id = "j" + UniqueName();
  job.kind = kind;
  job.scene = scene;
  job.photos = photos;
  job.replica = store_.options().replica;
  job.owner = store_.process_id();
  job.created = job.updated = NowRfc3339();
  job.message = std::to_string(photos) + " photos waiting for the import queue";
  std::lock_guard<std::mutex> lock(mutex_);
  WriteLocked(job);
  jobs_[job.id] = job;
  PruneLocked();
  return job;
}

void JobStore::Update(const std::string& id, const std::function<bool(Job&)>& fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return;
  const bool persist = fn(it->second);
  it->second.updated = NowRfc3339();
  if (persist) WriteLocked(it->second);
}

std::optional<Job> JobStore::Get(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it != jobs_.end() && it->second.owner == store_.process_id()) return it->second;
  // Another replica's job (the load balancer sent the poll elsewhere), or one this process knew
  // only as of its start: the file is the truth.
  Job job;
  try {
    job = Job::FromJson(json::parse(ReadFile(dir_ / (id + ".json"))));
    if (job.id != id) return std::nullopt;
  } catch (const std::exception&) {
    if (it == jobs_.end()) return std::nullopt;
    return it->second;  // Pruned meanwhile by another replica: as last seen.
  }
  FailIfOrphanedLocked(job);
  jobs_[id] = job;
  return job;
}

PhotoImportJobs::PhotoImportJobs(JobStore& jobs, SceneStore& store, WorkQueue& queue, Logger& log)
    : jobs_(jobs), store_(store), queue_(queue), log_(log) {}

bool PhotoImportJobs::IsPhotoUpload(const fs::path& dir, fs::path* photos_dir) {
  std::error_code ec;
  if (fs::exists(dir / "scene.json", ec)) return false;
  fs::path d = dir;
  // One folder and nothing else at the root: the photos are in it.
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir, ec))
    entries.push_back(e.path());
  if (entries.size() == 1 && fs::is_directory(entries[0], ec)) {
    if (fs::exists(entries[0] / "scene.json", ec)) return false;
    d = entries[0];
  }
  if (photos::ListPhotos(d).empty()) return false;
  *photos_dir = d;
  return true;
}

Job PhotoImportJobs::Start(const std::string& name, const fs::path& staging,
                           const fs::path& photos_dir) {
  const std::vector<fs::path> files = photos::ListPhotos(photos_dir);
  const int n = int(files.size());
  if (n < photos::kMinPhotos || n > photos::kMaxPhotos)
    throw ApiError(400, "invalid_input",
                   "the archive holds " + std::to_string(n) + " photo" + (n == 1 ? "" : "s") +
                       " and no scene.json; a scene from photos needs " +
                       std::to_string(photos::kMinPhotos) + " to " +
                       std::to_string(photos::kMaxPhotos) +
                       " (*.jpg, *.jpeg, *.png, *.pgm, *.ppm), or upload a scene directory with "
                       "its scene.json",
                   "body");
  const Job job = jobs_.Create("import-photos", name, n);
  const std::string id = job.id;
  const bool ok = queue_.TrySubmit([this, id, name, staging, files](WorkerState*) {
    const auto t0 = std::chrono::steady_clock::now();
    jobs_.Update(id, [](Job& j) {
      j.state = "running";
      j.stage = "features";
      j.message = "reading the photos";
      return true;
    });
    log_.Info("import job started", {{"job", id}, {"scene", name}, {"photos", files.size()}});
    try {
      photos::PhotoImportOptions options;
      options.name = name;
      options.max_image_pixels = store_.options().load.max_image_pixels;
      const auto progress = [&](const std::string& stage, double fraction, const std::string& msg) {
        jobs_.Update(id, [&](Job& j) {
          const bool changed = j.stage != stage;
          j.stage = stage == "done" ? "publish" : stage;
          j.progress = std::min(0.95, 0.95 * fraction);  // The rest is writing and publishing.
          j.message = msg;
          return changed;
        });
      };
      photos::ImportedPhotos imported = photos::ImportPhotos(files, options, progress);
      const fs::path scene_dir = store_.NewTempPath("import");
      SceneStore::PutResult put;
      try {
        WriteSceneDirAtomic(imported.scene, imported.images, scene_dir, {});
        put = store_.Commit(name, scene_dir);
      } catch (...) {
        std::error_code ec;
        fs::remove_all(scene_dir, ec);
        throw;
      }
      json result = {{"scene", name},
                     {"url", "/v1/scenes/" + name},
                     {"version", put.version->version_id()},
                     {"created", put.created},
                     {"report", photos::PhotoImportReportToJson(imported.report)}};
      jobs_.Update(id, [&](Job& j) {
        j.state = "succeeded";
        j.stage = "done";
        j.progress = 1.0;
        j.message = std::to_string(imported.report.tracks.tracks) + " scene points, " +
                    std::to_string(imported.report.edges.edges) + " edges";
        j.result = std::move(result);
        return true;
      });
      log_.Info(
          "import job succeeded",
          {{"job", id},
           {"scene", name},
           {"points", imported.report.tracks.tracks},
           {"ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                      .count()}});
    } catch (...) {
      const Response r = ErrorFromException(std::current_exception());
      json error = json::parse(r.body).value("error", json::object());
      error["status"] = r.status;
      jobs_.Update(id, [&](Job& j) {
        j.state = "failed";
        j.error = error;
        return true;
      });
      log_.Warn("import job failed", {{"job", id}, {"scene", name}, {"error", error}});
    }
    std::error_code ec;
    fs::remove_all(staging, ec);
  });
  if (!ok) {
    jobs_.Update(id, [](Job& j) {
      j.state = "failed";
      j.error = {{"code", "overloaded"},
                 {"message", "too many photo imports waiting; retry later"},
                 {"field", ""},
                 {"status", 503}};
      return true;
    });
    throw ApiError(503, "overloaded",
                   "too many photo imports in progress (" + std::to_string(queue_.capacity()) +
                       " waiting); retry later",
                   "", {{"Retry-After", std::to_string(kRetryAfterSeconds)}});
  }
  return *jobs_.Get(id);
}

}  // namespace sv::server
