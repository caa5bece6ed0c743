// sonodem-server: the job service. Listens on loopback by default.
//
//   sonodem-server --listen 127.0.0.1:50051 --data-dir ./sonodem-data --workers 2
//
// SIGTERM or SIGINT drains: new submits get UNAVAILABLE, running jobs get
// --drain-timeout-s to finish, then are stopped and put back in the queue
// for the next start.
//
// Exposed beyond loopback it needs TLS (--tls-cert/--tls-key, optionally
// --tls-client-ca for client certificates) and bearer tokens
// (--auth-tokens); it refuses to start without them unless told
// --insecure-no-auth / --insecure-no-tls (README: "Running the server exposed").
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <limits>
#include <string_view>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "io/job_process.hpp"
#include "service/error_hygiene.hpp"
#include "service/job_manager.hpp"
#include "service/simulation_service.hpp"
#include "service/token_table.hpp"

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
  double max_job_memory_gib = 0;  // 0: the default below
  double max_job_hours = 72.0;
  double max_job_output_gib = 0;  // 0: half the data directory's free disk at start
  std::string port_file;
  // Access.
  std::string auth_tokens;
  std::string tls_cert, tls_key, tls_client_ca;
  bool insecure_no_auth = false;
  bool insecure_no_tls = false;
  bool reflection = false;
  int max_queued_per_user = 0;
  int max_running_per_user = 0;
  // gRPC resource limits.
  int max_concurrent_streams = 100;
  int max_message_mib = 64;
  double keepalive_time_s = 60;
  double keepalive_timeout_s = 20;
  double max_connection_idle_s = 600;
};

// Linking gRPC's reflection library registers its plugin for every server
// builder (a static initializer), so switching reflection off means taking
// the plugin out of the builder again: this option does that.
class WithoutReflection final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    plugins->erase(std::remove_if(plugins->begin(), plugins->end(),
                                  [](const auto& p) {
                                    return dynamic_cast<grpc::reflection::ProtoServerReflectionPlugin*>(p.get()) !=
                                           nullptr;
                                  }),
                   plugins->end());
  }
};

// Whether the listen address reaches only this machine.
bool is_loopback(const std::string& listen) {
  std::string host = listen.substr(0, listen.rfind(':'));
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::string read_pem(const std::string& option, const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{} {}: cannot read the file", option, path));
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().find("-----BEGIN ") == std::string::npos) {
    throw std::runtime_error(fmt::format("{} {}: not a PEM file (no -----BEGIN line)", option, path));
  }
  return text.str();
}

