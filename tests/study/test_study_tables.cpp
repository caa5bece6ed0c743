// The accuracy study's tables file (solver/plan/study_tables.generated.hpp)
// against its writer (bench/study/study_tables_writer.cpp): the checked-in
// file is exactly what the writer writes from the tables it holds, so
// neither the format nor a hand edit can drift from the generator; and
// rows become tables by the writer's rules (the case, the unit, the
// range, the digits, plateaus, zero errors, the setting an error is taken
// against, the calibration's costs), with the tables of knobs that did
// not run kept as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "plan/study_tables.generated.hpp"
#include "study_tables_writer.hpp"

namespace sonodem::study {
namespace {

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

const MeasuredTable& table(const StudyTablesFile& file, const std::string& name) {
  for (const auto& t : file.tables)
    if (t.name == name) return t;
  throw std::runtime_error("no table " + name);
}

std::vector<std::pair<double, double>> pairs(const MeasuredTable& t) {
  std::vector<std::pair<double, double>> out;
  for (const auto& p : t.points) out.emplace_back(p.setting, p.error);
  return out;
}

Row row(const std::string& case_name, double value_number, double error, bool is_reference = false,
        double quantity = kNaN) {
  Row r;
  r.case_name = case_name;
  r.value = std::to_string(value_number);
  r.value_number = value_number;
  r.error = error;
  r.is_reference = is_reference;
  r.quantity = quantity;
  return r;
}

// The first line where two texts differ, numbered from 1, with both
// versions; empty when they are the same.
std::string first_difference(const std::string& expected, const std::string& actual) {
  std::istringstream a(expected), b(actual);
  std::string line_a, line_b;
  for (int number = 1;; ++number) {
    const bool more_a = static_cast<bool>(std::getline(a, line_a));
    const bool more_b = static_cast<bool>(std::getline(b, line_b));
    if (!more_a && !more_b) return "";
    if (more_a != more_b || line_a != line_b) {
      return "line " + std::to_string(number) + ":\n  the writer: " + (more_a ? line_a : "(end)") +
             "\n  the file:   " + (more_b ? line_b : "(end)");
    }
  }
}

TEST(StudyTables, TheCheckedInFileIsWhatTheWriterWritesFromTheTablesItHolds) {
  const std::string checked_in = file_text(SONODEM_STUDY_TABLES_FILE);
  ASSERT_FALSE(checked_in.empty()) << SONODEM_STUDY_TABLES_FILE;
  EXPECT_EQ(first_difference(generated_source(tables_from_current()), checked_in), "")
      << "solver/plan/study_tables.generated.hpp is not what bench/study/study_tables_writer.cpp writes: "
         "regenerate it (sonodem-study accuracy --write-tables ..., or --tables-from-current to keep the numbers) "
         "instead of editing it";
}

TEST(StudyTables, EveryTableOfTheWriterIsCompiledInWithItsSettingsIncreasing) {
  const StudyTablesFile current = tables_from_current();
  ASSERT_EQ(current.tables.size(), table_specs().size());
  for (const MeasuredTable& t : current.tables) {
    SCOPED_TRACE(t.name);
    ASSERT_FALSE(t.points.empty());
    for (std::size_t i = 1; i < t.points.size(); ++i) EXPECT_LT(t.points[i - 1].setting, t.points[i].setting);
    for (const auto& p : t.points) EXPECT_GT(p.error, 0);  // log-log interpolation needs it
  }
  for (const MeasuredCost& c : current.costs) EXPECT_TRUE(std::isfinite(c.value) && c.value > 0) << c.name;
}

TEST(StudyTables, RowsBecomeTablesByTheWritersRules) {
  std::vector<KnobResult> knobs(4);
  knobs[0].name = "acoustic_grid";
  // mm, coarse to fine; another case of the same knob is not this table's.
  const std::string mode = "crucible mode (1,1): leapfrog, order 6, C = 0.5 (production)";
  knobs[0].rows = {row(mode, 4, 5.60812e-4), row(mode, 2, 1.38341e-4), row(mode, 1, 3.45678e-5),
                   row("1-D standing wave: order 6, leapfrog, C = 0.5", 14.6, 3.985e-2)};
  knobs[1].name = "probe_sampling";
  const std::string probe = "pressure 1 cm under the tip: peak and valley";
  knobs[1].rows = {row(probe, 40, 0.202134), row(probe, 80, 0.202134),  // a plateau: 80 adds nothing
                   row(probe, 160, 0.0406512), row(probe, 640, 0.0),    // 0 becomes the floor 1e-3
                   row(probe, 3652, 0.0, true)};                        // the reference: left out
  knobs[2].name = "dem_time_step";
  const std::string hertz = "Hertz impact (gamma 0), 2 m/s head on: contact time";
  const std::string cluster = "55-particle cluster, gamma 0.2, 20 m/s pulse, 2 us: final D_agg";
  knobs[2].rows = {row(hertz, 0.4, 2.00912e-3), row(hertz, 0.1, 1.27123e-4), row(hertz, 0.05, 3.25321e-5),
                   row(hertz, 0.025, 8.027e-6),  // below the table's range
                   // Against the 0.1 step's D_agg, not the finest run's.
                   row(cluster, 0.4, 1.3e-4, false, 6.9228 * (1 + 9.63e-5)),
                   row(cluster, 0.2, 7.0e-5, false, 6.9228 * (1 - 3.64e-5)), row(cluster, 0.1, 3.3e-5, false, 6.9228),
                   row(cluster, 0.05, 1.6e-5, false, 6.9229), row(cluster, 0.00625, 0.0, true, 6.9225)};
  knobs[3].name = "calibration";
  CostCoefficients measured;
  measured.wave_leapfrog_ns_per_cell_step = 2.44871;
  measured.dem_ns_per_contact_step = 84.2519;
  knobs[3].measured_costs = measured;

  const StudyTablesFile before = tables_from_current();
  const StudyTablesFile after = tables_from_rows(knobs, before, "test rows");

  using P = std::vector<std::pair<double, double>>;
  EXPECT_EQ(pairs(table(after, "acoustic_grid_spacing_m")), (P{{0.001, 3.457e-5}, {0.002, 1.383e-4}, {0.004, 5.608e-4}}));
  EXPECT_EQ(pairs(table(after, "probe_samples_per_period")), (P{{40, 0.2021}, {160, 0.04065}, {640, 1e-3}}));
  EXPECT_EQ(pairs(table(after, "dem_time_step_hertz_impact")), (P{{0.05, 3.253e-5}, {0.1, 1.271e-4}, {0.4, 2.009e-3}}));
  EXPECT_EQ(pairs(table(after, "dem_time_step_broken_cluster")), (P{{0.1, 1e-6}, {0.2, 3.6e-5}, {0.4, 9.6e-5}}));
  for (const char* measured_now : {"acoustic_grid_spacing_m", "probe_samples_per_period", "dem_time_step_hertz_impact",
                                   "dem_time_step_broken_cluster"}) {
    EXPECT_EQ(table(after, measured_now).source, "test rows") << measured_now;
  }
  // Knobs that did not run keep their tables and sources.
  for (const char* kept : {"acoustic_courant_fraction", "acoustic_spatial_order", "bubble_relative_tolerance"}) {
    EXPECT_EQ(pairs(table(after, kept)), pairs(table(before, kept))) << kept;
    EXPECT_EQ(table(after, kept).source, table(before, kept).source) << kept;
  }
  // The calibration's costs, to 3 digits.
  EXPECT_EQ(after.costs_source, "test rows");
  EXPECT_EQ(after.costs.front().name, "wave_leapfrog_ns_per_cell_step");
  EXPECT_EQ(after.costs.front().value, 2.45);
  EXPECT_EQ(after.costs.back().name, "dem_ns_per_contact_step");
  EXPECT_EQ(after.costs.back().value, 84.3);

  // And the writer writes those numbers as the literals they are.
  const std::string text = generated_source(after);
  EXPECT_NE(text.find("inline constexpr Point kAcousticGridSpacingM[] = {\n"
                      "    {0.001, 3.457e-05},\n"
                      "    {0.002, 0.0001383},\n"
                      "    {0.004, 0.0005608},\n"
                      "};\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("    {640, 0.001},\n"), std::string::npos);
  EXPECT_NE(text.find("inline constexpr double kDemNsPerContactStep = 84.3;\n"), std::string::npos);
}

TEST(StudyTables, AMissingCaseOrAFailedRunIsRefused) {
  std::vector<KnobResult> knobs(1);
  knobs[0].name = "acoustic_grid";
  knobs[0].rows = {row("1-D standing wave: order 6, leapfrog, C = 0.5", 14.6, 3.985e-2)};
  EXPECT_THROW(tables_from_rows(knobs, tables_from_current(), "test"), std::runtime_error);
  knobs[0].rows = {row("crucible mode (1,1): production", 2, kNaN)};
  EXPECT_THROW(tables_from_rows(knobs, tables_from_current(), "test"), std::runtime_error);
}

TEST(StudyTables, ConstantNamesFollowTheTableNames) {
  EXPECT_EQ(constant_name("acoustic_grid_spacing_m"), "kAcousticGridSpacingM");
  EXPECT_EQ(constant_name("wave_rk4_ns_per_cell_step"), "kWaveRk4NsPerCellStep");
}

}  // namespace
}  // namespace sonodem::study
