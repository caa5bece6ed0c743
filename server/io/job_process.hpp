// The body of a job's own process (`sonodem-server __run-job`, started by
// service/child_process_executor.cpp): reads one RunnerJob from stdin, runs
// it through io::execute_job (the same path as `sonodem run`), writes its
// progress and then its outcome as framed RunnerMessages to fd 3, and
// exits. SIGTERM is the stop request (cancel or drain): the run ends
// cancelled with its partial results, like a cancelled thread did before.
//
// Why a process per job: an out-of-memory, a crash or a runaway loop in
// one job then ends that job (FAILED, with the reason) and never the
// server or the job beside it; the OS enforces the job's memory and
// CPU-time limits (setrlimit before exec) where a thread could not.
#pragma once

namespace sonodem::io {

// The file descriptor the outcome pipe is on in the job's process.
inline constexpr int kJobProcessMessageFd = 3;

// Returns the process's exit status: 0 when an outcome was written (any
// outcome, a failed job included), 1 when not even that was possible.
int run_job_process();

}  // namespace sonodem::io
