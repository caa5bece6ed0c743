// sonodem-study: measurements of the numerics on this machine. Its own
// program, next to the benchmarks, because it drives the solver library
// and nothing of the service (no gRPC, SQLite or HDF5; the scene codec
// only to read the `paper` example); see README "What accuracy costs".
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <exception>
#include <string>

#include "study_command.hpp"

using namespace sonodem::study;

int main(int argc, char** argv) {
  StudyOptions options;
  std::string output = "text";

  CLI::App app{"sonodem-study: measurements of the numerics of SonoDEM on this machine"};
  app.require_subcommand(1);
  app.fallthrough();  // -o json may follow the subcommand
  app.add_option("-o,--output", output, "output format on stdout: the tables (text) or a summary (json)")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();

  auto* accuracy = app.add_subcommand(
      "accuracy", "what accuracy costs: each numerical knob over a range, error against a reference and wall time");
  accuracy->add_flag("--quick", options.quick, "small problems, every knob (CI: well under 2 minutes)");
  accuracy->add_option("--out", options.out_dir, "directory for the CSV files, PNG plots and tables")
      ->capture_default_str();
  accuracy->add_option("--knob", options.knobs,
                       "only these knobs (repeatable): acoustic_grid, stencil_order, courant_fraction, "
                       "bubble_tolerance, bubble_model, dem_time_step, contact_law, probe_sampling, coupled, "
                       "outcome_grid, outcome_courant, outcome_bubble_model, outcome_dem_step, calibration");
  accuracy->add_option("--threads", options.threads, "threads of the scenes that use them (probes, coupled)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  accuracy->add_option("--write-tables", options.write_tables,
                       "write the tables the expected errors and the cost estimate read (e.g. "
                       "solver/plan/study_tables.generated.hpp) from this run; tables of knobs not run are kept");
  accuracy->add_flag("--tables-from-current", options.tables_from_current,
                     "run no knob: write the tables compiled into this build (with --write-tables)");

  // The tables file's header names the command: the program's name, not
  // where this build put it.
  options.command_line = "sonodem-study";
  for (int i = 1; i < argc; ++i) options.command_line += std::string(" ") + argv[i];

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  options.json = output == "json";

  try {
    if (*accuracy) return run_accuracy_study(options);
  } catch (const StudyError& e) {
    fmt::print(stderr, "sonodem-study: {}\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    fmt::print(stderr, "sonodem-study: {}\n", e.what());
    return kExitFailed;
  }
  return kExitUsage;
}
