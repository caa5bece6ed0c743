// sonodem-server: the job service. Listens on loopback by default.
//
//   sonodem-server --listen 127.0.0.1:50051 --data-dir ./sonodem-data --workers 2
//
// SIGTERM or SIGINT drains: new submits get UNAVAILABLE, running jobs get
// --drain-timeout-s to finish, then are stopped and put back in the queue
// for the next start.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <csignal>
#include <fstream>
#include <thread>

#include "service/job_manager.hpp"
#include "service/simulation_service.hpp"

namespace {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "sonodem-data";
  int workers = 2;
  int threads_per_job = 0;  // 0: cores / workers
  int max_queue = 1000;
  int max_attempts = 3;
  double drain_timeout_s = 30.0;
  double acoustic_cache_gib = 4.0;
  double min_free_disk_gib = 1.0;
  std::string port_file;
};

}  // namespace

int main(int argc, char** argv) {
  ServerOptions opt;
  CLI::App app{"sonodem-server: runs SonoDEM simulation jobs submitted over gRPC"};
  app.add_option("--listen", opt.listen, "address:port to listen on (port 0 picks a free one)")
      ->capture_default_str();
  app.add_option("--data-dir", opt.data_dir, "where the job database and result files live")
      ->capture_default_str();
  app.add_option("--workers", opt.workers, "worker threads running jobs")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--threads-per-job", opt.threads_per_job,
                 "threads one job may use for independent particle systems (0: cores / workers)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  app.add_option("--max-queue", opt.max_queue, "queued jobs beyond this are refused (RESOURCE_EXHAUSTED)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--max-attempts", opt.max_attempts,
                 "starts of one job before a server crash loop marks it FAILED")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--drain-timeout-s", opt.drain_timeout_s,
                 "on SIGTERM, how long running jobs may go on before they are re-queued")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--acoustic-cache-gib", opt.acoustic_cache_gib,
                 "disk budget of the reused acoustic-stage records in DATA_DIR/acoustic-cache (0: no reuse)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--min-free-disk-gib", opt.min_free_disk_gib,
                 "free space the data dir must have for a job to start or a submit to be taken "
                 "(below it: RESOURCE_EXHAUSTED, health NOT_SERVING; 0: no check)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--port-file", opt.port_file, "write the bound port here once listening");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  // Signals are taken by one thread with sigwait; block them everywhere
  // else (threads inherit the mask, so block before any thread starts).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  try {
    // Declared before the manager so it outlives it: the manager's workers
    // report health to it until the manager is destroyed.
    std::unique_ptr<grpc::Server> server;
    sonodem::service::ManagerOptions mo;
    mo.data_dir = opt.data_dir;
    mo.workers = opt.workers;
    mo.max_queued = opt.max_queue;
    mo.max_attempts = opt.max_attempts;
    mo.acoustic_cache_bytes = static_cast<std::uintmax_t>(opt.acoustic_cache_gib * 1073741824.0);
    mo.min_free_disk_bytes = static_cast<std::uintmax_t>(opt.min_free_disk_gib * 1073741824.0);
    mo.threads_per_job = opt.threads_per_job > 0
                             ? opt.threads_per_job
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / opt.workers);
    sonodem::service::JobManager manager(mo);
    sonodem::service::SimulationService service(manager);

    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort(opt.listen, grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    builder.SetMaxSendMessageSize(64 << 20);
    builder.SetMaxReceiveMessageSize(64 << 20);
    server = builder.BuildAndStart();
    if (!server || port == 0) {
      fmt::print(stderr, "sonodem-server: cannot listen on {}\n", opt.listen);
      return 1;
    }
    server->GetHealthCheckService()->SetServingStatus(false);  // until the manager says
    manager.start();
    // Health follows the store and the disk (service/store_health.hpp):
    // NOT_SERVING, with the reason in the log, while jobs cannot be taken.
    // Set after start() so a store that fails its check is never reported
    // SERVING, not even for a moment.
    manager.set_health_listener([&server](bool serving, const std::string& reason) {
      server->GetHealthCheckService()->SetServingStatus(serving);
      if (!serving) fmt::print(stderr, "sonodem-server: health NOT_SERVING: {}\n", reason);
    });
    fmt::print("sonodem-server: listening on port {} (data dir {}, {} workers)\n", port, opt.data_dir,
               opt.workers);
    std::fflush(stdout);
    if (!opt.port_file.empty()) {
      // Written then renamed, so a reader never sees a half-written port.
      const std::string tmp = opt.port_file + ".tmp";
      std::ofstream(tmp) << port << "\n";
      std::rename(tmp.c_str(), opt.port_file.c_str());
    }

    int received = 0;
    sigwait(&signals, &received);
    fmt::print(stderr, "sonodem-server: {} received, draining\n", received == SIGTERM ? "SIGTERM" : "SIGINT");
    manager.set_health_listener([&server](bool, const std::string&) {
      server->GetHealthCheckService()->SetServingStatus(false);
    });
    manager.drain(std::chrono::milliseconds(static_cast<long>(opt.drain_timeout_s * 1000)));
    service.stop_streams();
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    fmt::print(stderr, "sonodem-server: stopped\n");
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "sonodem-server: {}\n", e.what());
    return 1;
  }
}
