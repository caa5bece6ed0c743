// The acoustic stage as a scene runs it: violent collapses under the tip
// stay finite and are flagged, and a time step over the scheme's limit is
// refused with the largest allowed one.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "acoustic/stability.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

Scene crucible_scene() {
  Scene s;
  s.end_time_s = 2e-5;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.sonotrode.amplitude_m = 5e-6;  // ~6 MPa under the tip: inertial collapses
  s.bubbles.number_density_per_m3 = 1e9;
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.outputs.probes = {{"under_tip", 0.001, -0.025}};
  s.outputs.field_snapshot_times_s = {2e-5};
  return s;
}

TEST(AcousticStage, ViolentCollapseUnderTheTipStaysFiniteAndIsFlagged) {
  Scene s = crucible_scene();
  ASSERT_TRUE(prepare_scene(s).empty());
  test_support::MemorySink sink;
  RunControl control;
  control.threads = 2;
  const RunReport report = run_simulation(s, sink, control);
  EXPECT_EQ(sink.non_finite_values(), 0u);
  // Rayleigh-Plesset's collapses there outrun the sound speed: the run goes
  // on, and says where and when the model left its range.
  EXPECT_GT(report.summary.at("bubbles.cells_out_of_validity"), 0);
  EXPECT_GT(report.summary.at("bubbles.max_wall_mach"), 0.1);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("left its range of validity"), std::string::npos);
  ASSERT_TRUE(sink.has_frames("fields/bubble_max_wall_mach"));
  ASSERT_TRUE(sink.has_frames("fields/pressure"));
  for (double r : sink.values("under_tip/radius")) EXPECT_GT(r, 0.0);
  // The vibrating tip drives the melt under it.
  double peak = 0;
  for (double p : sink.values("under_tip/pressure")) peak = std::max(peak, std::abs(p));
  EXPECT_GT(peak, 1e4);
}

TEST(AcousticStage, ATimeStepOverTheLimitIsRefusedWithTheLargestAllowed) {
  Scene s = crucible_scene();
  const double limit = acoustic::max_stable_time_step_s(6, acoustic::TimeScheme::leapfrog, 4600, 2e-3, 0.175 / 87);
  s.numerics.acoustic.time_step_s = 1.01 * limit;
  auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "numerics.acoustic.time_step_s");
  EXPECT_NE(problems[0].valid_range.find(fmt::format("{:.6g}", limit)), std::string::npos) << problems[0].valid_range;
  Scene ok = crucible_scene();
  ok.numerics.acoustic.time_step_s = 0.99 * limit;
  EXPECT_TRUE(prepare_scene(ok).empty());
}

TEST(AcousticStage, Rk4WithBubblesIsRefusedWithTheReason) {
  Scene s = crucible_scene();
  s.numerics.acoustic.time_scheme = "rk4";
  const auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "numerics.acoustic.time_scheme");
  s.effects.bubbles = "off";
  EXPECT_TRUE(prepare_scene(s).empty());
}

TEST(AcousticStage, ProbesAndClustersOutsideTheMeltAreRefused) {
  Scene s = crucible_scene();
  s.outputs.probes.push_back({"in_the_rod", 0.005, -0.01});  // inside the sonotrode's body
  auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "outputs.probes[1]");
  Scene coupled = crucible_scene();
  coupled.effects.dem = "on";
  coupled.effects.fluid_forces = {"drag"};
  coupled.clusters.present = true;
  coupled.clusters.grid.first_row_y_m = -0.01;  // cluster 1 on the axis, above the tip: in the rod
  problems = prepare_scene(coupled);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "clusters.grid");
  EXPECT_NE(problems[0].value.find("cluster 1 "), std::string::npos) << problems[0].value;
}

}  // namespace
}  // namespace sonodem
