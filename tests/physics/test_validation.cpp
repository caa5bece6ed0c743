// Validation itself (plan/validation.hpp): resolve_defaults() fills the
// fields that depend on others, validate() reports every problem at once as
// FieldViolation{field, value, valid_range, description}, prepare_scene()
// does both. Each section of the scene has a representative out-of-range
// value here, in the smallest valid scene of the stage that checks it, and
// must give exactly one violation naming that field, the value and the
// valid range, with the real message. Checks other files already make are
// not repeated: the effect keywords and needs (test_effect_registry.cpp),
// the acoustic time step and Courant fraction, the void fraction and the
// cluster centres (test_hard_cases_acoustics.cpp, test_hard_cases_dem.cpp,
// test_acoustic_stage.cpp), the DEM time step (test_dem_dynamics.cpp), a
// pulse with the acoustic stage (test_coupled_scene.cpp), and the melt's
// density and the polytropic exponent through the service
// (tests/service/test_job_service.cpp).
//
// The derived defaults are checked against references written out here
// (the bubble's natural period from docs/physics.md section 3).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "plan/validation.hpp"
#include "scene/field_violation.hpp"
#include "scene/scene.hpp"
#include "support/describe_violations.hpp"

namespace sonodem {
namespace {

using test_support::describe;
constexpr double kPi = std::numbers::pi;

// The smallest valid scene of each stage whose sections are checked.
// One bubble under the default harmonic drive (0.1 MPa, 17.7 kHz).
Scene single_bubble_scene() {
  Scene s;
  s.end_time_s = 1e-4;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  return s;
}

// The acoustic stage alone: the default crucible and sonotrode, no bubbles.
Scene crucible_scene() {
  Scene s;
  s.end_time_s = 1e-4;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "off";
  s.numerics.acoustic.grid_spacing_m = 2.5e-3;
  return s;
}

// The DEM under a prescribed pulse: one 55-particle cluster, JKR, drag.
Scene pulse_scene() {
  Scene s;
  s.end_time_s = 1e-6;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 10.0;
  return s;
}

// One field set out of its range, and the one violation it must give.
struct Case {
  const char* label;
  std::function<void(Scene&)> change;
  FieldViolation expected;
};

void expect_exactly_one_violation(const Scene& base, const std::vector<Case>& cases) {
  {
    Scene unchanged = base;
    ASSERT_TRUE(prepare_scene(unchanged).empty()) << describe(prepare_scene(unchanged));
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.label);
    Scene s = base;
    c.change(s);
    const FieldViolations problems = prepare_scene(s);
    ASSERT_EQ(problems.size(), 1u) << describe(problems);
    EXPECT_EQ(problems[0].field, c.expected.field);
    EXPECT_EQ(problems[0].value, c.expected.value);
    EXPECT_EQ(problems[0].valid_range, c.expected.valid_range);
    EXPECT_EQ(problems[0].description, c.expected.description);
  }
}

// Natural angular frequency of a bubble at rest (docs/physics.md section 3):
// w0^2 = (3 kappa p_g0 - 2 sigma / R0) / (rho R0^2), p_g0 = p0 + 2 sigma / R0 - p_v.
double natural_period_s(const Scene& s) {
  const double r0 = s.bubbles.equilibrium_radius_m, sigma = s.melt.surface_tension_n_m;
  const double p_g0 = s.melt.ambient_pressure_pa + 2 * sigma / r0 - s.melt.vapour_pressure_pa;
  const double w0_squared =
      (3 * s.bubbles.polytropic_exponent * p_g0 - 2 * sigma / r0) / (s.melt.density_kg_m3 * r0 * r0);
  return 2 * kPi / std::sqrt(w0_squared);
}

TEST(Validation, TheDefaultSceneWithADriveValidatesClean) {
  Scene s;
  s.end_time_s = 1e-4;  // required: no default
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  const FieldViolations problems = prepare_scene(s);
  EXPECT_TRUE(problems.empty()) << describe(problems);
  // validate() alone is for a resolved scene: before resolve_defaults() the
  // derived fields are still unset and it refuses the scene.
  Scene unresolved;
  unresolved.end_time_s = 1e-4;
  unresolved.drive.waveform = PressureDrive::Waveform::kHarmonic;
  EXPECT_FALSE(validate(unresolved).empty());
  resolve_defaults(unresolved);
  EXPECT_TRUE(validate(unresolved).empty()) << describe(validate(unresolved));
}

TEST(Validation, SingleBubbleSectionsNameTheFieldTheValueAndTheRange) {
  using W = PressureDrive::Waveform;
  expect_exactly_one_violation(
      single_bubble_scene(),
      {
          {"end_time_s", [](Scene& s) { s.end_time_s = kUnset; },
           {"end_time_s", "(unset)", "(0, 100]", "the simulated time span is required"}},
          // Its range follows from the melt and the bubble: p_0 + 2 sigma / R0.
          {"melt", [](Scene& s) { s.melt.vapour_pressure_pa = 3e5; },
           {"melt.vapour_pressure_pa", "300000", "[0, 273325) (below p_0 + 2 sigma / R0)",
            "the gas pressure at rest must stay positive"}},
          // Its range follows from the melt's sound speed.
          {"bubbles", [](Scene& s) { s.bubbles.initial_wall_velocity_m_s = -5000; },
           {"bubbles.initial_wall_velocity_m_s", "-5000", "[-4600, 4600]", "|dR/dt| below the sound speed"}},
          {"drive", [](Scene& s) { s.drive.static_pressure_pa = -2e5; },
           {"drive.static_pressure_pa", "-200000", "[-101325, 1000000000]",
            "ambient plus static pressure must not be negative"}},
          {"drive.table",
           [](Scene& s) {
             s.drive.waveform = W::kTable;
             s.drive.table.time_s = {0.0, 2e-5, 1e-5};
             s.drive.table.pressure_pa = {0.0, 1e5, 0.0};
           },
           {"drive.table.time_s[2]", "1e-05", "> 2e-05", "times must be finite and strictly increasing"}},
          {"numerics.bubble", [](Scene& s) { s.numerics.bubble.relative_tolerance = 0.1; },
           {"numerics.bubble.relative_tolerance", "0.1", "[1e-14, 0.01]", ""}},
          // Its range follows from min_step_s.
          {"numerics.bubble.max_step_s", [](Scene& s) { s.numerics.bubble.max_step_s = 1e-22; },
           {"numerics.bubble.max_step_s", "1e-22", "(1e-22, 1]", "must exceed min_step_s"}},
          {"outputs", [](Scene& s) { s.outputs.samples_per_period = 1; },
           {"outputs.samples_per_period", "1", "[2, 100000]", ""}},
      });
}

TEST(Validation, CrucibleSectionsNameTheFieldTheValueAndTheRange) {
  expect_exactly_one_violation(
      crucible_scene(),
      {
          {"crucible", [](Scene& s) { s.crucible.liquid_height_m = 20; },
           {"crucible.liquid_height_m", "20", "(0, 10]", ""}},
          // Its range follows from the crucible.
          {"sonotrode", [](Scene& s) { s.sonotrode.tip_radius_m = 0.06; },
           {"sonotrode.tip_radius_m", "0.06", "[0, 0.06)", "inside the crucible (crucible.radius_m)"}},
          {"numerics.acoustic", [](Scene& s) { s.numerics.acoustic.spatial_order = 3; },
           {"numerics.acoustic.spatial_order", "3", "one of [2, 4, 6]", ""}},
          // Its range follows from the crucible: above the free surface.
          {"outputs.probes", [](Scene& s) { s.outputs.probes = {{"above", 0.03, 0.01}}; },
           {"outputs.probes[0].z_m", "0.01", "[-0.175, 0]",
            "in the melt: between -liquid_height_m and the free surface at 0"}},
      });
}

TEST(Validation, ParticleSectionsNameTheFieldTheValueAndTheRange) {
  expect_exactly_one_violation(
      pulse_scene(),
      {
          {"particles", [](Scene& s) { s.particles.poisson_ratio = 0.5; },
           {"particles.poisson_ratio", "0.5", "[0, 0.499]", ""}},
          {"clusters", [](Scene& s) { s.clusters.packing = "hcp"; },
           {"clusters.packing", "hcp", "one of [fcc, random]", "unknown packing"}},
          {"pulse", [](Scene& s) { s.pulse.constant_velocity_m_s = 2e4; },
           {"pulse.constant_velocity_m_s", "20000", "[-10000, 10000]", ""}},
          // The optional acceleration column: one per point, within range.
          {"pulse.table.acceleration_m_s2 (length)",
           [](Scene& s) {
             s.pulse.signal = Pulse::Signal::kTable;
             s.pulse.table_time_s = {0.0, 5e-7};
             s.pulse.table_velocity_m_s = {0.0, 10.0};
             s.pulse.table_acceleration_m_s2 = {2e7};
           },
           {"pulse.table.acceleration_m_s2", "1 values", "none, or 2 values (one per time_s)", "equal lengths"}},
          {"pulse.table.acceleration_m_s2 (range)",
           [](Scene& s) {
             s.pulse.signal = Pulse::Signal::kTable;
             s.pulse.table_time_s = {0.0, 5e-7};
             s.pulse.table_velocity_m_s = {0.0, 10.0};
             s.pulse.table_acceleration_m_s2 = {2e7, -3e13};
           },
           {"pulse.table.acceleration_m_s2[1]", "-30000000000000", "[-1e+13, 1e+13]",
            "the mean dU/dt over [time_s[i], time_s[i+1])"}},
          {"numerics.dem", [](Scene& s) { s.numerics.dem.skin_fraction = 0; },
           {"numerics.dem.skin_fraction", "0", "(0, 2]", ""}},
          // Its range follows from end_time_s.
          {"outputs.snapshot_times_s", [](Scene& s) { s.outputs.snapshot_times_s = {0.0, 2e-6}; },
           {"outputs.snapshot_times_s[1]", "2e-06", "[0, 1e-06], increasing", ""}},
      });
}

// With normal_contact = auto the plan resolves JKR or DMT from the
// particles before their fields are range-checked: a particle that cannot
// form a contact pair must give the field's violation, not an exception out
// of validation (the server answered it INTERNAL, naming no field; found by
// tests/fuzz/fuzz_scene.cpp, regression input
// tests/fuzz/corpus/auto-contact-zero-radius.json).
TEST(Validation, WithAutoNormalContactAParticleThatFormsNoPairIsReportedByItsField) {
  Scene base = pulse_scene();
  base.effects.normal_contact = "auto";
  expect_exactly_one_violation(
      base, {
                {"radius 0", [](Scene& s) { s.particles.radius_m = 0; },
                 {"particles.radius_m", "0", "[1e-09, 0.01]", ""}},
                {"radius inf", [](Scene& s) { s.particles.radius_m = INFINITY; },
                 {"particles.radius_m", "inf", "[1e-09, 0.01]", ""}},
                {"density 0", [](Scene& s) { s.particles.density_kg_m3 = 0; },
                 {"particles.density_kg_m3", "0", "[100, 30000]", ""}},
                {"modulus 0", [](Scene& s) { s.particles.youngs_modulus_pa = 0; },
                 {"particles.youngs_modulus_pa", "0", "[1000000, 10000000000000]", ""}},
                {"poisson 0.7", [](Scene& s) { s.particles.poisson_ratio = 0.7; },
                 {"particles.poisson_ratio", "0.7", "[0, 0.499]", ""}},
                {"surface energy -1", [](Scene& s) { s.particles.surface_energy_j_m2 = -1; },
                 {"particles.surface_energy_j_m2", "-1", "[0, 100]", ""}},
                {"friction NaN", [](Scene& s) { s.particles.friction_coefficient = NAN; },
                 {"particles.friction_coefficient", "nan", "[0, 10]", ""}},
            });
}

TEST(Validation, EveryProblemIsReportedInOneRound) {
  // Two sections wrong at once: both are reported, in the order validate()
  // checks them (the bubble's fields before its numerics).
  Scene s = single_bubble_scene();
  s.numerics.bubble.relative_tolerance = 0.1;
  s.bubbles.initial_wall_velocity_m_s = -5000;
  const FieldViolations problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 2u) << describe(problems);
  EXPECT_EQ(problems[0].field, "bubbles.initial_wall_velocity_m_s");
  EXPECT_EQ(problems[1].field, "numerics.bubble.relative_tolerance");
}

