// Runs each stored regression case and compares its outputs with the
// record in tests/regression/data. With SONODEM_REGRESSION_REGENERATE=1 in
// the environment it writes the records instead (tests/regression/
// regenerate.sh); review the diff before committing new references.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "regression/regression_cases.hpp"
#include "regression/regression_record.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"

#ifndef SONODEM_REGRESSION_DATA_DIR
#error "SONODEM_REGRESSION_DATA_DIR must name tests/regression/data"
#endif

namespace sonodem::regression {
namespace {

// Round-off of a reordered sum passes; any change of a model, a step or a
// sample does not (those move results by far more than 1e-9 of the scale).
constexpr double kRelativeTolerance = 1e-9;

class Regression : public testing::TestWithParam<RegressionCase> {};

TEST_P(Regression, OutputsMatchTheStoredRecord) {
  RegressionCase c = GetParam();
  const FieldViolations problems = prepare_scene(c.scene);
  for (const auto& v : problems) ADD_FAILURE() << c.name << ": " << v.field << " = " << v.value << " (valid: " << v.valid_range << ") " << v.description;
  ASSERT_TRUE(problems.empty()) << c.name << ": the case's scene is invalid";
  test_support::MemorySink sink;
  RunControl control;
  control.threads = c.threads;
  const RunReport report = run_simulation(c.scene, sink, control);
  ASSERT_EQ(sink.non_finite_values(), 0u);
  // A DEM case that never brings two particles into contact would record
  // nothing of the contact laws it names.
  if (const auto it = report.summary.find("dem.contact_evaluations"); it != report.summary.end()) {
    EXPECT_GT(it->second, 0) << c.name << ": no contact in the whole run";
  }
  const RegressionRecord actual = record_run(sink, report);
  const std::filesystem::path file = std::filesystem::path(SONODEM_REGRESSION_DATA_DIR) / (c.name + ".txt");

  const char* regenerate = std::getenv("SONODEM_REGRESSION_REGENERATE");
  if (regenerate != nullptr && std::string(regenerate) == "1") {
    std::ofstream(file) << to_text(actual);
    GTEST_SKIP() << "wrote " << file.string();
  }
  std::ifstream in(file);
  ASSERT_TRUE(in) << "no stored record " << file.string() << ": run tests/regression/regenerate.sh";
  std::stringstream text;
  text << in.rdbuf();
  const RegressionRecord reference = from_text(text.str());
  // The stored text itself round-trips, so a format slip cannot hide a change.
  ASSERT_TRUE(compare(from_text(to_text(actual)), actual, 0.0).empty());
  const auto differences = compare(reference, actual, kRelativeTolerance);
  std::string shown;
  for (std::size_t k = 0; k < differences.size() && k < 20; ++k) shown += "\n  " + differences[k];
  EXPECT_TRUE(differences.empty()) << c.name << ": " << differences.size() << " differences from "
                                   << file.string() << shown;
}

INSTANTIATE_TEST_SUITE_P(Cases, Regression, testing::ValuesIn(regression_cases()),
                         [](const testing::TestParamInfo<RegressionCase>& info) { return info.param.name; });

}  // namespace
}  // namespace sonodem::regression
