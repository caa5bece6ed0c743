#include "local_commands.hpp"

#include <fmt/format.h>

#include <fstream>
#include <optional>
#include <iostream>
#include <sstream>
#include <thread>

#include "interrupt.hpp"
#include "io/acoustic_cache.hpp"
#include "io/example_scenes.hpp"
#include "io/job_trace.hpp"
#include "io/job_execution.hpp"
#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "job_format.hpp"
#include "progress_bar.hpp"
#include "sweep_cli.hpp"
#include "io/cost_estimate_codec.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/expected_error.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::cli {

std::string read_file(const std::string& path) {
  if (path == "-") {
    std::stringstream ss;
    ss << std::cin.rdbuf();
    return ss.str();
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CliError(kExitNotFound, fmt::format("cannot read '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

v1::Scene load_scene(const std::string& path) {
  try {
    return io::parse_scene_json(read_file(path));
  } catch (const io::SceneFormatError& e) {
    throw CliError(kExitInvalidScene, fmt::format("{}: {}", path, e.what()));
  }
}

int cmd_scene_list(const GlobalOptions& g) {
  if (g.json) {
    std::string out = "[";
    for (const auto& s : io::example_scenes()) {
      out += fmt::format("{}{{\"name\": \"{}\"}}", out.size() > 1 ? ", " : "", s.name);
    }
    fmt::print("{}]\n", out);
    return kExitOk;
  }
  for (const auto& s : io::example_scenes()) fmt::print("{:<30} {}\n", s.name, s.summary);
  return kExitOk;
}

int cmd_scene_example(const GlobalOptions&, const std::string& name) {
  const auto scene = io::find_example_scene(name);
  if (!scene) {
    std::string names;
    for (const auto& s : io::example_scenes()) names += (names.empty() ? "" : ", ") + s.name;
    throw CliError(kExitNotFound, fmt::format("no example scene '{}'; examples: {}", name, names));
  }
  fmt::print("{}", scene->json);
  return kExitOk;
}

namespace {

// Explains, field by field, why a prepared scene cannot run.
void throw_if_invalid(const io::PreparedScene& prepared, const std::string& file) {
  if (!prepared.violations.empty()) {
    throw CliError(kExitInvalidScene, fmt::format("{}: invalid scene, {} problem(s):\n  {}", file,
                                                  prepared.violations.size(),
                                                  [&] {
                                                    std::string s = io::describe(prepared.violations);
                                                    std::string out;
                                                    for (char c : s) out += c == '\n' ? std::string("\n  ") : std::string(1, c);
                                                    return out;
                                                  }()));
  }
}

// Prepares a scene (its one validation) or explains why it cannot run.
io::PreparedScene prepare_or_throw(const v1::Scene& scene, const std::string& file) {
  io::PreparedScene prepared = io::prepare(scene);
  throw_if_invalid(prepared, file);
  return prepared;
}

// The threads `run` uses by default (all cores), for the cost estimate.
int validate_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// The cost estimate and the expected errors, as the API's message (the
// same JSON as SubmitJob's response through Protobuf's JSON mapping).
v1::CostEstimate cost_of(const Scene& resolved) {
  return io::to_proto(estimate_cost(resolved, validate_threads()), expected_errors(resolved));
}

std::string describe_expected_errors(const Scene& resolved) {
  std::string out = "Expected error of these numerics (from the accuracy study's tables):\n";
  for (const auto& e : expected_errors(resolved))
    out += fmt::format("  {} = {}: {:.2g} ({})\n", e.knob, e.setting, e.error, e.measure);
  return out;
}

}  // namespace

int cmd_validate(const GlobalOptions& g, const std::string& file) {
  const v1::Scene scene = load_scene(file);
  if (io::has_sweep(scene)) return cmd_validate_sweep(g, scene, file);
  io::PreparedScene prepared = io::prepare(scene);
  if (g.json) {
    v1::ErrorDetails details;
    for (const auto& v : prepared.violations) *details.add_field_violations() = io::to_proto(v);
    fmt::print("{{\"valid\": {}, \"violations\": {}, \"validated_scene\": {}, \"cost_estimate\": {}}}\n",
               prepared.violations.empty() ? "true" : "false", to_json(details, false),
               prepared.violations.empty() ? io::scene_to_json(prepared.validated, false) : "null",
               prepared.violations.empty() ? to_json(cost_of(prepared.resolved), false) : "null");
    return prepared.violations.empty() ? kExitOk : kExitInvalidScene;
  }
  throw_if_invalid(prepared, file);  // the scene prepared above, not prepared again
  fmt::print(stderr, "{}: valid.\n{}{}The scene with every default filled in:\n", file,
             describe_cost(estimate_cost(prepared.resolved, validate_threads())),
             describe_expected_errors(prepared.resolved));
  fmt::print("{}", io::scene_to_json(prepared.validated, true));
  return kExitOk;
}

int cmd_run(const GlobalOptions& g, const std::string& file, const std::string& out_path, int threads,
            const std::string& acoustic_cache_dir) {
  v1::Scene scene = load_scene(file);
  if (io::has_sweep(scene)) throw CliError(kExitUsage, embedded_sweep_refusal(file, "the sweep in the scene file"));
  // A pulse from an earlier run's result file (pulse.job_trace.result_file).
  if (const auto problem = io::resolve_job_trace(scene, nullptr, /*allow_result_file=*/true)) {
    throw CliError(kExitInvalidScene, fmt::format("{}: invalid scene: {}", file, io::describe({*problem})));
  }
  // Admission for the embedded run: the scene's one preparation and
  // validation. execute_job runs this PreparedScene as it is; the solver's
  // run_simulation keeps only its own precondition check.
  const io::PreparedScene prepared = prepare_or_throw(scene, file);

  // Opened here rather than in execute_job because the server shares one
  // directory object between its workers; one that cannot be created fails
  // the run like any other failure to start it.
  std::optional<io::AcousticCacheDirectory> cache;
  try {
    if (!acoustic_cache_dir.empty()) cache.emplace(acoustic_cache_dir);
  } catch (const std::exception& e) {
    throw CliError(kExitServerError, fmt::format("run failed: {}", e.what()));
  }

  install_interrupt_handler();
  RunControl control;
  control.threads = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ProgressBar bar;
  control.on_progress = [&](const ProgressSample& s) {
    if (interrupted()) control.request_stop();
    v1::Progress p;
    p.set_stage(s.stage);
    p.set_sim_time_s(s.sim_time_s);
    p.set_eta_s(s.eta_s);
    for (const auto& [k, v] : s.observables) (*p.mutable_observables())[k] = v;
    bar.update(s.fraction, progress_label(p));
  };

  const io::JobOutcome outcome = io::execute_job(prepared, out_path, control, cache ? &*cache : nullptr);
  bar.done();
  if (outcome.ending == io::JobOutcome::Ending::kError) {
    throw CliError(kExitServerError, fmt::format("run failed: {}", outcome.error));
  }
  const bool failed = outcome.ending == io::JobOutcome::Ending::kSolverFailed;
  const std::string& error = outcome.error;
  const double error_time = outcome.error_sim_time_s;
  // The CLI has always shown a failed run's error alone, without the partial
  // report the server keeps on the job.
  const RunReport report = failed ? RunReport{} : outcome.report;

  const char* status = failed ? "failed" : report.cancelled ? "cancelled" : "succeeded";
  if (g.json) {
    v1::Job job;  // the same shape `status -o json` prints
    job.set_name(prepared.resolved.name);
    job.set_state(failed ? v1::FAILED : report.cancelled ? v1::CANCELLED : v1::SUCCEEDED);
    job.set_result_file(out_path);
    for (const auto& e : report.effects) job.add_effects(e);
    for (const auto& w : report.warnings) job.add_warnings(w);
    for (const auto& [k, v] : report.summary) (*job.mutable_summary())[k] = v;
    for (const auto& [k, v] : report.stage_wall_time_s) (*job.mutable_stage_wall_time_s())[k] = v;
    if (failed) {
      job.mutable_error()->set_code(10);
      job.mutable_error()->set_message(error);
      job.mutable_error()->set_sim_time_s(error_time);
    }
    fmt::print("{}\n", to_json(job));
  } else {
    fmt::print(stderr, "run {}: results in {}\n", status, out_path);
    for (const auto& w : report.warnings) fmt::print(stderr, "warning: {}\n", w);
    if (failed) fmt::print(stderr, "error at t = {:.6g} s: {}\n", error_time, error);
    for (const auto& [k, v] : report.summary) fmt::print("{:<34} {:.6g}\n", k, v);
    for (const auto& [k, v] : report.stage_wall_time_s) fmt::print("wall time {:<24} {:.3f} s\n", k, v);
  }
  if (interrupted()) return kExitInterrupted;
  return !failed && !report.cancelled ? kExitOk : kExitJobFailed;
}

}  // namespace sonodem::cli
