#include "service/child_process_executor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "io/job_process.hpp"
#include "io/job_runner_protocol.hpp"

extern char** environ;

namespace sonodem::service {
namespace {

using Clock = std::chrono::steady_clock;

std::string gib(std::uint64_t bytes) { return fmt::format("{:g} GiB", static_cast<double>(bytes) / 1073741824.0); }

// Closes on scope exit; -1 is "none".
struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  void reset() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

bool make_pipe(Fd& read_end, Fd& write_end) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return false;
  read_end.fd = fds[0];
  write_end.fd = fds[1];
  return true;
}

}  // namespace

ChildProcessExecutor::ChildProcessExecutor(std::filesystem::path executable, ChildProcessLimits limits,
                                           int threads_per_job, std::filesystem::path acoustic_cache_dir,
                                           std::uint64_t acoustic_cache_bytes)
    : executable_(std::move(executable)),
      limits_(limits),
      threads_per_job_(threads_per_job),
      acoustic_cache_dir_(std::move(acoustic_cache_dir)),
      acoustic_cache_bytes_(acoustic_cache_bytes) {}

io::JobOutcome ChildProcessExecutor::run(const JobLaunch& job, RunControl& control) {
  internal::RunnerJob request;
  request.set_job_id(job.job_id);
  *request.mutable_scene() = *job.scene;
  request.set_result_file(job.result_file.string());
  request.set_threads(threads_per_job_);
  request.set_progress_interval_s(control.progress_interval_s);
  if (!acoustic_cache_dir_.empty()) {
    request.set_acoustic_cache_dir(acoustic_cache_dir_.string());
    request.set_acoustic_cache_bytes(acoustic_cache_bytes_);
  }
  request.set_memory_limit_bytes(limits_.memory_bytes);
  if (std::isfinite(job.output_limit.value)) request.set_output_limit_bytes(job.output_limit.value);
  const std::string request_bytes = request.SerializeAsString();

  Fd job_read, job_write, message_read, message_write;
  if (!make_pipe(job_read, job_write) || !make_pipe(message_read, message_write)) {
    return io::JobOutcome::failed(fmt::format("could not start the job's process: pipe: {}", std::strerror(errno)));
  }

  // Everything the child needs is built before fork: between fork and exec
  // only async-signal-safe calls are allowed (the server has many threads).
  const std::string exe = executable_.string();
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "MALLOC_ARENA_MAX=", 17) != 0) env_strings.emplace_back(*e);
  }
  env_strings.emplace_back("MALLOC_ARENA_MAX=2");
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string arg0 = exe, arg1 = "__run-job";
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  rlimit memory{}, cpu{};
  memory.rlim_cur = memory.rlim_max =
      limits_.memory_bytes > 0 ? limits_.memory_bytes + kAddressSpaceAllowanceBytes : RLIM_INFINITY;
  // The soft limit sends SIGXCPU (reported); the hard limit a second later
  // kills a job that ignores it.
  const auto cpu_s = static_cast<rlim_t>(std::ceil(limits_.cpu_seconds));
  cpu.rlim_cur = limits_.cpu_seconds > 0 ? cpu_s : RLIM_INFINITY;
  cpu.rlim_max = limits_.cpu_seconds > 0 ? cpu_s + 1 : RLIM_INFINITY;
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) {
    return io::JobOutcome::failed(fmt::format("could not start the job's process: fork: {}", std::strerror(errno)));
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(126);  // the server died before the line above
    ::setrlimit(RLIMIT_AS, &memory);
    ::setrlimit(RLIMIT_CPU, &cpu);
    // dup2 leaves FD_CLOEXEC off on the copy, so exactly these survive exec.
    if (::dup2(job_read.fd, STDIN_FILENO) < 0 || ::dup2(message_write.fd, io::kJobProcessMessageFd) < 0) ::_exit(125);
    ::execve(exe.c_str(), argv, envp.data());
    ::_exit(127);
  }
  job_read.reset();
  message_write.reset();
  // The job is small (a scene) but may exceed the pipe's buffer: the child
  // reads it whole before anything else. A child that died at once gives
  // EPIPE here (SIGPIPE is ignored by the server), and its status below.
  io::write_all(job_write.fd, request_bytes);
  job_write.reset();

  io::FrameReader frames;
  std::optional<io::JobOutcome> reported;
  std::string protocol_error;
  bool stop_sent = false;
  Clock::time_point stop_time{};
  bool killed = false;
  char buffer[1 << 16];
  const Clock::time_point started = Clock::now();
  bool over_wall_time = false;
  while (true) {
    if (!stop_sent && limits_.wall_seconds > 0 &&
        Clock::now() - started > std::chrono::duration<double>(limits_.wall_seconds)) {
      over_wall_time = true;
      ::kill(pid, SIGTERM);
      stop_sent = true;
      stop_time = Clock::now();
    }
    if (control.stop_requested() && !stop_sent) {
      ::kill(pid, SIGTERM);
      stop_sent = true;
      stop_time = Clock::now();
    }
    if (stop_sent && !killed && Clock::now() - stop_time > kKillAfter) {
      ::kill(pid, SIGKILL);
      killed = true;
    }
    pollfd p{message_read.fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, 50);  // 50 ms: how soon a stop request reaches the job
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t n = ::read(message_read.fd, buffer, sizeof buffer);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) break;  // EOF: the job's process has closed the pipe (ended)
    frames.append(buffer, static_cast<std::size_t>(n));
    try {
      while (auto payload = frames.next()) {
        internal::RunnerMessage message;
        if (!message.ParseFromString(*payload)) throw std::runtime_error("the job process sent an unreadable message");
        if (message.has_progress()) {
          if (control.on_progress) control.on_progress(io::progress_from_proto(message.progress()));
        } else if (message.has_outcome()) {
          reported = io::outcome_from_proto(message.outcome());
        }
      }
    } catch (const std::exception& e) {
      protocol_error = e.what();
      ::kill(pid, SIGKILL);
      killed = true;
      break;
    }
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }

  if (!protocol_error.empty()) return io::JobOutcome::failed(protocol_error);
  if (over_wall_time && !control.stop_requested()) {
    io::JobOutcome failed = io::JobOutcome::failed(fmt::format(
        "exceeded its wall-time limit of {:g} h (--max-job-hours) and was stopped", limits_.wall_seconds / 3600.0),
        true);
    if (reported) failed.report = reported->report;  // what ran until the stop
    return failed;
  }
  if (reported && WIFEXITED(status) && WEXITSTATUS(status) == 0) return *reported;

  // The process ended without an outcome: say how.
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    if (stop_sent && (signal == SIGTERM || signal == SIGKILL)) {
      io::JobOutcome cancelled;
      cancelled.ending = io::JobOutcome::Ending::kCancelled;
      cancelled.report.cancelled = true;
      return cancelled;
    }
    if (signal == SIGXCPU) {
      return io::JobOutcome::failed(fmt::format(
          "exceeded its CPU-time limit of {:g} s (--max-job-hours times the job's threads) and was stopped",
          limits_.cpu_seconds),
          true);
    }
    if (signal == SIGKILL) {
      return io::JobOutcome::failed(
          "the job's process was killed (SIGKILL) while it ran; the kernel's out-of-memory killer does this "
          "when the machine runs out of memory");
    }
    std::string message = fmt::format("the job's process crashed ({})", ::strsignal(signal));
    if (limits_.memory_bytes > 0 && (signal == SIGABRT || signal == SIGSEGV || signal == SIGBUS)) {
      message += fmt::format("; it may have exceeded its memory limit of {} (--max-job-memory-gib)",
                             gib(limits_.memory_bytes));
    }
    return io::JobOutcome::failed(message);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    return io::JobOutcome::failed(fmt::format("could not start the job's process ({} not executable)",
                                              executable_.filename().string()));
  }
  return io::JobOutcome::failed(
      fmt::format("the job's process exited with status {} without reporting how the job ended",
                  WIFEXITED(status) ? WEXITSTATUS(status) : -1));
}

}  // namespace sonodem::service
