// The study's tables as the solver reads them (solver/plan/
// study_tables.generated.hpp): which rows of which knob make each table,
// and the writer of that generated file. `sonodem-study accuracy
// --write-tables FILE` measures, picks the rows and writes; a run over
// some knobs rewrites only their tables and keeps the others as they are
// compiled in. Needs only the solver and fmt, so the test that the
// checked-in file is what this writer writes (tests/study/
// test_study_tables.cpp) runs in the solver-only configuration too.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "plan/study_tables.hpp"
#include "study_rows.hpp"

namespace sonodem::study {

// How the rows of one case of one knob become one table.
struct TableSpec {
  const char* name;         // the table's name; its constant is k + CamelCase of it
  const char* knob;         // the knob whose rows it takes
  const char* case_prefix;  // the case: the rows whose case name starts with this
  const char* description;  // the comment above the table in the generated file
  double setting_scale = 1;  // the scene's setting is the row's value_number times this (mm -> m)
  double min_setting = -std::numeric_limits<double>::infinity();  // settings outside are left out
  double max_setting = std::numeric_limits<double>::infinity();
  int significant_digits = 4;  // of the errors (what the study prints)
  // An error of exactly 0 is written as this (log-log interpolation needs
  // errors above 0); 0: a zero error is a mistake and refused.
  double zero_error_floor = 0;
  // NaN: the row's own error. Otherwise the error is recomputed against the
  // row at this setting, |q / q(setting) - 1| of Row::quantity.
  double error_against_setting = std::numeric_limits<double>::quiet_NaN();
};

// Every table the solver reads, in the order of the generated file.
const std::vector<TableSpec>& table_specs();

struct MeasuredTable {
  std::string name;
  std::string source;  // the study run that measured it
  std::vector<study_tables::Point> points;
};

struct MeasuredCost {
  std::string name;  // a CostCoefficients member
  double value = 0;
};

struct StudyTablesFile {
  std::string written_by;  // the command that wrote the file
  std::string written_on;  // its date
  std::string machine;     // where it ran
  std::string note;        // a line for the header: how the numbers were obtained
  std::vector<MeasuredTable> tables;  // in the order of table_specs()
  std::string costs_source;
  std::vector<MeasuredCost> costs;  // in the order of CostCoefficients
};

// The tables compiled into the solver (study_tables.generated.hpp), with
// the header of the file they came from.
StudyTablesFile tables_from_current();

// `current` with the tables of every knob in `knobs` made from its rows,
// and the per-unit costs from the calibration knob's, if it ran; those
// get `source`. Throws when a table's case is missing or a row it needs
// failed.
StudyTablesFile tables_from_rows(const std::vector<KnobResult>& knobs, StudyTablesFile current,
                                 const std::string& source);

// The text of solver/plan/study_tables.generated.hpp for these tables.
std::string generated_source(const StudyTablesFile& file);

// "acoustic_grid_spacing_m" -> "kAcousticGridSpacingM".
std::string constant_name(const std::string& name);

}  // namespace sonodem::study
