// The expected error of a scene's numerics follows the accuracy study's
// measured tables: the measured points exactly, log-log in between (so a
// second-order knob halves its error at 1/sqrt(2) of the value), the
// nearest end outside, said so; and only for the stages a scene runs.
#include <gtest/gtest.h>

#include <cmath>

#include "plan/expected_error.hpp"
#include "plan/validation.hpp"

namespace sonodem {
namespace {

const ExpectedError* find(const std::vector<ExpectedError>& all, const std::string& knob, const std::string& word) {
  for (const auto& e : all)
    if (e.knob == knob && e.measure.find(word) != std::string::npos) return &e;
  return nullptr;
}

Scene dem_scene(double fraction) {
  Scene s;
  s.end_time_s = 1e-6;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.fluid_forces = {"drag"};
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 20;
  s.numerics.dem.time_step_fraction = fraction;
  if (!prepare_scene(s).empty()) throw std::runtime_error("invalid scene");
  return s;
}

TEST(ExpectedError, FollowsTheStudyTablesBetweenAndAtTheirPoints) {
  const auto at_02 = expected_errors(dem_scene(0.2));
  const auto at_04 = expected_errors(dem_scene(0.4));
  const auto* a = find(at_02, "numerics.dem.time_step_fraction", "Hertz");
  const auto* b = find(at_04, "numerics.dem.time_step_fraction", "Hertz");
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_DOUBLE_EQ(a->error, 5.222e-4);  // measured points
  EXPECT_DOUBLE_EQ(b->error, 2.009e-3);
  // Between 0.2 and 0.3 the measured order is ~1.9: log-log interpolation
  // gives the geometric mean at the geometric mean of the fractions.
  const auto mid = expected_errors(dem_scene(std::sqrt(0.2 * 0.3)));
  EXPECT_NEAR(find(mid, "numerics.dem.time_step_fraction", "Hertz")->error, std::sqrt(5.222e-4 * 1.126e-3), 1e-9);
  // Outside the table: the nearest end, and the entry says so.
  const auto fine = expected_errors(dem_scene(0.01));
  const auto* f = find(fine, "numerics.dem.time_step_fraction", "Hertz");
  EXPECT_DOUBLE_EQ(f->error, 3.253e-5);
  EXPECT_NE(f->measure.find("outside the measured"), std::string::npos);
}

TEST(ExpectedError, OnlyForTheStagesTheSceneRuns) {
  const auto dem = expected_errors(dem_scene(0.1));
  EXPECT_EQ(find(dem, "numerics.acoustic.grid_spacing_m", ""), nullptr);
  EXPECT_EQ(find(dem, "numerics.bubble.relative_tolerance", ""), nullptr);
  Scene bubble;
  bubble.end_time_s = 1e-4;
  bubble.drive.waveform = PressureDrive::Waveform::kHarmonic;
  ASSERT_TRUE(prepare_scene(bubble).empty());
  const auto b = expected_errors(bubble);
  EXPECT_NE(find(b, "numerics.bubble.relative_tolerance", ""), nullptr);
  EXPECT_EQ(find(b, "numerics.dem.time_step_fraction", ""), nullptr);
}

}  // namespace
}  // namespace sonodem
