// What every knob of the accuracy study returns: one row per measured
// setting (study_knobs.cpp makes them; study_command.cpp prints, writes and
// plots them; study_tables_writer.cpp turns some into the solver's tables).
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "plan/cost_estimate.hpp"

namespace sonodem::study {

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
  // The measured quantity the error compares, where a table is made from
  // it against another setting than the reference (D_agg); NaN otherwise.
  // Not in the CSV.
  double quantity = kNaN;
  // Filled by finalize():
  double speedup = kNaN;  // wall time of the baseline / this wall time
  bool pareto = false;    // on the error-against-wall-time Pareto front of its case
};

struct KnobResult {
  std::string name;   // the --knob name and the CSV/PNG file stem
  std::string title;  // one line: what the knob is
  std::string value_name;  // column header of the setting
  std::vector<Row> rows;
  std::vector<std::string> findings;  // printed under the table (and kept in study_accuracy.txt)
  // The cost model's per-unit costs, measured by the calibration knob.
  std::optional<CostCoefficients> measured_costs = std::nullopt;
};

}  // namespace sonodem::study
