// The shape of the accuracy study's measured tables: the errors the
// expected errors interpolate (expected_error.cpp) and the per-unit costs
// of the cost model (CostCoefficients, cost_estimate.hpp). The numbers
// live in study_tables.generated.hpp, which `sonodem-study accuracy
// --write-tables` writes (bench/study/study_tables_writer.cpp); this
// header holds only their types, so that the generated file is data and
// nothing else.
#pragma once

#include <span>
#include <string_view>

namespace sonodem::study_tables {

// One measured setting of a knob and the error the study found there.
struct Point {
  double setting = 0;
  double error = 0;
};

// The errors of one knob on one reference problem, settings increasing;
// `source` names the study run that measured them.
struct Table {
  std::string_view name;
  std::string_view source;
  std::span<const Point> points;
};

// One per-unit cost of the cost model, by its CostCoefficients member name.
struct Cost {
  std::string_view name;
  double value = 0;
};

}  // namespace sonodem::study_tables
