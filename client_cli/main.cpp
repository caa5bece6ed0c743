// sonodem: the command-line client. Runs scenes in this process (the
// embedded default: `sonodem run`) or talks to sonodem-server (--server ADDR
// or SONODEM_SERVER). See README "The CLI" for every command and the exit
// codes.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdlib>

#include "bench_command.hpp"
#include "bench_dem_command.hpp"
#include "cli_common.hpp"
#include "local_commands.hpp"
#include "plot_command.hpp"
#include "remote_commands.hpp"
#include "sweep_cli.hpp"

using namespace sonodem::cli;

int main(int argc, char** argv) {
  GlobalOptions g;
  if (const char* env = std::getenv("SONODEM_SERVER"); env && *env) g.server = env;
  if (const char* env = std::getenv("SONODEM_TOKEN"); env && *env) g.token = env;
  std::string output = "text";

  CLI::App app{"sonodem: ultrasonic melt processing simulations (SonoDEM)"};
  app.require_subcommand(1);
  app.fallthrough();  // global options (-o json, --server) may follow the subcommand
  app.add_option("--server", g.server, "sonodem-server address (env SONODEM_SERVER)")->capture_default_str();
  // The token is better given in SONODEM_TOKEN: a command line is visible to
  // every user of the machine (ps).
  app.add_option("--token", g.token, "bearer token for a server with --auth-tokens (env SONODEM_TOKEN)");
  app.add_option("--tls-ca", g.tls_ca, "PEM file of the CA of the server's certificate: connect with TLS");
  app.add_option("--tls-cert", g.tls_cert, "client certificate (PEM) for a server that asks for one (mTLS)");
  app.add_option("--tls-key", g.tls_key, "the client certificate's private key (PEM)");
  app.add_option("-o,--output", output, "output format on stdout")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();

  auto* scene = app.add_subcommand("scene", "example scenes");
  scene->require_subcommand(1);
  std::string example_name;
  auto* example = scene->add_subcommand("example", "print an example scene (JSON) to stdout");
  example->add_option("NAME", example_name, "example name (see `sonodem scene list`)")->required();
  auto* scene_list = scene->add_subcommand("list", "list the example scenes");

  std::string file, out_path;
  auto* validate = app.add_subcommand("validate", "check a scene file; print it with defaults filled in");
  validate->add_option("FILE", file, "scene file (JSON), - for stdin")->required();

  auto* run = app.add_subcommand("run", "run a scene in this process (no server) into an HDF5 file");
  run->add_option("FILE", file, "scene file (JSON), - for stdin")->required();
  run->add_option("--out", out_path, "result file")->required();
  int run_threads = 0;
  run->add_option("--threads", run_threads, "threads for independent particle systems (0: all cores)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  std::string run_acoustic_cache;
  run->add_option("--acoustic-cache", run_acoustic_cache,
                  "directory of reused acoustic-stage records: a later run with the same acoustic inputs "
                  "(e.g. another gamma) replays the stored stage instead of computing it");

  std::vector<std::string> run_sweeps;
  run->add_option("--sweep", run_sweeps,
                  "not run in this process: a sweep (here or in FILE) is refused with the advice to submit it "
                  "to the server, which runs one child job per combination")
      ->allow_extra_args(false);

  SubmitOptions submit_opts;
  auto* submit = app.add_subcommand("submit", "submit a scene to the server; prints the job id");
  submit->add_option("FILE", submit_opts.file, "scene file (JSON), - for stdin")->required();
  submit->add_option("--request-id", submit_opts.request_id,
                     "idempotency key: resubmitting with it returns the same job");
  auto* wait_flag = submit->add_flag("--wait", submit_opts.wait, "wait until the job ends");
  submit->add_flag("--watch", submit_opts.watch, "show progress until the job ends")->excludes(wait_flag);
  submit->add_option("--sweep", submit_opts.sweeps,
                     "FIELD=V1,V2,...: run the scene once per value (repeatable: every combination) as child "
                     "jobs of one sweep job, e.g. particles.surface_energy_j_m2=0.2,2.0; adds to the file's "
                     "own sweep")
      ->allow_extra_args(false);

  std::string job_id;
  auto* status = app.add_subcommand("status", "show a job");
  status->add_option("JOB", job_id, "job id")->required();

  std::vector<std::string> states;
  int limit = 50;
  auto* list = app.add_subcommand("list", "list jobs, newest first");
  list->add_option("--state", states, "only these states (repeatable)");
  list->add_option("--limit", limit, "at most this many (0 = all)")->check(CLI::NonNegativeNumber)->capture_default_str();

  auto* watch = app.add_subcommand("watch", "follow a job's progress to its end (Ctrl-C leaves it running)");
  watch->add_option("JOB", job_id, "job id")->required();

  auto* cancel = app.add_subcommand("cancel", "cancel a job (idempotent)");
  cancel->add_option("JOB", job_id, "job id")->required();

  std::string series, format;
  auto* results = app.add_subcommand("results", "list a job's results, or print one series");
  results->add_option("JOB", job_id, "job id")->required();
  results->add_option("--series", series, "series name, e.g. bubble/radius");
  results->add_option("--format", format, "csv (default for a series) or json")->check(CLI::IsMember({"csv", "json"}));

  auto* download = app.add_subcommand("download", "fetch a job's HDF5 result file");
  download->add_option("JOB", job_id, "job id")->required();
  download->add_option("-f,--file", out_path, "where to write it")->required();

  std::string target;
  std::vector<std::string> plot_series;
  auto* plot = app.add_subcommand("plot", "draw a job's or a result file's series to a PNG");
  plot->add_option("TARGET", target, "job id or result file (.h5)")->required();
  plot->add_option("--png", out_path, "PNG to write")->required();
  plot->add_option("--series", plot_series, "only these series (repeatable)");

  BenchOptions bench_opts;
  auto* bench = app.add_subcommand("bench", "speed measurements on this machine");
  bench->require_subcommand(1);
  auto* bench_acoustic = bench->add_subcommand("acoustic", "acoustic stage vs this machine's memory bandwidth");
  bench_acoustic->add_option("--grid-spacing-m", bench_opts.grid_spacing_m, "cell size")->capture_default_str();
  bench_acoustic->add_option("--steps", bench_opts.steps, "steps timed")->check(CLI::Range(1, 100000))->capture_default_str();
  bench_acoustic
      ->add_option("--paper-window-s", bench_opts.paper_window_s,
                   "the paper scene's acoustic stage from 0 to this time, on 1 and 2 threads (0 skips it)")
      ->check(CLI::Range(0.0, 2.5e-4))
      ->capture_default_str();
  DemBenchOptions dem_bench_opts;
  auto* bench_dem = bench->add_subcommand("dem", "DEM stage: particle-steps and contact-steps per second");
  bench_dem->add_option("--workload", dem_bench_opts.workloads, "dense, broken, coupled (repeatable)")
      ->check(CLI::IsMember({"dense", "broken", "coupled"}))
      ->capture_default_str();
  bench_dem->add_option("--threads", dem_bench_opts.threads, "thread counts (repeatable)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  bench_dem->add_option("--repeats", dem_bench_opts.repeats, "runs per row; the fastest is shown")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  bench_dem->add_option("--dense-steps", dem_bench_opts.dense_steps, "steps of the dense workload")
      ->check(CLI::Range(10, 10000000))
      ->capture_default_str();
  bench_dem->add_option("--coupled-window-s", dem_bench_opts.coupled_window_s,
                        "simulated time of the coupled workload after the release")
      ->check(CLI::Range(1e-8, 1.3e-4))
      ->capture_default_str();

  // `-o` is taken by the output format, so the issue's `download JOB -o
  // FILE` and `plot ... -o FILE.png` are accepted by rewriting a trailing
  // `-o PATH` after those subcommands into their file option.
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "download" || args[i] == "plot") {
      for (std::size_t k = i + 1; k + 1 < args.size(); ++k) {
        if (args[k] == "-o" && args[k + 1] != "json" && args[k + 1] != "text") {
          args[k] = args[i] == "download" ? "--file" : "--png";
        }
      }
      break;
    }
  }
  std::reverse(args.begin(), args.end());

  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  g.json = output == "json";

  try {
    if (*example) return cmd_scene_example(g, example_name);
    if (*scene_list) return cmd_scene_list(g);
    if (*validate) return cmd_validate(g, file);
    if (*run && !run_sweeps.empty()) throw CliError(kExitUsage, embedded_sweep_refusal(file, "a --sweep"));
    if (*run) return cmd_run(g, file, out_path, run_threads, run_acoustic_cache);
    if (*submit) return cmd_submit(g, submit_opts);
    if (*status) return cmd_status(g, job_id);
    if (*list) return cmd_list(g, states, limit);
    if (*watch) return cmd_watch(g, job_id);
    if (*cancel) return cmd_cancel(g, job_id);
    if (*results) return cmd_results(g, job_id, series, format);
    if (*download) return cmd_download(g, job_id, out_path);
    if (*plot) return cmd_plot(g, target, out_path, plot_series);
    if (*bench_acoustic) return cmd_bench_acoustic(g, bench_opts);
    if (*bench_dem) return cmd_bench_dem(g, dem_bench_opts);
  } catch (const CliError& e) {
    fmt::print(stderr, "sonodem: {}\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    fmt::print(stderr, "sonodem: {}\n", e.what());
    return kExitServerError;
  }
  return kExitUsage;
}