TEST(ResolveDefaults, MaxBubbleStepIsATwentiethOfTheShortestPeriod) {
  // A 10 um bubble rings at ~320 kHz, faster than the 17.7 kHz drive: its
  // own period sets the step, and the sample interval (40 per period).
  Scene small = single_bubble_scene();
  const double t0 = natural_period_s(small);
  ASSERT_LT(t0, 1 / 17.7e3);
  resolve_defaults(small);
  // 1e-12: the solver computes the same closed form in another order.
  EXPECT_NEAR(small.numerics.bubble.max_step_s / (t0 / 20), 1.0, 1e-12);
  EXPECT_NEAR(small.outputs.sample_interval_s / (t0 / 40), 1.0, 1e-12);
  EXPECT_TRUE(prepare_scene(small).empty());

  // A 1 mm bubble rings at ~3 kHz: now the drive's period is the shorter.
  Scene large = single_bubble_scene();
  large.bubbles.equilibrium_radius_m = 1e-3;
  ASSERT_GT(natural_period_s(large), 1 / 17.7e3);
  resolve_defaults(large);
  EXPECT_DOUBLE_EQ(large.numerics.bubble.max_step_s, 1 / 17.7e3 / 20);
  EXPECT_DOUBLE_EQ(large.outputs.sample_interval_s, 1 / 17.7e3 / 40);

  // With the acoustic stage the bubbles hear the sonotrode, not the drive.
  Scene crucible = crucible_scene();
  crucible.effects.bubbles = "rayleigh_plesset";
  crucible.bubbles.equilibrium_radius_m = 1e-3;
  crucible.sonotrode.frequency_hz = 20e3;
  crucible.drive.harmonic.frequency_hz = 1e6;  // ignored: no prescribed drive here
  ASSERT_GT(natural_period_s(crucible), 1 / 20e3);
  resolve_defaults(crucible);
  EXPECT_DOUBLE_EQ(crucible.numerics.bubble.max_step_s, 1 / 20e3 / 20);
}

