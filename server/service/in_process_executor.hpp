// Runs a job on the calling thread, in the server's own process: no
// isolation (an out-of-memory or a crash takes the process down), so the
// server uses ChildProcessExecutor; this one serves a JobManager embedded
// where no job executable exists.
#pragma once

#include "io/acoustic_cache.hpp"
#include "service/job_executor.hpp"

namespace sonodem::service {

class InProcessExecutor final : public JobExecutor {
 public:
  explicit InProcessExecutor(io::AcousticCacheDirectory* acoustic_cache) : acoustic_cache_(acoustic_cache) {}
  io::JobOutcome run(const JobLaunch& job, RunControl& control) override;

 private:
  io::AcousticCacheDirectory* acoustic_cache_;  // null: no reuse
};

}  // namespace sonodem::service
