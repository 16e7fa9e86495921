// Background jobs of the service (issue 15): `PUT /v1/scenes/{name}` with a tar of plain photos
// (no scene.json) answers 202 Accepted with `Location: /v1/jobs/{id}` and imports the photos
// (core/photos) on the import queue; `GET /v1/jobs/{id}` gives the state, the stage, the progress
// fraction and, when done, the result (the scene and the import report) or the error. The scene is
// published through the store's atomic commit when the import has succeeded, so it is listed
// complete or not at all.
//
// Persistence: each job is a JSON file <data>/jobs/<id>.json, rewritten atomically at every state
// or stage change, naming the process that runs it (SceneStore::process_id()). The photos wait
// in that process's tmp/ directory, which the next start of any replica removes once the process
// is dead; so a job still queued or running whose process is dead is failed ("the server stopped
// during the import"), never resumed and never half published, while another live replica's jobs
// are left alone. Replicas share the data directory (scene_store.h): GET /v1/jobs/{id} on any of
// them answers, from memory for its own jobs (with the progress fraction) and from the file for
// another replica's (state and stage as last written). At most kMaxFinishedJobs finished jobs are
// kept (oldest removed first).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "server/http/scene_store.h"
#include "server/http/work_queue.h"

namespace sv::server {

class Logger;

inline constexpr std::size_t kMaxFinishedJobs = 256;

struct Job {
  std::string id;
  std::string kind = "import-photos";
  std::string scene;
  std::string state = "queued";  // queued | running | succeeded | failed
  std::string stage = "queued";  // queued, features, pairs, corners, tracks, edges, publish, done
  double progress = 0.0;         // 0..1
  std::string message;           // The last progress line.
  std::string created, updated;  // RFC 3339.
  int photos = 0;
  nlohmann::json result;  // Succeeded: {"scene", "url", "version", "report"}.
  nlohmann::json error;   // Failed: {"code", "message", "field"}.
  std::string replica;    // The replica (X-Sparseview-Replica) that runs it.
  std::string owner;      // Its process (SceneStore::process_id()); in the file, not the API.
  nlohmann::json ToJson() const;  // The API's form (proto/job.schema.json).
  nlohmann::json ToFile() const;  // ToJson and the owner.
  static Job FromJson(const nlohmann::json& j);
};

// Job ids: "j" and 16 to 40 of [0-9a-f-].
bool IsValidJobId(const std::string& id);

class JobStore {
 public:
  // `store` (opened) names this process and tells whether another replica's process runs.
  JobStore(std::filesystem::path dir, const SceneStore& store, Logger& log);
  // Creates the directory, loads the jobs, fails the unfinished ones whose process is dead,
  // prunes old ones.
  void Open();
  Job Create(const std::string& kind, const std::string& scene, int photos);
  // Applies `fn` to the job; persists it when `fn` returns true (state and stage changes; plain
  // progress stays in memory).
  void Update(const std::string& id, const std::function<bool(Job&)>& fn);
  // This process's job from memory, another replica's from its file; nullopt when neither.
  std::optional<Job> Get(const std::string& id);

 private:
  void WriteLocked(const Job& job) const;
  void PruneLocked();
  // Marks `job` failed when it is unfinished and its process is dead; true when it did.
  bool FailIfOrphanedLocked(Job& job);
  std::filesystem::path dir_;
  const SceneStore& store_;
  Logger& log_;
  mutable std::mutex mutex_;
  std::map<std::string, Job> jobs_;
};

// Runs photo imports: one job per upload of plain photos, on its own queue (an import takes
// seconds to minutes of CPU and must not hold up uploads of ready scenes).
class PhotoImportJobs {
 public:
  PhotoImportJobs(JobStore& jobs, SceneStore& store, WorkQueue& queue, Logger& log);
  // Does `dir` (an extracted upload) hold photos and no scene.json? When the photos are in one
  // sub-folder (tar -cf - photos/), `*photos_dir` is that folder.
  static bool IsPhotoUpload(const std::filesystem::path& dir, std::filesystem::path* photos_dir);
  // Queues the import of the photos in `photos_dir` (inside `staging`, which the job removes)
  // as scene `name`. Throws ApiError 503 when the import queue is full (and removes nothing:
  // the caller does).
  Job Start(const std::string& name, const std::filesystem::path& staging,
            const std::filesystem::path& photos_dir);
  JobStore& jobs() { return jobs_; }

 private:
  JobStore& jobs_;
  SceneStore& store_;
  WorkQueue& queue_;
  Logger& log_;
};

}  // namespace sv::server
