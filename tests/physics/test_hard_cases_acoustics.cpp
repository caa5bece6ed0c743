// Hard cases of the acoustic stage (docs/physics.md section 2), issue 6: the
// time step just under and just over the stability limit, grid-scale
// waves, a high void fraction, strong nonlinearity, and a bubble field that
// fails in the run. Each test asserts something that can fail: a bounded
// energy, a refusal naming the field and its range, or a clear SolverError
// naming the simulated time with the earlier samples kept.
//
// Every tolerance is stated next to its check with its reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "acoustic/acoustic_settings.hpp"
#include "acoustic/acoustic_solver.hpp"
#include "acoustic/stability.hpp"
#include "plan/acoustic_settings_for.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "support/describe_violations.hpp"
#include "support/memory_sink.hpp"
#include "support/scene_run.hpp"

namespace sonodem {
namespace {

using test_support::describe;
using test_support::expect_clear_solver_error;
using test_support::MemorySink;
using test_support::run_scene;
constexpr double kPi = std::numbers::pi;

constexpr double kRho = 2375.0, kC = 4600.0;

acoustic::AcousticSettings small_crucible(double courant_fraction, int order, acoustic::TimeScheme scheme) {
  acoustic::AcousticSettings s;
  s.radius_m = 0.06;
  s.height_m = 0.175;
  s.radial_cells = 24;  // 2.5 mm
  s.axial_cells = 70;
  s.order = order;
  s.time_scheme = scheme;
  s.medium.density_kg_m3 = kRho;
  s.medium.sound_speed_m_s = kC;
  s.sonotrode.tip_radius_m = 0.01;  // the body (at rest): axis, walls and corner in play
  s.sonotrode.immersion_depth_m = 0.02;
  s.sonotrode.amplitude_m = 0.0;
  s.time_step_s = courant_fraction * acoustic::max_stable_time_step_s(s);
  return s;
}

Scene acoustic_scene(double end_time_s) {
  Scene s;
  s.name = "hard-acoustic";
  s.end_time_s = end_time_s;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "off";
  s.numerics.acoustic.grid_spacing_m = 2.5e-3;
  return s;
}

TEST(HardCasesAcoustics, TimeStepAtNinetyNinePercentOfTheLimitStaysBounded) {
  // Random noise (energy in every grid mode, the fastest included) on the
  // crucible with the sonotrode body, 5000 steps at 0.99 of the derived limit.
  for (auto scheme : {acoustic::TimeScheme::leapfrog, acoustic::TimeScheme::rk4}) {
    const std::string label(acoustic::time_scheme_name(scheme));
    acoustic::AcousticSolver solver(small_crucible(0.99, 6, scheme));
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> noise(-1.0, 1.0);
    solver.set_state([&](double, double) { return noise(rng); });
    const double e0 = solver.acoustic_energy_j();
    double e_max = e0;
    for (int step = 1; step <= 5000; ++step) {
      solver.step();
      if (step % 50 == 0) e_max = std::max(e_max, solver.acoustic_energy_j());
    }
    ASSERT_TRUE(solver.all_finite()) << label;
    std::printf("  %s at 0.99: max E / E0 = %.4f over 5000 steps\n", label.c_str(), e_max / e0);
    // Leapfrog conserves a modified energy; near the limit the plain
    // functional of grid-scale noise can swing by O(1) (measured: it never
    // rose above E0 here, pressure noise at rest; with velocity noise too
    // the stability test sees ~1.4): bound 2 (an instability passes 1e6
    // within ~50 steps, see the 1.01 case). RK4 only dissipates: never
    // above E0 (1e-12, rounding).
    if (scheme == acoustic::TimeScheme::leapfrog) EXPECT_LT(e_max / e0, 2.0) << label;
    else EXPECT_LE(e_max / e0, 1.0 + 1e-12) << label;
  }
}

TEST(HardCasesAcoustics, TimeStepAtHundredAndOnePercentIsRefusedOrGrows) {
  // What the code does at 1.01 of the limit: (1) a scene's courant_fraction
  // above 1 is refused by validation naming the field and its range;
  // (2) an explicit time_step_s above the limit is refused with the largest
  // allowed step; (3) run_simulation on such a scene throws
  // std::invalid_argument naming the field; (4) the solver refuses it too,
  // and built unchecked it does blow up (the limit is real).
  Scene s = acoustic_scene(1e-4);
  s.numerics.acoustic.courant_fraction = 1.01;
  const auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].field, "numerics.acoustic.courant_fraction");
  EXPECT_EQ(problems[0].value, "1.01");
  EXPECT_EQ(problems[0].valid_range, "(0, 1]");
  MemorySink unused;
  RunControl control;
  try {
    run_simulation(s, unused, control);
    ADD_FAILURE() << "run_simulation accepted courant_fraction = 1.01";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("numerics.acoustic.courant_fraction = 1.01"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(unused.begun());  // refused before anything ran

  Scene explicit_step = acoustic_scene(1e-4);
  const double limit = acoustic::max_stable_time_step_s(acoustic_settings_for(explicit_step));
  explicit_step.numerics.acoustic.time_step_s = 1.01 * limit;
  const auto step_problems = prepare_scene(explicit_step);
  ASSERT_EQ(step_problems.size(), 1u) << describe(step_problems);
  EXPECT_EQ(step_problems[0].field, "numerics.acoustic.time_step_s");
  char expected[32];
  std::snprintf(expected, sizeof expected, "%.6g", limit);
  EXPECT_NE(step_problems[0].valid_range.find(expected), std::string::npos) << step_problems[0].valid_range;
  Scene at_99 = acoustic_scene(1e-4);
  at_99.numerics.acoustic.courant_fraction = 0.99;
  EXPECT_TRUE(prepare_scene(at_99).empty()) << describe(prepare_scene(at_99));

  auto settings = small_crucible(1.01, 6, acoustic::TimeScheme::leapfrog);
  EXPECT_THROW(acoustic::AcousticSolver{settings}, std::invalid_argument);
  settings.check_stability = false;
  acoustic::AcousticSolver unchecked(settings);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  unchecked.set_state([&](double, double) { return noise(rng); });
  const double e0 = unchecked.acoustic_energy_j();
  int blew_up_at = -1;
  // The fastest mode grows ~1.15x per step at 1.01 (leapfrog): 1e6 within
  // ~100 steps of its emergence from the noise; 2000 leaves margin.
  for (int step = 1; step <= 2000 && blew_up_at < 0; ++step) {
    unchecked.step();
    if (step % 10 == 0 && !(unchecked.acoustic_energy_j() < 1e6 * e0)) blew_up_at = step;
  }
  std::printf("  unchecked leapfrog at 1.01: energy past 1e6 E0 at step %d\n", blew_up_at);
  EXPECT_GT(blew_up_at, 0);
}

TEST(HardCasesAcoustics, GridScaleWavesStayBounded) {
  // The Nyquist checkerboard p = (-1)^(i + k), the fastest and most
  // dispersive mode of the grid, with the sonotrode body (its mirrors see
  // the worst gradients), at 0.9 of the limit, every order and scheme.
  for (auto scheme : {acoustic::TimeScheme::leapfrog, acoustic::TimeScheme::rk4}) {
    for (int order : {2, 4, 6}) {
      const std::string label = std::string(acoustic::time_scheme_name(scheme)) + " order " + std::to_string(order);
      acoustic::AcousticSolver solver(small_crucible(0.9, order, scheme));
      const double dr = solver.dr_m(), dz = solver.dz_m(), h = 0.175;
      solver.set_state([&](double r, double z) {
        const int i = static_cast<int>(std::floor(r / dr)), k = static_cast<int>(std::floor((z + h) / dz));
        return (i + k) % 2 == 0 ? 1.0 : -1.0;
      });
      const double e0 = solver.acoustic_energy_j();
      double e_max = e0, p_max = 0;
      for (int step = 1; step <= 3000; ++step) {
        solver.step();
        if (step % 25 == 0) e_max = std::max(e_max, solver.acoustic_energy_j());
      }
      ASSERT_TRUE(solver.all_finite()) << label;
      for (int index : solver.fluid_cells()) p_max = std::max(p_max, std::abs(std::as_const(solver).pressure()[index]));
      std::printf("  %s: max E / E0 %.4f, final max |p| %.3f\n", label.c_str(), e_max / e0, p_max);
      // Leapfrog: the plain energy of the fastest mode swings by
      // 1 / (1 - (y / 2)^2) at most, y = w dt <= 0.9 x 2: 5.3 (bound 6;
      // measured: never above E0). RK4: never above E0 (rounding 1e-12; it
      // damps this mode by ~2x per step). |p| may exceed its start value 1
      // where the energy gathers in the small cells next to the axis (1/24
      // of the mean volume): measured 4.1 (order 2); bound 10, where an
      // instability passes 1e3 within tens of steps.
      if (scheme == acoustic::TimeScheme::leapfrog) EXPECT_LT(e_max / e0, 6.0) << label;
      else EXPECT_LE(e_max / e0, 1.0 + 1e-12) << label;
      EXPECT_LT(p_max, 10.0) << label;
    }
  }
}

TEST(HardCasesAcoustics, HighVoidFractionBubbleFieldStaysFiniteOrFailsClearly) {
  // A bubble in every cell at void fractions 1e-2 and 0.1 (the validation's
  // limit), driven by the tip at 1 um for one period: finite, positive
  // radii, every probe sample there, or a SolverError that says when.
  // Above the limit, and at the old limit of number_density_per_m3 alone
  // (1e18 /m3 with R0 = 10 um: phi = 4e3, more gas than melt, which was
  // accepted and crawled: no progress in 15 s, a stop unanswered 45 s
  // later), validation refuses it naming bubbles.number_density_per_m3.
  const double r0 = 10e-6, bubble_volume = 4.0 / 3.0 * kPi * r0 * r0 * r0;
  auto scene_at = [&](double n0) {
    Scene s = acoustic_scene(1.0 / 17.7e3);
    s.effects.bubbles = "rayleigh_plesset";
    s.bubbles.number_density_per_m3 = n0;
    s.sonotrode.amplitude_m = 1e-6;
    s.numerics.acoustic.grid_spacing_m = 5e-3;
    s.outputs.probes = {{"under_tip", 0.001, -0.03}, {"wall", 0.059, -0.1}};
    return s;
  };
  for (double phi : {1e-2, 0.1}) {
    Scene s = scene_at(phi / bubble_volume * (1 - 1e-12));
    const std::string label = "phi " + std::to_string(phi);
    ASSERT_TRUE(prepare_scene(s).empty()) << label << ": " << describe(prepare_scene(s));
    const auto r = run_scene(s, 2);
    EXPECT_EQ(r->sink.non_finite_values(), 0u) << label;
    for (const char* probe : {"under_tip", "wall"}) {
      for (double radius : r->sink.values(std::string(probe) + "/radius")) ASSERT_GT(radius, 0.0) << label;
    }
    double p_max = 0;
    for (double p : r->sink.values("under_tip/pressure")) p_max = std::max(p_max, std::abs(p));
    std::printf("  %s: %s, %zu samples, max |p| under the tip %.3g Pa, %.3g bubble sub-steps, %.3f s\n",
                label.c_str(), r->error ? r->error->c_str() : "completed", r->sink.values("under_tip/pressure").size(),
                p_max, r->report.summary.count("bubbles.substeps") ? r->report.summary.at("bubbles.substeps") : 0.0,
                r->wall_s);
    if (r->error) {
      expect_clear_solver_error(*r, s.end_time_s, label);
    } else {
      EXPECT_EQ(r->sink.values("under_tip/pressure").size(), 41u) << label;  // 40 per period + 1
      EXPECT_GT(p_max, 0.0) << label;
    }
    EXPECT_LT(r->wall_s, 10.0) << label;
  }
  for (double n0 : {0.1 / bubble_volume * (1 + 1e-9), 1e18}) {
    Scene s = scene_at(n0);
    const auto problems = prepare_scene(s);
    ASSERT_EQ(problems.size(), 1u) << describe(problems);
    EXPECT_EQ(problems[0].field, "bubbles.number_density_per_m3");
    EXPECT_NE(problems[0].description.find("void fraction"), std::string::npos) << problems[0].description;
    std::printf("  n0 = %g: refused: %s (valid %s): %s\n", n0, problems[0].value.c_str(),
                problems[0].valid_range.c_str(), problems[0].description.c_str());
  }
}

TEST(HardCasesAcoustics, StrongNonlinearityStaysFiniteOrFailsWithTheSimTime) {
  // The nonlinear effect at the largest tip amplitude the validation allows
  // (1 mm at 17.7 kHz: V0 = 111 m/s, rho c V0 = 1.2 GPa, acoustic Mach
  // 0.024): shocks form within a few wavelengths and the non-dissipative
  // scheme has nothing to absorb them. Either finite, or a SolverError with
  // the simulated time, and the samples before it readable.
  Scene s = acoustic_scene(10.0 / 17.7e3);
  s.effects.acoustic = "nonlinear";
  s.sonotrode.amplitude_m = 1e-3;
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.outputs.probes = {{"under_tip", 0.001, -0.03}};
  ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
  const auto r = run_scene(s);
  EXPECT_EQ(r->sink.non_finite_values(), 0u);
  const auto& p = r->sink.values("under_tip/pressure");
  double p_max = 0;
  for (double v : p) p_max = std::max(p_max, std::abs(v));
  std::printf("  nonlinear, 1 mm tip: %s, %zu samples, max |p| %.3g Pa, %.3f s\n",
              r->error ? r->error->c_str() : "completed", p.size(), p_max, r->wall_s);
  if (r->error) {
    expect_clear_solver_error(*r, s.end_time_s, "nonlinear");
    EXPECT_GT(r->error_time_s, 0.0);
    // The probe samples taken before the failure reached the sink.
    ASSERT_FALSE(p.empty());
    EXPECT_LE(r->sink.times("under_tip/pressure").back(), r->error_time_s);
  } else {
    EXPECT_EQ(p.size(), 401u);  // 10 periods x 40 + 1
  }
  EXPECT_LT(r->wall_s, 10.0);
}

TEST(HardCasesAcoustics, AFailingBubbleFieldStopsWithTheSimTimeAndKeepsEarlierSamples) {
  // A scene that passes validation and fails in the run: the step floor
  // min_step_s = 1e-9 s (the largest allowed) cannot follow the collapses
  // the 5 um tip drives under itself (at about 20 us). The SolverError
  // names the cell, the simulated time and the floor; the probe samples
  // taken before it reach the sink (the run's partial results), none after.
  Scene s = acoustic_scene(1e-4);
  s.effects.bubbles = "rayleigh_plesset";
  s.sonotrode.amplitude_m = 5e-6;
  s.numerics.acoustic.grid_spacing_m = 5e-3;
  s.numerics.bubble.min_step_s = 1e-9;
  s.numerics.bubble.initial_step_s = 1e-9;
  s.outputs.probes = {{"under_tip", 0.001, -0.03}};
  ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
  const auto r = run_scene(s);
  ASSERT_TRUE(r->error) << "expected the step floor to stop the run";
  std::printf("  %s\n", r->error->c_str());
  expect_clear_solver_error(*r, s.end_time_s, "step floor");
  EXPECT_GT(r->error_time_s, 0.0);
  EXPECT_NE(r->error->find("min_step_s"), std::string::npos) << *r->error;
  EXPECT_NE(r->error->find("cell "), std::string::npos) << *r->error;
  EXPECT_EQ(r->sink.non_finite_values(), 0u);
  // 40 samples per period of 56.5 us: about 14 before a failure at 20 us.
  const auto& t = r->sink.times("under_tip/pressure");
  ASSERT_GE(t.size(), 2u) << "the samples before the failure were lost";
  EXPECT_LE(t.back(), r->error_time_s);
  EXPECT_EQ(r->sink.values("under_tip/radius").size(), t.size());
}

}  // namespace
}  // namespace sonodem
