#include "io/job_process.hpp"

#include <unistd.h>

#include <csignal>
#include <limits>
#include <cstdio>
#include <new>
#include <string>

#include <fmt/format.h>

#include "io/acoustic_cache.hpp"
#include "io/job_execution.hpp"
#include "io/job_runner_protocol.hpp"
#include "io/scene_codec.hpp"

namespace sonodem::io {
namespace {

// The run's stop flag, for the signal handler (an atomic store is
// async-signal-safe; RunControl's flag is a lock-free std::atomic<bool>).
RunControl* g_control = nullptr;
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int) {
  if (g_control != nullptr) g_control->request_stop();
}

bool read_all(int fd, std::string& into) {
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) return true;
    into.append(buffer, static_cast<std::size_t>(n));
  }
}

std::string gib(std::uint64_t bytes) { return fmt::format("{:g} GiB", static_cast<double>(bytes) / 1073741824.0); }

bool report_outcome(const JobOutcome& outcome) {
  internal::RunnerMessage message;
  *message.mutable_outcome() = outcome_to_proto(outcome);
  return write_frame(kJobProcessMessageFd, message);
}

}  // namespace

int run_job_process() {
  // The server blocks SIGTERM and SIGINT in all its threads (it takes them
  // with sigwait), and a blocked mask survives fork and exec: unblock them
  // here, with the handler in place first.
  RunControl control;
  g_control = &control;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigprocmask(SIG_UNBLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a server gone away: writes fail, the run still ends

  std::string input;
  internal::RunnerJob job;
  if (!read_all(STDIN_FILENO, input) || !job.ParseFromString(input) || !job.has_scene() ||
      job.result_file().empty()) {
    return report_outcome(JobOutcome::failed("the job process could not read its job from the server")) ? 0 : 1;
  }
  control.threads = job.threads() > 0 ? job.threads() : 1;
  control.progress_interval_s = job.progress_interval_s() > 0 ? job.progress_interval_s() : 0.1;
  control.on_progress = [](const ProgressSample& sample) {
    internal::RunnerMessage message;
    *message.mutable_progress() = progress_to_proto(sample);
    write_frame(kJobProcessMessageFd, message);  // a closed pipe: the server will see the ending
  };

  JobOutcome outcome;
  try {
    const PreparedScene prepared = restore_prepared(job.scene());
    if (!prepared.violations.empty()) {
      outcome = JobOutcome::failed("the job's scene is not a runnable scene: " + describe(prepared.violations));
    } else {
      std::unique_ptr<AcousticCacheDirectory> cache;
      if (!job.acoustic_cache_dir().empty()) {
        cache = std::make_unique<AcousticCacheDirectory>(job.acoustic_cache_dir(), job.acoustic_cache_bytes());
      }
      const JobLimit output_limit{job.output_limit_bytes() > 0 ? job.output_limit_bytes()
                                                               : std::numeric_limits<double>::infinity(),
                                  "--max-job-output-gib"};
      outcome = execute_job(prepared, job.result_file(), control, cache.get(), output_limit);
    }
  } catch (const std::bad_alloc&) {
    outcome = JobOutcome::failed("out of memory");
  } catch (const std::exception& e) {
    outcome = JobOutcome::failed(e.what());
  }
  // Out of memory reads as std::bad_alloc wherever it struck (the solver,
  // the result writer); under a limit, say which limit.
  if (outcome.ending == JobOutcome::Ending::kError && job.memory_limit_bytes() > 0 &&
      (outcome.error == "out of memory" || outcome.error.find("bad_alloc") != std::string::npos)) {
    outcome.error = fmt::format("exceeded its memory limit of {} (--max-job-memory-gib) and was stopped",
                                gib(job.memory_limit_bytes()));
    outcome.over_limit = true;
  }
  return report_outcome(outcome) ? 0 : 1;
}

}  // namespace sonodem::io
