// Photo-import jobs (server/http/jobs.h) in a data directory that replicas share (scene_store.h):
// a replica's start fails only the jobs whose process is dead, never another live replica's;
// any replica answers for a job, from the file when another one runs it; a job whose process
// stopped is reported failed ("interrupted") everywhere.
#include "server/http/jobs.h"

#include <gtest/gtest.h>

#include <memory>

#include "core/util/fs.h"
#include "server/http/engine.h"
#include "server/http/log.h"
#include "tests/server/quiet_log.h"
#include "tests/testing/testing.h"

namespace sv::server {
namespace {

namespace fs = std::filesystem;
using ::sv::testing::TempDir;

struct Replica {
  Replica(const fs::path& data, const std::string& name)
      : engine(EngineOptions{}),
        store(
            [&] {
              SceneStoreOptions o;
              o.data_dir = data;
              o.demo_on_first_start = false;
              o.replica = name;
              return o;
            }(),
            [this](Scene s) { return engine.Prepare(std::move(s)); }, QuietLog()),
        jobs(data / "jobs", (store.Open(), store), QuietLog()) {
    jobs.Open();
  }
  Engine engine;
  SceneStore store;
  JobStore jobs;
};

TEST(Jobs, AnotherReplicaLeavesARunningJobAloneAndAnswersForIt) {
  TempDir data;
  auto a = std::make_unique<Replica>(data.path(), "a");
  const Job job = a->jobs.Create("import-photos", "s", 3);
  a->jobs.Update(job.id, [](Job& j) {
    j.state = "running";
    j.stage = "features";
    return true;
  });
  Replica b(data.path(), "b");  // Starts while a's import runs.
  std::optional<Job> seen = b.jobs.Get(job.id);
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->state, "running");
  EXPECT_EQ(seen->replica, "a");
  EXPECT_EQ(seen->ToJson().value("replica", ""), "a");
  EXPECT_FALSE(seen->ToJson().contains("owner"));  // Not in the API (proto/job.schema.json).
  EXPECT_EQ(a->jobs.Get(job.id)->state, "running");
  // A stage change on a is seen on b.
  a->jobs.Update(job.id, [](Job& j) {
    j.stage = "tracks";
    return true;
  });
  EXPECT_EQ(b.jobs.Get(job.id)->stage, "tracks");
  EXPECT_FALSE(b.jobs.Get("j0123456789abcdef0"));

  a.reset();  // a stops during the import.
  seen = b.jobs.Get(job.id);
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->state, "failed");
  EXPECT_EQ(seen->error.value("code", ""), "interrupted");
  Replica c(data.path(), "c");
  EXPECT_EQ(c.jobs.Get(job.id)->state, "failed");
}

TEST(Jobs, AStartFailsTheJobsOfAProcessThatDiedWithoutCleaningUp) {
  TempDir data;
  std::string id;
  {
    Replica a(data.path(), "a");
    id = a.jobs.Create("import-photos", "s", 2).id;
  }
  // The same job file as a process that was killed leaves it: queued, its owner's tmp/ lock
  // file still there but held by nobody.
  const fs::path file = data / "jobs" / (id + ".json");
  nlohmann::json j = nlohmann::json::parse(ReadFile(file));
  j["state"] = "queued";
  j["owner"] = "replica-1-dead";
  WriteFileAtomic(file, j.dump());
  WriteFileAtomic(data / "tmp" / "replica-1-dead.lock", "");
  Replica b(data.path(), "b");
  const std::optional<Job> seen = b.jobs.Get(id);
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->state, "failed");
  EXPECT_EQ(seen->error.value("code", ""), "interrupted");
  EXPECT_EQ(nlohmann::json::parse(ReadFile(file)).value("state", ""), "failed");  // Persisted.
}

}  // namespace
}  // namespace sv::server
