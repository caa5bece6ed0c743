// `sonodem-study accuracy`: what accuracy costs. Each numerical knob is run
// over a range in this process (through the solver library, results in
// memory), and for every setting the error against a reference (analytic
// where one exists, else a run at least two refinements finer) and the wall
// time are measured in the same run on the same machine.
//
// This file holds the solver-independent part: the rows every knob runner
// returns (study_knobs.hpp runs them), the speed-up and Pareto front, the
// tables on stdout, the CSV files and the gnuplot plots, and the command.
#pragma once

#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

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

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One measured setting of one knob on one problem ("case").
struct Row {
  std::string case_name;      // the problem and what is measured on it
  std::string value;          // the knob's setting as text ("0.1", "jkr", "every step")
  double value_number = kNaN;  // the setting as a number; NaN for a categorical knob
  std::string value_unit;     // "mm", "of T_R", ...
  double error = kNaN;        // against the case's reference (0 for the reference run itself)
  std::string error_metric;   // what `error` is
  std::string reference;      // what the error is measured against
  double wall_s = kNaN;       // best of the repeats of this setting's run
  bool baseline = false;      // the finest/reference setting speed-ups are measured against
  bool is_reference = false;  // this run is the reference (its error is 0 by construction)
  double observed_order = kNaN;  // on the finest row of a ladder: order from its three finest levels
  std::string note;
  // Filled by finalize():
  double speedup = kNaN;  // wall time of the baseline / this wall time
  bool pareto = false;    // on the error-against-wall-time Pareto front of its case
};

struct KnobResult {
  std::string name;   // the --knob name and the CSV/PNG file stem
  std::string title;  // one line: what the knob is
  std::string value_name;  // column header of the setting
  std::vector<Row> rows;
  std::vector<std::string> findings;  // printed under the table (and kept in <name>_findings.txt)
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
};

int run_accuracy_study(const StudyOptions& options);

}  // namespace sonodem::study