TEST(ResolveDefaults, CopiesTheRadiiAndSplitsTheRunIntoDemSamples) {
  Scene s = pulse_scene();
  s.bubbles.equilibrium_radius_m = 20e-6;
  s.particles.radius_m = 4e-6;
  s.particles.explicit_particles.resize(2);
  s.particles.explicit_particles[1].radius_m = 3e-6;  // given: kept
  resolve_defaults(s);
  EXPECT_EQ(s.bubbles.initial_radius_m, 20e-6);
  EXPECT_EQ(s.pulse.bubble_radius_m, 20e-6);
  EXPECT_EQ(s.particles.explicit_particles[0].radius_m, 4e-6);
  EXPECT_EQ(s.particles.explicit_particles[1].radius_m, 3e-6);
  EXPECT_DOUBLE_EQ(s.outputs.dem_sample_interval_s, 1e-6 / 400);
}

TEST(ResolveDefaults, KeepsTheValuesTheSceneGives) {
  Scene s = single_bubble_scene();
  s.bubbles.initial_radius_m = 12e-6;
  s.numerics.bubble.max_step_s = 1e-7;
  s.outputs.sample_interval_s = 1e-6;
  s.outputs.dem_sample_interval_s = 1e-5;
  s.pulse.bubble_radius_m = 30e-6;
  resolve_defaults(s);
  EXPECT_EQ(s.bubbles.initial_radius_m, 12e-6);
  EXPECT_EQ(s.numerics.bubble.max_step_s, 1e-7);
  EXPECT_EQ(s.outputs.sample_interval_s, 1e-6);
  EXPECT_EQ(s.outputs.dem_sample_interval_s, 1e-5);
  EXPECT_EQ(s.pulse.bubble_radius_m, 30e-6);
}

