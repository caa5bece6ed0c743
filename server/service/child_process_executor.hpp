// Runs each job in its own process: the server's executable started again
// as `<executable> __run-job` (io/job_process.hpp), fed the job on stdin,
// its progress and outcome read from a pipe on its fd 3.
//
// Limits, set with setrlimit between fork and exec, so the kernel enforces
// them whatever the job does:
// - memory: RLIMIT_AS (address space). An allocation over it fails, the job
//   reports "exceeded its memory limit of N GiB"; a process killed outright
//   (the kernel's OOM killer) is reported as such.
// - wall time: watched here; past it the job is stopped like a cancel and
//   FAILS "exceeded its wall-time limit" (its partial results kept).
// - CPU time: RLIMIT_CPU, the wall-time limit times the job's threads, a
//   backstop the kernel enforces (SIGXCPU, "exceeded its CPU-time limit").
// cgroups would bound resident memory rather than address space, but need a
// delegated cgroup tree this service cannot count on; RLIMIT_AS works for
// any unprivileged server. glibc's per-thread malloc arenas reserve address
// space without using it, so the job runs with MALLOC_ARENA_MAX=2 to keep
// the limit about memory actually used.
//
// Stop (cancel, drain): SIGTERM, which the job turns into its stop flag and
// ends cancelled within milliseconds with its partial results; a job that
// has not ended kKillAfter later is killed. The job also dies with its
// worker thread's process (PR_SET_PDEATHSIG), so no job outlives a killed
// server.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include "service/job_executor.hpp"

namespace sonodem::service {

struct ChildProcessLimits {
  std::uint64_t memory_bytes = 0;  // 0: none
  double wall_seconds = 0;         // 0: none; stopped (SIGTERM) and FAILED past it
  double cpu_seconds = 0;          // 0: none; the kernel's backstop behind wall_seconds
};

class ChildProcessExecutor final : public JobExecutor {
 public:
  static constexpr std::chrono::seconds kKillAfter{10};

  // acoustic_cache_dir empty: no acoustic-stage reuse.
  ChildProcessExecutor(std::filesystem::path executable, ChildProcessLimits limits, int threads_per_job,
                       std::filesystem::path acoustic_cache_dir, std::uint64_t acoustic_cache_bytes);
  io::JobOutcome run(const JobLaunch& job, RunControl& control) override;

 private:
  std::filesystem::path executable_;
  ChildProcessLimits limits_;
  int threads_per_job_;
  std::filesystem::path acoustic_cache_dir_;
  std::uint64_t acoustic_cache_bytes_;
};

}  // namespace sonodem::service
