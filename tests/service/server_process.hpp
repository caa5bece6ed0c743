// A real sonodem-server in a child process on a loopback port, with a
// fresh data directory, for tests that go through the network like a user.
#pragma once

#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sonodem/v1/job_service.grpc.pb.h"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::test_support {

class ServerProcess {
 public:
  // A new data directory under the system temp dir; `extra_args` go to the
  // server's command line (e.g. {"--workers", "1"}).
  explicit ServerProcess(std::vector<std::string> extra_args = {});
  // Reuses an existing data directory (a restart).
  ServerProcess(std::filesystem::path data_dir, std::vector<std::string> extra_args);
  // As above, with the port file and the server's log in `aux_dir` instead
  // of the data dir (a data dir on a full disk cannot take them).
  ServerProcess(std::filesystem::path data_dir, std::vector<std::string> extra_args,
                std::filesystem::path aux_dir);
  ~ServerProcess();  // SIGKILL if still running; removes the data dir if it made it

  void start();
  // Sends a signal and waits for the exit; returns the exit status (or
  // 128 + signal).
  int stop(int signal_number, std::chrono::seconds timeout = std::chrono::seconds(30));
  bool running();
  pid_t pid() const { return pid_; }
  // The server's child processes now (a job's own process, one per running job).
  std::vector<pid_t> child_pids() const;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  const std::filesystem::path& data_dir() const { return data_dir_; }
  std::shared_ptr<grpc::Channel> channel() const;
  std::unique_ptr<v1::SimulationService::Stub> stub() const;
  void keep_data_dir() { owns_data_dir_ = false; }

 private:
  std::filesystem::path data_dir_;
  std::vector<std::string> extra_args_;
  std::filesystem::path aux_dir_;  // port file and log; the data dir when empty
  bool owns_data_dir_ = false;
  pid_t pid_ = -1;
  int port_ = 0;
};

// The example scene, shortened or lengthened for a test.
v1::Scene single_bubble_scene(double end_time_s = 5.65e-5);
// A job that runs for seconds (long simulated time, sparse samples).
v1::Scene long_running_scene(double end_time_s = 20.0);

std::unique_ptr<grpc::ClientContext> context_with_deadline(std::chrono::seconds s = std::chrono::seconds(30));

v1::Job get_job(v1::SimulationService::Stub& stub, const std::string& id);
// SubmitJob of `scene`. Without status_out, a refusal fails the test.
v1::SubmitJobResponse submit_job(v1::SimulationService::Stub& stub, const v1::Scene& scene,
                                 const std::string& request_id = "", grpc::Status* status_out = nullptr);
// CancelJob; the job as the reply has it in *job.
grpc::Status cancel_job(v1::SimulationService::Stub& stub, const std::string& id, v1::Job* job = nullptr);
// Polls GetJob until `predicate` holds or the timeout passes.
template <class Pred>
v1::Job wait_for_job(v1::SimulationService::Stub& stub, const std::string& id, Pred predicate,
                     std::chrono::milliseconds timeout = std::chrono::seconds(60));
v1::Job wait_for_state(v1::SimulationService::Stub& stub, const std::string& id, v1::JobState state,
                       std::chrono::milliseconds timeout = std::chrono::seconds(60));
bool is_terminal(v1::JobState s);

// Runs a command, capturing stdout; returns the exit code.
int run_command(const std::string& command, std::string* out = nullptr);

}  // namespace sonodem::test_support

#include "service/server_process_inl.hpp"