TEST(ResolveDefaults, ADefaultWhoseInputsAreInvalidStaysUnsetAndOnlyTheInputsAreReported) {
  // Neither the bubble nor the drive has a period: the maximum step and
  // the sample interval stay unset, and validation names the two inputs,
  // not the fields derived from them.
  Scene s = single_bubble_scene();
  s.bubbles.equilibrium_radius_m = -1;
  s.drive.harmonic.frequency_hz = 0;
  resolve_defaults(s);
  EXPECT_TRUE(std::isnan(s.numerics.bubble.max_step_s));
  EXPECT_TRUE(std::isnan(s.outputs.sample_interval_s));
  const FieldViolations problems = validate(s);
  ASSERT_EQ(problems.size(), 2u) << describe(problems);
  EXPECT_EQ(problems[0].field, "bubbles.equilibrium_radius_m");
  EXPECT_EQ(problems[0].value, "-1");
  EXPECT_EQ(problems[0].valid_range, "[1e-09, 0.01]");
  EXPECT_EQ(problems[1].field, "drive.harmonic.frequency_hz");
  EXPECT_EQ(problems[1].value, "0");
  EXPECT_EQ(problems[1].valid_range, "(0, 1000000000]");
}

TEST(ResolveDefaults, WithNoPeriodToDeriveFromTheDerivedFieldsAreReportedUnset) {
  // Valid inputs and still no period: a table drive has none, and a bubble
  // whose vapour nearly balances the gas has no restoring force
  // (3 kappa p_g0 < 2 sigma / R0). Nothing else explains the missing
  // defaults, so they are named themselves.
  Scene s = single_bubble_scene();
  s.drive.waveform = PressureDrive::Waveform::kTable;
  s.drive.table.time_s = {0.0, 1e-4};
  s.drive.table.pressure_pa = {0.0, 0.0};
  s.melt.vapour_pressure_pa = 0.99 * (s.melt.ambient_pressure_pa + 2 * s.melt.surface_tension_n_m / 10e-6);
  const FieldViolations problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 2u) << describe(problems);
  EXPECT_EQ(problems[0].field, "numerics.bubble.max_step_s");
  EXPECT_EQ(problems[0].value, "(unset)");
  EXPECT_EQ(problems[0].valid_range, "> min_step_s");
  EXPECT_EQ(problems[0].description, "no default can be derived from the bubble and drive fields");
  EXPECT_EQ(problems[1].field, "outputs.sample_interval_s");
  EXPECT_EQ(problems[1].value, "(unset)");
  EXPECT_EQ(problems[1].valid_range, "> 0");
}

}  // namespace
}  // namespace sonodem
