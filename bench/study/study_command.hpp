// `sonodem-study accuracy`: what accuracy costs. Each numerical knob is run
// over a range in this process (through the solver library, results in
// memory), and for every setting the error against a reference (analytic
// where one exists, else a run at least two refinements finer) and the wall
// time are measured in the same run on the same machine.
//
// This file holds the solver-independent part: the speed-up and Pareto
// front of the rows every knob runner returns (study_rows.hpp; study_knobs
// .hpp runs them), the tables on stdout, the CSV files and the gnuplot
// plots, and the command.
#pragma once

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "study_rows.hpp"

namespace sonodem::study {

// The exit codes of sonodem-study (README "What accuracy costs").
enum ExitCode : int {
  kExitOk = 0,
  kExitFailed = 1,  // a knob failed, or an output could not be written
  kExitUsage = 2,   // bad command line
};

// An error that ends the study with its exit code.
class StudyError : public std::runtime_error {
 public:
  StudyError(int exit_code, const std::string& message) : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

// Speed-ups against each case's baseline and the Pareto front of each case
// (a setting is on it when no other setting of the case is at least as fast
// and at least as accurate, and better in one; the reference run, error 0
// by construction, is left out).
void finalize(KnobResult& knob);

// The knob's table (value, error, wall time, speed-up, observed order).
void print_table(const KnobResult& knob, std::FILE* out);

// The CSV columns, in order (every knob CSV and the combined CSV).
const std::vector<std::string>& csv_columns();
void write_csv(const std::filesystem::path& file, const std::vector<KnobResult>& knobs);

// error against wall time (log-log), one colour per case, the Pareto front
// drawn as a line; returns false (with a message on stderr) when gnuplot
// fails or the knob has no positive errors to draw.
bool plot_knob(const KnobResult& knob, const std::filesystem::path& png);

struct StudyOptions {
  bool quick = false;
  std::string out_dir = "study-accuracy";
  std::vector<std::string> knobs;  // empty: all
  int threads = 1;
  bool plots = true;
  bool json = false;  // -o json: one summary object on stdout instead of the tables
  // Where to write the solver's tables (solver/plan/study_tables.generated
  // .hpp) from this run's rows; empty: not written.
  std::string write_tables;
  // Write the tables compiled into this build instead of running knobs.
  bool tables_from_current = false;
  std::string command_line;  // how the study was started, for the tables file's header
};

int run_accuracy_study(const StudyOptions& options);

}  // namespace sonodem::study
