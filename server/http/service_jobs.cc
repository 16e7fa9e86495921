// GET /v1/jobs/{id}: a background job's state, stage, progress and result or error
// (server/http/jobs.h).
#include "core/util/error.h"
#include "server/http/jobs.h"
#include "server/http/service.h"

namespace sv::server {

Response Service::GetJob(const std::string& id) const {
  if (!IsValidJobId(id))
    throw ApiError(400, "invalid_job_id",
                   "job id \"" + id.substr(0, 60) +
                       "\" is not one this server makes (\"j\" and 16 to 40 of 0-9 a-f -, as in "
                       "the Location header of the 202 that started it)",
                   "id");
  const std::optional<Job> job = imports_ ? imports_->jobs().Get(id) : std::nullopt;
  if (!job)
    throw ApiError(404, "job_not_found",
                   "no job \"" + id + "\" (jobs are kept until " +
                       std::to_string(kMaxFinishedJobs) + " newer ones have finished)",
                   "id");
  Response r = JsonResponse(200, job->ToJson());
  r.scene = job->scene;
  return r;
}

}  // namespace sv::server
