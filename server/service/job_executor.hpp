// Where a claimed job runs. The job manager hands each job to its executor
// on a worker thread and waits there for the outcome; the executor turns
// the RunControl's stop flag into a stop of the job and the job's progress
// into calls of control.on_progress (on the worker thread).
//
// Two executors: ChildProcessExecutor (the server's: a process per job,
// under the job's memory and CPU-time limits) and InProcessExecutor (a
// thread, for a JobManager embedded without a job executable). A cluster
// executor (Slurm) is a third implementation of the same run(): it submits,
// polls and forwards the same way.
#pragma once

#include <filesystem>
#include <string>

#include "core/run_control.hpp"
#include "io/job_execution.hpp"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::service {

struct JobLaunch {
  std::string job_id;
  const v1::Scene* scene = nullptr;  // the stored canonical scene (validated at admission)
  std::filesystem::path result_file;
  // The result file's cap while the job writes (--max-job-output-gib);
  // infinite: none.
  JobLimit output_limit;
};

class JobExecutor {
 public:
  virtual ~JobExecutor() = default;
  // Runs the job to its end; never throws (every failure is an outcome).
  virtual io::JobOutcome run(const JobLaunch& job, RunControl& control) = 0;
};

}  // namespace sonodem::service