std::shared_ptr<grpc::ServerCredentials> server_credentials(const ServerOptions& opt) {
  if (opt.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions ssl(opt.tls_client_ca.empty()
                                            ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                            : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  ssl.pem_key_cert_pairs.push_back({read_pem("--tls-key", opt.tls_key), read_pem("--tls-cert", opt.tls_cert)});
  if (!opt.tls_client_ca.empty()) ssl.pem_root_certs = read_pem("--tls-client-ca", opt.tls_client_ca);
  return grpc::SslServerCredentials(ssl);
}

// Refuses an exposed server without TLS or tokens unless the operator
// said so; returns the warnings to print.
std::vector<std::string> check_exposure(const ServerOptions& opt) {
  std::vector<std::string> warnings;
  if (is_loopback(opt.listen)) return warnings;
  if (opt.auth_tokens.empty()) {
    if (!opt.insecure_no_auth) {
      throw std::runtime_error(fmt::format(
          "--listen {} is not a loopback address and there is no --auth-tokens: anyone reaching the port "
          "could read and cancel every job; give --auth-tokens FILE, or --insecure-no-auth to accept that",
          opt.listen));
    }
    warnings.push_back(fmt::format("WARNING: listening on {} without authentication (--insecure-no-auth)", opt.listen));
  }
  if (opt.tls_cert.empty()) {
    if (!opt.insecure_no_tls) {
      throw std::runtime_error(fmt::format(
          "--listen {} is not a loopback address and there is no --tls-cert: tokens and results would "
          "cross the network in clear; give --tls-cert/--tls-key, or --insecure-no-tls to accept that",
          opt.listen));
    }
    warnings.push_back(fmt::format("WARNING: listening on {} without TLS (--insecure-no-tls)", opt.listen));
  }
  return warnings;
}

// A job may use its share of the machine's memory, less a part kept for the
// server and the system: 80% of physical memory over the workers.
double default_job_memory_gib(int workers) {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 4.0;
  const double gib = static_cast<double>(pages) * static_cast<double>(page) / 1073741824.0;
  return 0.8 * gib / std::max(1, workers);
}

// The limits admission holds each job's cost estimate to (plan/job_limits.hpp):
// the same memory and hours the job's process runs under, and the result
// file's bytes, by default half the data directory's free disk (unknown free
// space: no cap, rather than one that refuses everything).
sonodem::JobLimits admission_job_limits(const ServerOptions& opt, double job_memory_gib) {
  constexpr double kGiB = 1073741824.0;
  constexpr double kNone = std::numeric_limits<double>::infinity();
  std::error_code ec;
  const auto space = std::filesystem::space(opt.data_dir, ec);
  const double free_disk = ec ? kNone : static_cast<double>(space.available);
  return {{job_memory_gib * kGiB, "--max-job-memory-gib"},
          {opt.max_job_hours > 0 ? opt.max_job_hours * 3600.0 : kNone, "--max-job-hours"},
          {opt.max_job_output_gib > 0 ? opt.max_job_output_gib * kGiB : 0.5 * free_disk, "--max-job-output-gib"}};
}

}  // namespace

int main(int argc, char** argv) {
  // A job's own process (service/child_process_executor.cpp starts this
  // executable again so): not an option users give.
  if (argc == 2 && std::string_view(argv[1]) == "__run-job") return sonodem::io::run_job_process();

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
  app.add_option("--max-job-memory-gib", opt.max_job_memory_gib,
                 "memory (address space) one job's process may use; past it the job FAILS, nothing else "
                 "does, and a job whose estimated memory is above it is refused at submit (0: 80% of physical "
                 "memory over --workers)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--max-job-hours", opt.max_job_hours,
                 "wall time one job may run; past it the job is stopped and FAILS, and a job predicted to run "
                 "longer is refused at submit (0: no limit)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--max-job-output-gib", opt.max_job_output_gib,
                 "bytes of one job's result file: a job estimated above it is refused at submit, one that "
                 "writes more is stopped and FAILS (0: half the data directory's free disk at start)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--port-file", opt.port_file, "write the bound port here once listening");
  app.add_option("--auth-tokens", opt.auth_tokens,
                 "users and their tokens' hashes, lines 'sha256:<hex> <user> [admin]': every call needs "
                 "'authorization: Bearer <token>', and sees only its user's jobs")
      ->check(CLI::ExistingFile);
  auto* cert = app.add_option("--tls-cert", opt.tls_cert, "serve TLS with this certificate chain (PEM)")
                   ->check(CLI::ExistingFile);
  auto* key = app.add_option("--tls-key", opt.tls_key, "the private key of --tls-cert (PEM)")->check(CLI::ExistingFile);
  cert->needs(key);
  key->needs(cert);
  app.add_option("--tls-client-ca", opt.tls_client_ca,
                 "require client certificates signed by this CA (PEM): mutual TLS")
      ->check(CLI::ExistingFile)
      ->needs(cert);
  app.add_flag("--insecure-no-auth", opt.insecure_no_auth,
               "allow a non-loopback --listen without --auth-tokens (anyone reaching the port sees every job)");
  app.add_flag("--insecure-no-tls", opt.insecure_no_tls,
               "allow a non-loopback --listen without TLS (tokens and results in clear)");
  app.add_flag("--reflection", opt.reflection,
               "serve gRPC reflection even with --auth-tokens (it is on without them, off with them)");
  app.add_option("--max-queued-per-user", opt.max_queued_per_user,
                 "queued jobs one user may have; more are refused (RESOURCE_EXHAUSTED); 0: no quota")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--max-running-per-user", opt.max_running_per_user,
                 "jobs of one user running at once; the user's others wait while other users' run; 0: no quota")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  app.add_option("--max-concurrent-streams", opt.max_concurrent_streams, "concurrent calls per connection (HTTP/2)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--max-message-mib", opt.max_message_mib, "largest request or response message, MiB")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--keepalive-time-s", opt.keepalive_time_s,
                 "ping an idle connection after this long, to find dead peers")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  app.add_option("--keepalive-timeout-s", opt.keepalive_timeout_s, "close a connection whose ping is unanswered this long")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_option("--max-connection-idle-s", opt.max_connection_idle_s,
                 "close a connection with no call in progress after this long (watch streams are calls)")
      ->check(CLI::Range(1.0, 864000.0))
      ->capture_default_str();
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
  // A job's process that died leaves a closed pipe: writing to it must be an
  // error (EPIPE) for that job, not a signal that ends the server.
  std::signal(SIGPIPE, SIG_IGN);

  try {
    // Declared before the manager so it outlives it: the manager's workers
    // report health to it until the manager is destroyed.
    std::unique_ptr<grpc::Server> server;
    const std::vector<std::string> warnings = check_exposure(opt);
    std::optional<sonodem::service::TokenTable> tokens;
    if (!opt.auth_tokens.empty()) tokens = sonodem::service::TokenTable::load(opt.auth_tokens);
    // Absolute, so every path the server builds is, and error messages can
    // cut it out (error_hygiene.hpp).
    const std::filesystem::path data_dir = std::filesystem::absolute(opt.data_dir).lexically_normal();
    sonodem::service::set_private_data_dir(data_dir);

    sonodem::service::ManagerOptions mo;
    mo.data_dir = data_dir;
    mo.max_queued_per_user = opt.max_queued_per_user;
    mo.max_running_per_user = opt.max_running_per_user;
    mo.workers = opt.workers;
    mo.max_queued = opt.max_queue;
    mo.max_attempts = opt.max_attempts;
    mo.acoustic_cache_bytes = static_cast<std::uintmax_t>(opt.acoustic_cache_gib * 1073741824.0);
    mo.min_free_disk_bytes = static_cast<std::uintmax_t>(opt.min_free_disk_gib * 1073741824.0);
    // Each job runs in its own process: this executable, started again.
    mo.job_executable = std::filesystem::read_symlink("/proc/self/exe");
    const double job_memory_gib =
        opt.max_job_memory_gib > 0 ? opt.max_job_memory_gib : default_job_memory_gib(opt.workers);
    mo.job_memory_limit_bytes = static_cast<std::uint64_t>(job_memory_gib * 1073741824.0);
    mo.job_wall_limit_s = opt.max_job_hours * 3600.0;
    std::filesystem::create_directories(opt.data_dir);
    mo.job_limits = admission_job_limits(opt, job_memory_gib);
    mo.threads_per_job = opt.threads_per_job > 0
                             ? opt.threads_per_job
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / opt.workers);
    sonodem::service::JobManager manager(mo);
    sonodem::service::SimulationService service(manager, tokens ? &*tokens : nullptr);

    grpc::EnableDefaultHealthCheckService(true);
    // Reflection lists the API to anyone: off when access is controlled,
    // unless asked for.
    const bool reflection = !tokens || opt.reflection;
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    if (!reflection) builder.SetOption(std::make_unique<WithoutReflection>());
    int port = 0;
    builder.AddListeningPort(opt.listen, server_credentials(opt), &port);
    builder.RegisterService(&service);
    builder.SetMaxSendMessageSize(opt.max_message_mib << 20);
    builder.SetMaxReceiveMessageSize(opt.max_message_mib << 20);
    const auto ms = [](double s) { return static_cast<int>(s * 1000.0); };
    builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, opt.max_concurrent_streams);
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, ms(opt.keepalive_time_s));
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, ms(opt.keepalive_timeout_s));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, ms(opt.max_connection_idle_s));
    // A client pinging more often than every 10 s with no data is told to
    // go away (GOAWAY), so pings cannot be used to keep the server busy.
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
    for (const auto& w : warnings) fmt::print(stderr, "sonodem-server: {}\n", w);
    server = builder.BuildAndStart();
    if (!server || port == 0) {
      fmt::print(stderr, "sonodem-server: cannot listen on {}\n", opt.listen);
      return 1;
    }
    server->GetHealthCheckService()->SetServingStatus(false);  // until the manager says
    manager.start();
    fmt::print(stderr, "sonodem-server: per-job limits: {:.3g} GiB memory, {:.3g} h, {:.3g} GiB output\n",
               mo.job_limits.memory_bytes.value / 1073741824.0, mo.job_limits.wall_s.value / 3600.0,
               mo.job_limits.output_bytes.value / 1073741824.0);
    // Health follows the store and the disk (service/store_health.hpp):
    // NOT_SERVING, with the reason in the log, while jobs cannot be taken.
    // Set after start() so a store that fails its check is never reported
    // SERVING, not even for a moment.
    manager.set_health_listener([&server](bool serving, const std::string& reason) {
      server->GetHealthCheckService()->SetServingStatus(serving);
      if (!serving) fmt::print(stderr, "sonodem-server: health NOT_SERVING: {}\n", reason);
    });
    fmt::print("sonodem-server: listening on port {} (data dir {}, {} workers, {}, {})\n", port, opt.data_dir,
               opt.workers, opt.tls_cert.empty() ? "no TLS" : opt.tls_client_ca.empty() ? "TLS" : "mutual TLS",
               tokens ? fmt::format("{} users with tokens", tokens->size()) : std::string("no authentication"));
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
