#include "service/server_process.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"

namespace sonodem::test_support {
namespace {

std::filesystem::path fresh_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "sonodem-test-XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

}  // namespace

ServerProcess::ServerProcess(std::vector<std::string> extra_args)
    : data_dir_(fresh_dir()), extra_args_(std::move(extra_args)), owns_data_dir_(true) {
  start();
}

ServerProcess::ServerProcess(std::filesystem::path data_dir, std::vector<std::string> extra_args)
    : data_dir_(std::move(data_dir)), extra_args_(std::move(extra_args)) {
  start();
}

ServerProcess::ServerProcess(std::filesystem::path data_dir, std::vector<std::string> extra_args,
                             std::filesystem::path aux_dir)
    : data_dir_(std::move(data_dir)), extra_args_(std::move(extra_args)), aux_dir_(std::move(aux_dir)) {
  start();
}

ServerProcess::~ServerProcess() {
  if (running()) stop(SIGKILL);
  if (owns_data_dir_) {
    std::error_code ec;
    std::filesystem::remove_all(data_dir_, ec);
  }
}

void ServerProcess::start() {
  const auto& aux = aux_dir_.empty() ? data_dir_ : aux_dir_;
  const auto port_file = aux / "port";
  std::filesystem::remove(port_file);
  std::vector<std::string> args = {SONODEM_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir",
                                   data_dir_.string(), "--port-file", port_file.string()};
  args.insert(args.end(), extra_args_.begin(), extra_args_.end());
  pid_ = fork();
  if (pid_ == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // Keep test output readable: the server's log goes to a file.
    const auto log = (aux / "server.log").string();
    if (FILE* f = std::fopen(log.c_str(), "a")) {
      dup2(fileno(f), STDOUT_FILENO);
      dup2(fileno(f), STDERR_FILENO);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::ifstream in(port_file); in >> port_) break;
    if (!running()) throw std::runtime_error("sonodem-server exited at start");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (port_ == 0) throw std::runtime_error("sonodem-server did not report its port");
}

bool ServerProcess::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = -1;
    return false;
  }
  return true;
}

int ServerProcess::stop(int signal_number, std::chrono::seconds timeout) {
  if (pid_ <= 0) return -1;
  kill(pid_, signal_number);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (true) {
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) break;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      pid_ = -1;
      return -2;  // did not stop in time
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::shared_ptr<grpc::Channel> ServerProcess::channel() const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  return grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args);
}

std::unique_ptr<v1::SimulationService::Stub> ServerProcess::stub() const {
  return v1::SimulationService::NewStub(channel());
}

std::vector<pid_t> ServerProcess::child_pids() const {
  // Every process whose parent is the server, from /proc/<pid>/stat
  // ("pid (comm) state ppid ..."; comm may hold spaces, so read after ')').
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    char state = 0;
    pid_t parent = 0;
    if (rest >> state >> parent && parent == pid_) pids.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return pids;
}

v1::Scene single_bubble_scene(double end_time_s) {
  v1::Scene scene = io::parse_scene_json(io::find_example_scene("single-bubble")->json);
  scene.set_end_time_s(end_time_s);
  return scene;
}

v1::Scene long_running_scene(double end_time_s) {
  v1::Scene scene = single_bubble_scene(end_time_s);
  scene.set_name("long-running");
  scene.mutable_outputs()->set_sample_interval_s(1e-4);
  return scene;
}

std::unique_ptr<grpc::ClientContext> context_with_deadline(std::chrono::seconds s) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + s);
  return ctx;
}

v1::SubmitJobResponse submit_job(v1::SimulationService::Stub& stub, const v1::Scene& scene,
                                 const std::string& request_id, grpc::Status* status_out) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  request.set_request_id(request_id);
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub.SubmitJob(ctx.get(), request, &response);
  if (status_out) *status_out = status;
  else EXPECT_TRUE(status.ok()) << status.error_message();
  return response;
}

grpc::Status cancel_job(v1::SimulationService::Stub& stub, const std::string& id, v1::Job* job) {
  v1::CancelJobRequest request;
  request.set_job_id(id);
  v1::Job response;
  auto ctx = context_with_deadline();
  const auto status = stub.CancelJob(ctx.get(), request, &response);
  if (job) *job = response;
  return status;
}

v1::Job get_job(v1::SimulationService::Stub& stub, const std::string& id) {
  v1::GetJobRequest request;
  request.set_job_id(id);
  v1::Job job;
  auto ctx = context_with_deadline();
  const auto status = stub.GetJob(ctx.get(), request, &job);
  if (!status.ok()) throw std::runtime_error("GetJob " + id + ": " + status.error_message());
  return job;
}

v1::Job wait_for_state(v1::SimulationService::Stub& stub, const std::string& id, v1::JobState state,
                       std::chrono::milliseconds timeout) {
  return wait_for_job(stub, id, [&](const v1::Job& j) { return j.state() == state; }, timeout);
}

bool is_terminal(v1::JobState s) { return s == v1::SUCCEEDED || s == v1::FAILED || s == v1::CANCELLED; }

int run_command(const std::string& command, std::string* out) {
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  const int status = pclose(pipe);
  if (out) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace sonodem::test_support
