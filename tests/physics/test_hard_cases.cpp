// Issue 6: the hard cases stay stable. Each test drives one solver into a
// regime where explicit schemes and stiff ODEs usually break (violent
// collapses, the Blake threshold, R -> 0, chaos, the Courant limit,
// grid-scale waves, high void fraction, strong nonlinearity, stiff and
// adhesive contacts, many contacts, long runs, contacts that toggle) and
// asserts something that can fail: finite values, an invariant within a
// stated bound (energy, momentum, gas content, positive radius), or a clear
// refusal / SolverError naming the field or the simulated time.
//
// References are written out here (Blake threshold, Rayleigh growth speed,
// Hertz maximum overlap, the JKR potential in closed form), not taken from
// the solver. Every tolerance is stated next to its check with its reason.
// The whole file runs in a few seconds in Release on one core.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "acoustic/acoustic_settings.hpp"
#include "acoustic/acoustic_solver.hpp"
#include "acoustic/stability.hpp"
#include "acoustic_stage/acoustic_stage.hpp"
#include "analysis/hertz_impact.hpp"
#include "plan/acoustic_settings_for.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/contact/contact_laws.hpp"
#include "dem/contact/pair_properties.hpp"
#include "dem/dem_system.hpp"
#include "run/simulation.hpp"
#include "core/solver_error.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

using test_support::MemorySink;
constexpr double kPi = std::numbers::pi;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string describe(const FieldViolations& v) {
  std::string out;
  for (const auto& f : v) out += f.field + " = " + f.value + " (valid " + f.valid_range + "); ";
  return out;
}

// ---------------------------------------------------------------------------
// Scenes through the public path: prepare_scene() then run_simulation(),
// catching the SolverError the run may end with.

struct SceneRun {
  MemorySink sink;
  RunReport report;
  std::optional<std::string> error;  // SolverError message
  double error_time_s = 0.0;
  double wall_s = 0.0;
};

std::unique_ptr<SceneRun> run_scene(const Scene& scene, int threads = 1) {
  auto out = std::make_unique<SceneRun>();
  RunControl control;
  control.threads = threads;
  const auto start = Clock::now();
  try {
    out->report = run_simulation(scene, out->sink, control);
  } catch (const SolverError& e) {
    out->error = e.what();
    out->error_time_s = e.sim_time_s();
    out->report = out->sink.final_report();  // what the run reported with the error
  }
  out->wall_s = seconds_since(start);
  return out;
}

// A SolverError must say when (the simulated time, "t = ..."), the sink must
// have been finished with that error (partial results stay readable), and
// the time must lie inside the run.
void expect_clear_solver_error(const SceneRun& r, double end_time_s, const std::string& label) {
  ASSERT_TRUE(r.error) << label;
  EXPECT_NE(r.error->find("t = "), std::string::npos) << label << ": " << *r.error;
  EXPECT_GE(r.error_time_s, 0.0) << label;
  EXPECT_LE(r.error_time_s, end_time_s * (1 + 1e-12)) << label;
  EXPECT_TRUE(r.sink.finished()) << label;
  EXPECT_EQ(r.sink.error(), *r.error) << label;
}

// ---------------------------------------------------------------------------
// Bubbles (single-bubble stage, PHYSICS.md section 3).

// Liquid Al of PHYSICS.md section 1 (the scene defaults), written out.
struct Liquid {
  double rho = 2375.0, c = 4600.0, mu = 1.0e-3, sigma = 0.860, p0 = 101325.0, kappa = 1.4;
  double p_g0(double r0) const { return p0 + 2.0 * sigma / r0; }
  // Liquid pressure at the wall of a bubble at rest with radius R (gas + no
  // vapour - Laplace), the quasi-static balance against p0 - tension.
  double wall_pressure_at_rest(double r0, double r) const {
    return p_g0(r0) * std::pow(r0 / r, 3.0 * kappa) - 2.0 * sigma / r;
  }
  // Blake: the rest balance f(R) = p0 - A has a solution only while A is
  // below p0 - min f; min f at R_c^(3 kappa - 1) = 3 kappa p_g0 R0^(3 kappa) / (2 sigma).
  double critical_radius(double r0) const {
    return std::pow(3.0 * kappa * p_g0(r0) * std::pow(r0, 3.0 * kappa) / (2.0 * sigma),
                    1.0 / (3.0 * kappa - 1.0));
  }
  double blake_threshold(double r0) const {
    return p0 - wall_pressure_at_rest(r0, critical_radius(r0));
  }
};

Scene bubble_scene(const std::string& model, double r0, double end_time_s) {
  Scene s;
  s.name = "hard-bubble";
  s.end_time_s = end_time_s;
  s.effects.bubbles = model;
  s.bubbles.equilibrium_radius_m = r0;
  return s;
}

void set_harmonic(Scene& s, double amplitude_pa, double frequency_hz) {
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = amplitude_pa;
  s.drive.harmonic.frequency_hz = frequency_hz;
}

// Finite, positive radius, and the stored gas pressure obeys the polytropic
// law of the bubble's fixed gas content: p_gas R^(3 kappa) = p_g0 R0^(3 kappa)
// in every sample (the model has no gas diffusion, so this is the gas mass
// invariant). Rounding of two pow() calls: 1e-12 relative.
void expect_clean_bubble_samples(const SceneRun& r, double r0, const std::string& label) {
  const Liquid l;
  EXPECT_EQ(r.sink.non_finite_values(), 0u) << label;
  const auto& radius = r.sink.values("bubble/radius");
  const auto& gas = r.sink.values("bubble/gas_pressure");
  ASSERT_EQ(radius.size(), gas.size()) << label;
  ASSERT_FALSE(radius.empty()) << label;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    ASSERT_TRUE(std::isfinite(radius[i]) && radius[i] > 0.0) << label << " sample " << i;
    const double content = gas[i] * std::pow(radius[i] / r0, 3.0 * l.kappa);
    ASSERT_NEAR(content / l.p_g0(r0), 1.0, 1e-12) << label << " sample " << i;
  }
  if (r.report.summary.count("bubble.radius_min_m")) {
    EXPECT_GT(r.report.summary.at("bubble.radius_min_m"), 0.0) << label;
  }
}

TEST(HardCasesBubbles, ViolentInertialCollapseStaysFinite) {
  // R0 = 1 um at 2 MPa and 17.7 kHz: the bubble grows to ~600 R0 in the
  // rarefaction and collapses with |dR/dt| far above the sound speed
  // (measured: RP reaches 3.6e10 m/s at R = 3e-4 R0 and stops at its step
  // floor; KM completes, its wall at Mach ~40). Either the run completes
  // with finite, positive R, or it stops with a SolverError that says when,
  // after writing the samples before it.
  const double r0 = 1e-6, f = 17.7e3, end = 3.0 / f;
  double speed[2] = {0, 0};
  int m = 0;
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    Scene s = bubble_scene(model, r0, end);
    set_harmonic(s, 2e6, f);
    s.outputs.sample_interval_s = 1.0 / (40.0 * f);  // the collapses are in the summary, not the samples
    ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
    const auto r = run_scene(s);
    const std::string label = model;
    expect_clean_bubble_samples(*r, r0, label);
    const auto& summary = r->report.summary;
    ASSERT_TRUE(summary.count("bubble.radius_min_m")) << label;  // the summary is there however it ended
    std::printf("  %s at 2 MPa: %s, R %.3g..%.3g m, max |dR/dt| %.3g m/s, %.3f s\n", model,
                r->error ? r->error->c_str() : "completed", summary.at("bubble.radius_min_m"),
                summary.at("bubble.radius_max_m"), summary.at("bubble.wall_velocity_max_abs_m_s"), r->wall_s);
    // It was violent either way: grew beyond 10 R0 and collapsed below R0 / 2.
    EXPECT_GT(summary.at("bubble.radius_max_m"), 10.0 * r0) << label;
    EXPECT_LT(summary.at("bubble.radius_min_m"), 0.5 * r0) << label;
    if (r->error) {
      expect_clear_solver_error(*r, end, label);
      // The samples before the failure are kept, none after it.
      ASSERT_FALSE(r->sink.times("bubble/radius").empty()) << label;
      EXPECT_LE(r->sink.times("bubble/radius").back(), r->error_time_s) << label;
    } else {
      EXPECT_EQ(r->sink.times("bubble/radius").back(), end) << label;
    }
    speed[m] = summary.at("bubble.wall_velocity_max_abs_m_s");  // up to the end or the failure
    EXPECT_LT(r->wall_s, 5.0) << label;  // never a hang
    ++m;
  }
  // Compressibility limits the collapse: KM's peak wall speed stays below
  // RP's (by five orders of magnitude here; asserted only as "below").
  EXPECT_LT(speed[1], speed[0]);
}

// A tension ramped up slowly (a table drive, 30 natural periods) and then
// held: below the Blake threshold the bubble settles at the quasi-static
// equilibrium radius, above it grows without bound.
Scene blake_scene(const std::string& model, double tension_pa, double ramp_s, double end_s) {
  Scene s = bubble_scene(model, 10e-6, end_s);
  s.drive.waveform = PressureDrive::Waveform::kTable;
  s.drive.table.time_s = {0.0, ramp_s, end_s};
  s.drive.table.pressure_pa = {0.0, -tension_pa, -tension_pa};  // p < 0: tension
  s.outputs.sample_interval_s = end_s / 2000.0;
  return s;
}

TEST(HardCasesBubbles, BelowTheBlakeThresholdTheOscillationStaysBounded) {
  const Liquid l;
  const double r0 = 10e-6;
  const double blake = l.blake_threshold(r0), r_crit = l.critical_radius(r0);
  // The closed form against a scan of the rest balance f(R) over 1..5 R0:
  // R_c is its minimum (to the scan's 1e-4 R0 resolution) and P_B = p0 -
  // min f (to 1e-6 relative; f is flat there). P_B = 0.1737 MPa, R_c = 18.1 um.
  {
    double f_min = 1e300, r_at_min = 0;
    for (double x = 1.0; x <= 5.0; x += 1e-4) {
      const double f = l.wall_pressure_at_rest(r0, x * r0);
      if (f < f_min) f_min = f, r_at_min = x * r0;
    }
    EXPECT_NEAR(r_at_min, r_crit, 1e-4 * r0);
    EXPECT_NEAR(l.p0 - f_min, blake, 1e-6 * blake);
  }
  const double tension = 0.9 * blake;
  // Quasi-static radius: f(R) = p0 - A on R0 < R < R_c (f decreasing), by bisection.
  double lo = r0, hi = r_crit;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (l.wall_pressure_at_rest(r0, mid) > l.p0 - tension ? lo : hi) = mid;
  }
  const double r_eq = 0.5 * (lo + hi);
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    // Ramp 100 us (32 natural periods), hold 400 us (3.4 viscous decay
    // times 1/b = 119 us).
    Scene s = blake_scene(model, tension, 100e-6, 500e-6);
    ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
    const auto r = run_scene(s);
    ASSERT_FALSE(r->error) << *r->error;
    expect_clean_bubble_samples(*r, r0, model);
    const auto& radius = r->sink.values("bubble/radius");
    const double r_max = r->report.summary.at("bubble.radius_max_m");
    // Mean over the last fifth of the hold.
    double mean = 0;
    const std::size_t from = radius.size() * 4 / 5;
    for (std::size_t i = from; i < radius.size(); ++i) mean += radius[i];
    mean /= static_cast<double>(radius.size() - from);
    std::printf("  %s at 0.9 P_Blake: R_max %.4g um (R_c %.4g um), final mean %.5g um (quasi-static %.5g um)\n",
                model, r_max * 1e6, r_crit * 1e6, mean * 1e6, r_eq * 1e6);
    // Bounded: never past the critical radius, beyond which it would explode.
    EXPECT_LT(r_max, r_crit) << model;
    // Settled at the quasi-static radius: the ramp is 30x slower than the
    // bubble, and what is left of its transient after 3.4 decay times is
    // tiny (KM adds radiation damping only); measured agreement to 5
    // digits, bound 1e-3.
    EXPECT_NEAR(mean / r_eq, 1.0, 1e-3) << model;
  }
}

TEST(HardCasesBubbles, AboveTheBlakeThresholdGrowthIsExplosiveButFinite) {
  const Liquid l;
  const double r0 = 10e-6;
  const double tension = 1.1 * l.blake_threshold(r0);
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    const double end = 400e-6;
    Scene s = blake_scene(model, tension, 100e-6, end);
    ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
    const auto r = run_scene(s);
    expect_clean_bubble_samples(*r, r0, model);
    if (r->error) {  // allowed: a clear SolverError
      expect_clear_solver_error(*r, end, model);
      continue;
    }
    const auto& radius = r->sink.values("bubble/radius");
    const auto& speed = r->sink.values("bubble/wall_velocity");
    // Rayleigh's growth speed under the net tension, with gas and surface
    // tension negligible at R ~ 0.5 mm: R' -> sqrt(2 (A - p0 - 2 sigma / R) / (3 rho)).
    const double r_end = radius.back();
    const double terminal = std::sqrt(2.0 * (tension - l.p0 - 2.0 * l.sigma / r_end) / (3.0 * l.rho));
    std::printf("  %s at 1.1 P_Blake: R(end) %.4g mm, dR/dt(end) %.4g m/s (Rayleigh %.4g m/s), %.3f s\n",
                model, r_end * 1e3, speed.back(), terminal, r->wall_s);
    // Explosive: far past the critical radius (18 um) by the end.
    EXPECT_GT(r_end, 20.0 * l.critical_radius(r0)) << model;
    // Monotone growth after the threshold is passed (no spurious collapse).
    const std::size_t half = radius.size() / 2;
    for (std::size_t i = half + 1; i < radius.size(); ++i) ASSERT_GT(radius[i], radius[i - 1]) << model << " " << i;
    // At the terminal speed: R'^2 approaches it as 1 - (R_s / R)^3 (R_s
    // ~20 um, where the growth took off), KM differs by O(R'/c) = 1e-3;
    // measured 0.3% below (both models). Bound 2%.
    EXPECT_NEAR(speed.back() / terminal, 1.0, 0.02) << model;
  }
}

TEST(HardCasesBubbles, RadiusTendingToZeroStaysPositive) {
  // Two ways to drive R towards 0: (a) a strong inward kick, dR/dt(0) =
  // -0.5 c at R0 = 1 um; (b) the smallest start the validation allows,
  // R(0) = 1e-3 R0, where the gas is at 1e12 x p_g0 and the bubble must
  // bounce out. The integrator only accepts R > 0, so R never reaches 0;
  // the run completes or stops with a clear error.
  const Liquid l;
  const double r0 = 1e-6, end = 2e-6;
  struct Case {
    const char* label;
    double initial_radius, initial_velocity;
  };
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    for (const Case& k : {Case{"inward kick", r0, -0.5 * l.c}, Case{"crushed start", 1e-3 * r0, 0.0}}) {
      const std::string label = std::string(model) + ", " + k.label;
      Scene s = bubble_scene(model, r0, end);
      set_harmonic(s, 0.0, 17.7e3);  // a drive is required; this one is silent
      s.bubbles.initial_radius_m = k.initial_radius;
      s.bubbles.initial_wall_velocity_m_s = k.initial_velocity;
      s.outputs.sample_interval_s = end / 400.0;
      ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
      const auto r = run_scene(s);
      expect_clean_bubble_samples(*r, r0, label);
      std::printf("  %s: %s, R_min %.3g m, R_max %.3g m, max |dR/dt| %.3g m/s, %.3f s\n", label.c_str(),
                  r->error ? r->error->c_str() : "completed", r->report.summary.at("bubble.radius_min_m"),
                  r->report.summary.at("bubble.radius_max_m"), r->report.summary.at("bubble.wall_velocity_max_abs_m_s"),
                  r->wall_s);
      if (r->error) expect_clear_solver_error(*r, end, label);
      // Positive, and it really went small: below a tenth of R0 (the kick)
      // or started at 1e-3 R0.
      EXPECT_GT(r->report.summary.at("bubble.radius_min_m"), 0.0) << label;
      EXPECT_LT(r->report.summary.at("bubble.radius_min_m"), 0.1 * r0) << label;
      EXPECT_LT(r->wall_s, 5.0) << label;
    }
  }
}

TEST(HardCasesBubbles, TwoHundredCyclesOfChaoticOscillationStayBounded) {
  // R0 = 10 um, 200 drive periods in a chaotic regime found by a scan of
  // f / f0 and P / p0 (f0 = 323 kHz): RP at 0.65 f0 and 1.5 p0 (swings to
  // ~5 R0 and collapses to ~0.06 R0, wall Mach up to ~0.5), KM at 0.5 f0
  // and 3.5 p0 (KM's radiation damping makes most drives periodic; both
  // chosen where the scan found chaos also at f (1 +- 1e-3), not in a thin
  // window). Chaos is checked, not assumed: a 1e-9 change of R(0) must grow
  // to more than 1e-4 R0 by the end (measured 0.07 to 2.4 R0 across the
  // scan's neighbours; on a periodic attractor it stays at 1e-9 or below). Required besides: finite, positive, the
  // largest radius below 10 R0, and no secular growth (the largest radius
  // of the last 50 cycles within 0.5x..2x of the first 50 cycles').
  const Liquid l;
  const double r0 = 10e-6;
  const double w0 = std::sqrt((3 * l.kappa * l.p_g0(r0) - 2 * l.sigma / r0) / (l.rho * r0 * r0));
  const double f0 = w0 / (2 * kPi), cycles = 200;
  struct Case {
    const char* model;
    double frequency_ratio, amplitude_p0;
  };
  for (const Case& k : {Case{"rayleigh_plesset", 0.65, 1.5}, Case{"keller_miksis", 0.5, 3.5}}) {
    const double f = k.frequency_ratio * f0, end = cycles / f;
    std::vector<double> final_radius;
    for (double perturbation : {0.0, 1e-9}) {
      Scene s = bubble_scene(k.model, r0, end);
      set_harmonic(s, k.amplitude_p0 * l.p0, f);
      s.bubbles.initial_radius_m = r0 * (1 + perturbation);
      s.outputs.sample_interval_s = 1.0 / (40.0 * f);
      ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
      const auto r = run_scene(s);
      ASSERT_FALSE(r->error) << *r->error;
      expect_clean_bubble_samples(*r, r0, k.model);
      const auto& radius = r->sink.values("bubble/radius");
      const std::size_t per_cycle = 40;
      ASSERT_GE(radius.size(), static_cast<std::size_t>(cycles) * per_cycle);
      const double first = *std::max_element(radius.begin(), radius.begin() + 50 * per_cycle);
      const double last = *std::max_element(radius.end() - 50 * per_cycle, radius.end());
      const auto& summary = r->report.summary;
      std::printf("  %s, R(0) (1 + %g): max R first 50 cycles %.4g R0, last 50 %.4g R0; R %.4g..%.4g R0, "
                  "wall Mach up to %.3g, %.3f s\n",
                  k.model, perturbation, first / r0, last / r0, summary.at("bubble.radius_min_m") / r0,
                  summary.at("bubble.radius_max_m") / r0, summary.at("bubble.wall_mach_max"), r->wall_s);
      EXPECT_LT(summary.at("bubble.radius_max_m"), 10.0 * r0) << k.model;
      EXPECT_LT(last, 2.0 * first) << k.model;
      EXPECT_GT(last, 0.5 * first) << k.model;
      final_radius.push_back(radius.back());
    }
    const double divergence = std::abs(final_radius[1] - final_radius[0]) / r0;
    std::printf("  %s: a 1e-9 change of R(0) moves R(end) by %.3g R0\n", k.model, divergence);
    EXPECT_GT(divergence, 1e-4) << k.model << ": not chaotic here";
  }
}

// ---------------------------------------------------------------------------
// Acoustics (PHYSICS.md section 2).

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

// ---------------------------------------------------------------------------
// DEM (PHYSICS.md section 4).

namespace d = dem;

d::Material material(double gamma) {
  d::Material m;  // the paper's: E 450 GPa, nu 0.185, rho 2600, eta 0.3
  m.surface_energy_j_m2 = gamma;
  return m;
}

constexpr double kR = 5e-6;
double sphere_mass(double r = kR) { return 2600.0 * 4.0 / 3.0 * kPi * r * r * r; }
double rayleigh_time() { return rayleigh_time_s(Particles{}); }  // 2.03 ns for the paper's particles
// E* of two equal paper particles: 1/E* = 2 (1 - nu^2) / E.
double e_star() { return 450e9 / (2 * (1 - 0.185 * 0.185)); }

auto no_body_force = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                        Eigen::Vector3d&, Eigen::Vector3d&) {};

Eigen::Vector3d momentum(const d::DemSystem& sys) {
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) total += p.mass_kg[k] * p.velocity_m_s[k];
  return total;
}
double momentum_scale(const d::DemSystem& sys) {
  double total = 0;
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) total += p.mass_kg[k] * p.velocity_m_s[k].norm();
  return total;
}
bool all_finite(const d::DemSystem& sys) {
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!p.position_m[k].allFinite() || !p.velocity_m_s[k].allFinite() || !p.angular_velocity_rad_s[k].allFinite() ||
        !p.force_n[k].allFinite()) {
      return false;
    }
  }
  return true;
}

// Hertz elastic energy (8/15) E* sqrt(R*) delta^(5/2) of every touching pair.
double hertz_energy(const d::DemSystem& sys) {
  double e = 0;
  const auto& q = sys.particles();
  for (const auto& pair : sys.neighbours().pairs()) {
    const double delta = q.radius_m[pair.i] + q.radius_m[pair.j] - (q.position_m[pair.i] - q.position_m[pair.j]).norm();
    if (delta > 0) {
      e += 8.0 / 15.0 * pair.properties.effective_modulus_pa * std::sqrt(pair.properties.effective_radius_m) *
           std::pow(delta, 2.5);
    }
  }
  return e;
}

d::DemSystem head_on_pair(double speed_each, const d::Material& m, double dt, double range_extra, double gap = 1e-9) {
  d::ParticleArrays p;
  p.add({-(kR + gap / 2), 0, 0}, {speed_each, 0, 0}, Eigen::Vector3d::Zero(), kR, m.density_kg_m3, 0);
  p.add({kR + gap / 2, 0, 0}, {-speed_each, 0, 0}, Eigen::Vector3d::Zero(), kR, m.density_kg_m3, 0);
  d::DemSettings s;
  s.time_step_s = dt;
  s.skin_m = 0.5 * kR;
  return d::DemSystem(p, m, s, range_extra);
}

TEST(HardCasesDem, StiffContactsAtHighSpeedKeepTheOverlapSmallAndGainNoEnergy) {
  // E = 450 GPa, two particles meeting head-on at 10 and 50 m/s each, at
  // the default step (0.1 T_R) and the largest the validation allows
  // (0.4 T_R: only ~6 steps in a 50 m/s contact). Hertz, no damping: the
  // pair must separate with no more kinetic energy than it came with, and
  // the deepest overlap must be Johnson's delta_max = (15 m* v^2 /
  // (16 E* sqrt R*))^(2/5) (v the relative speed).
  const d::Material m = material(0.0);
  const double m_star = sphere_mass() / 2, r_star = kR / 2;
  for (double speed : {10.0, 50.0}) {
    for (double fraction : {0.1, 0.4}) {
      const std::string label = std::to_string(speed) + " m/s each, dt = " + std::to_string(fraction) + " T_R";
      d::DemSystem sys = head_on_pair(speed, m, fraction * rayleigh_time(), 0.0);
      const double e0 = sys.kinetic_energy_j();
      const double v = 2 * speed;
      const double delta_max = analysis::hertz_max_overlap_m(r_star, e_star(), m_star, v);
      double e_peak = 0;
      bool touched = false;
      for (int k = 0; k < 2000; ++k) {
        sys.step<d::HertzNormal, d::NoTangential>(no_body_force);
        e_peak = std::max(e_peak, sys.kinetic_energy_j() + hertz_energy(sys));
        const auto& x = sys.particles().position_m;
        const double gap = (x[1] - x[0]).norm() - 2 * kR;
        if (gap < 0) touched = true;
        if (touched && gap > 0.1 * kR) break;
      }
      ASSERT_TRUE(all_finite(sys)) << label;
      const double e1 = sys.kinetic_energy_j();
      const double overlap = sys.diagnostics().max_overlap_ratio * kR;
      std::printf("  %s: delta_max %.4g (Hertz %.4g), E_out / E_in - 1 = %.3g, max (K + U) / E_in - 1 = %.3g\n",
                  label.c_str(), overlap, delta_max, e1 / e0 - 1, e_peak / e0 - 1);
      // The deepest overlap is sampled at the steps: the peak is flat
      // (delta'' = 0 there), so a coarse step misses it by a fraction of
      // (v dt)^2 / delta_max; 5% at 0.4 T_R, 1% at 0.1 T_R.
      EXPECT_NEAR(overlap / delta_max, 1.0, fraction > 0.2 ? 0.05 : 0.01) << label;
      EXPECT_LT(overlap, 0.1 * kR) << label;  // small: the law's regime
      // Energy not gained: Verlet on the smooth Hertz potential errs by
      // O((w dt)^2) during contact and nearly returns to E_in after it (the
      // force is continuous at delta = 0, its stiffness is not).
      // Measured E_out / E_in - 1 within 3e-4 at 0.1 T_R and up to +1.2e-3
      // at 0.4 T_R (a coarse step can hand back slightly more than it
      // took); bounds 1e-3 and 1e-2, K + U during contact within 2% / 10%.
      EXPECT_LT(e1 / e0 - 1, fraction > 0.2 ? 1e-2 : 1e-3) << label;
      EXPECT_LT(e_peak / e0 - 1, fraction > 0.2 ? 0.1 : 0.02) << label;
    }
  }
}

TEST(HardCasesDem, StrongAdhesionClusterHoldsWithoutNaN) {
  // gamma = 2 J/m2 (the paper's strong case): the 55-particle FCC cluster
  // at its zero-load spacing under a 20 m/s pulse (the scene path: JKR +
  // Thornton-Yin + drag) stays one piece, finite throughout.
  Scene s;
  s.end_time_s = 1e-6;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.particles.surface_energy_j_m2 = 2.0;
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 20.0;
  s.pulse.bubble_radius_m = 10e-6;
  s.outputs.snapshot_times_s = {0.0, 1e-6};
  ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
  const auto r = run_scene(s);
  ASSERT_FALSE(r->error) << *r->error;
  EXPECT_EQ(r->sink.non_finite_values(), 0u);
  const auto& pieces = r->sink.values("cluster_0001/subclusters");
  const auto& largest = r->sink.values("cluster_0001/largest_subcluster");
  const auto& d_agg = r->sink.values("cluster_0001/d_agg");
  ASSERT_FALSE(pieces.empty());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    ASSERT_EQ(pieces[i], 1.0) << "sample " << i;
    ASSERT_EQ(largest[i], 55.0) << "sample " << i;
  }
  // Holding together, D_agg cannot run away: the cluster deforms, it does
  // not spread (within 5% of its start).
  std::printf("  gamma 2: D_agg %.5g -> %.5g, max overlap %.3g R, %.3f s\n", d_agg.front(), d_agg.back(),
              r->report.summary.at("dem.max_overlap_ratio"), r->wall_s);
  for (double v : d_agg) EXPECT_NEAR(v / d_agg.front(), 1.0, 0.05);
  EXPECT_LT(r->report.summary.at("dem.max_overlap_ratio"), 0.05);
}

TEST(HardCasesDem, ManySimultaneousContactsConserveMomentum) {
  // Two 55-particle FCC clusters, each compressed 1% below touching so all
  // 216 contacts of each act at once, thrown into each other at 5 m/s each
  // with random spins, JKR + Thornton-Yin (every contact has tangential
  // history). Every pair force is applied +-, so momentum is conserved to
  // rounding: 1e-12 of sum m |v| over 2e4 steps.
  const d::Material m = material(0.2);
  const auto shape = d::fcc_cluster(55, 2 * kR * 0.99);
  d::ParticleArrays p;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double extent = 0;
  for (const auto& x : shape) extent = std::max(extent, x.norm() + kR);
  for (int side : {-1, 1}) {
    for (const auto& x : shape) {
      const Eigen::Vector3d centre(side * (extent + 0.01e-6), 0.3e-6 * side, 0);
      p.add(x + centre, Eigen::Vector3d(-5.0 * side, 0.2 * u(rng), 0.2 * u(rng)),
            Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1e5, kR, m.density_kg_m3, side > 0);
    }
  }
  d::DemSettings settings;
  settings.time_step_s = 0.1 * rayleigh_time();
  settings.skin_m = 0.2 * kR;
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  d::DemSystem sys(p, m, settings, -2 * pair.jkr_break_overlap_m);
  sys.initialise<d::JkrNormal, d::ThorntonYinTangential>(no_body_force);
  const Eigen::Vector3d p0 = momentum(sys);
  const double scale = momentum_scale(sys);
  std::size_t max_contacts = 0;
  const auto start = Clock::now();
  for (int k = 0; k < 20000; ++k) {
    sys.step<d::JkrNormal, d::ThorntonYinTangential>(no_body_force);
    if (k % 100 == 0) max_contacts = std::max(max_contacts, sys.bonded_pairs().size());
  }
  ASSERT_TRUE(all_finite(sys));
  std::printf("  two clusters: up to %zu contacts at once, |dP| / sum m|v| = %.3g, max overlap %.3g R, %.3f s\n",
              max_contacts, (momentum(sys) - p0).norm() / scale, sys.diagnostics().max_overlap_ratio, seconds_since(start));
  EXPECT_GE(max_contacts, 2u * 216u);  // every lattice contact at once (plus those between the clusters)
  EXPECT_LT((momentum(sys) - p0).norm(), 1e-12 * scale);
  EXPECT_LT(sys.diagnostics().max_overlap_ratio, 0.1);
}

TEST(HardCasesDem, ClustersOnTheAxisAndNearTheWallsGetFiniteTraces) {
  // The coupled scene with clusters where the acoustic grid is special:
  // centred on the axis (r = 0) under the tip, 0.5 mm from the side wall
  // (x > 0), and 0.5 mm from the wall and the bottom with x < 0 (the acoustic flow's
  // radial direction flips there). Drag + acoustic flow, so the axis and
  // wall velocities reach the DEM. Required: every trace finite, the bubble
  // radius positive, v_r = 0 on the axis, and the sound reaches each cluster.
  Scene s;
  s.end_time_s = 1.5e-5;
  s.crucible.radius_m = 0.03;  // small, so the sound reaches the far corner (35 mm from the tip) in 8 us
  s.crucible.liquid_height_m = 0.05;
  s.sonotrode.amplitude_m = 5e-6;
  s.bubbles.number_density_per_m3 = 1e9;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag", "acoustic_flow"};
  s.clusters.present = true;
  s.clusters.particle_count = 13;
  s.clusters.centres_m = {{0.0, -0.03, 0.0}, {0.0295, -0.03, 0.0}, {-0.0295, -0.0495, 0.0}};
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  ASSERT_TRUE(prepare_scene(s).empty()) << describe(prepare_scene(s));
  const auto r = run_scene(s, 2);
  ASSERT_FALSE(r->error) << *r->error;
  EXPECT_EQ(r->sink.non_finite_values(), 0u);
  for (const char* c : {"cluster_0001", "cluster_0002", "cluster_0003"}) {
    const std::string g(c);
    for (const char* name : {"pressure", "velocity_r", "velocity_z", "radius", "wall_velocity", "d_agg", "subclusters"}) {
      ASSERT_TRUE(r->sink.has(g + "/" + name)) << g << "/" << name;
      ASSERT_FALSE(r->sink.values(g + "/" + name).empty()) << g << "/" << name;
    }
    for (double radius : r->sink.values(g + "/radius")) ASSERT_GT(radius, 0.0) << g;
    double swing = 0, vr = 0, vz = 0;
    for (double v : r->sink.values(g + "/wall_velocity")) swing = std::max(swing, std::abs(v));
    for (double v : r->sink.values(g + "/velocity_r")) vr = std::max(vr, std::abs(v));
    for (double v : r->sink.values(g + "/velocity_z")) vz = std::max(vz, std::abs(v));
    std::printf("  %s: max |dR/dt| %.3g m/s, max |v_r| %.3g, |v_z| %.3g m/s, D_agg end %.4g\n", c, swing, vr, vz,
                r->sink.values(g + "/d_agg").back());
    EXPECT_GT(swing, 0.0) << g << ": the sound reaches the bubble under the cluster";
    if (g == "cluster_0001") {
      // On the axis v_r vanishes by symmetry (the probe interpolates from
      // the axis face, where v_r = 0 exactly).
      EXPECT_EQ(vr, 0.0) << g;
      EXPECT_GT(vz, 0.0) << g;
    }
  }
  // A centre beyond the wall is refused naming the cluster.
  Scene outside = s;
  outside.clusters.centres_m[1].x = 0.0305;
  const auto problems = prepare_scene(outside);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].field, "clusters.centres_m[1]");
  EXPECT_NE(problems[0].value.find("cluster 2 "), std::string::npos) << problems[0].value;
}

// The JKR stable branch as a function of the contact radius a (PHYSICS.md
// section 4), and its potential U with P = dU/d(delta), U = 0 where the
// contact forms (delta = 0): integrating P delta'(a) in closed form,
//   U(a) = 8 E* a^5 / (15 R*^2) - (8 / (3 R*)) sqrt(pi gamma E*) a^(7/2) + 2 pi gamma a^2 - U(a(0)).
struct JkrBranch {
  double e, r, gamma;
  double overlap(double a) const { return a * a / r - std::sqrt(4 * kPi * gamma * a / e); }
  double force(double a) const { return 4 * e * a * a * a / (3 * r) - 4 * std::sqrt(kPi * gamma * e * a * a * a); }
  double raw_potential(double a) const {
    return 8 * e * std::pow(a, 5) / (15 * r * r) - 8 / (3 * r) * std::sqrt(kPi * gamma * e) * std::pow(a, 3.5) +
           2 * kPi * gamma * a * a;
  }
  double a0() const { return std::cbrt(9 * kPi * gamma * r * r / e); }
  double a_break() const { return a0() / std::pow(6.0, 2.0 / 3.0); }
  double a_form() const { return std::cbrt(4 * kPi * gamma * r * r / e); }  // delta = 0
  // a on the stable branch (a >= a_break, where delta(a) increases) by bisection.
  double radius(double delta) const {
    double lo = a_break(), hi = a0();
    while (overlap(hi) < delta) hi *= 2;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (overlap(mid) < delta ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  double potential(double delta) const { return raw_potential(radius(delta)) - raw_potential(a_form()); }
};

// Kinetic energy plus the JKR potential of every bonded pair.
double jkr_energy(const d::DemSystem& sys, const JkrBranch& branch) {
  double e = sys.kinetic_energy_j();
  const auto& q = sys.particles();
  for (const auto& pair : sys.neighbours().pairs()) {
    if (!pair.history.bonded) continue;
    const double delta = q.radius_m[pair.i] + q.radius_m[pair.j] - (q.position_m[pair.i] - q.position_m[pair.j]).norm();
    e += branch.potential(delta);
  }
  return e;
}

TEST(HardCasesDem, MillionStepsOfAVibratingJkrBondKeepTheEnergy) {
  // Three particles in a triangle of JKR bonds (gamma = 0.2) at the
  // zero-load spacing, set vibrating with random velocities of zero total
  // momentum (vibration energy ~ 1/4 of what breaks a bond), 1e6 steps at
  // 0.1 T_R (about 6e3 vibration periods). The JKR force on the stable
  // branch is conservative, so velocity Verlet keeps K + U up to a bounded
  // O((w dt)^2) oscillation with no drift; the bonds must all hold.
  const double gamma = 0.2;
  const d::Material m = material(gamma);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const JkrBranch branch{pair.effective_modulus_pa, pair.effective_radius_m, gamma};
  // The closed forms agree with the solver's pair scales (1e-9 relative).
  ASSERT_NEAR(branch.overlap(branch.a0()) / pair.jkr_zero_load_overlap_m, 1.0, 1e-9);
  ASSERT_NEAR(branch.overlap(branch.a_break()) / pair.jkr_break_overlap_m, 1.0, 1e-9);
  const double spacing = 2 * kR - pair.jkr_zero_load_overlap_m;
  d::ParticleArrays p;
  const double h = spacing * std::sqrt(3.0) / 2;
  const std::vector<Eigen::Vector3d> corners = {{-spacing / 2, -h / 3, 0}, {spacing / 2, -h / 3, 0}, {0, 2 * h / 3, 0}};
  // The energy of a bond from the bottom of its well to its break point.
  const double well = branch.potential(pair.jkr_zero_load_overlap_m);
  const double depth = branch.potential(pair.jkr_break_overlap_m) - well;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> v(3);
  for (auto& x : v) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Vector3d mean = (v[0] + v[1] + v[2]) / 3;
  double k_raw = 0;
  for (auto& x : v) {
    x -= mean;
    k_raw += 0.5 * mass * x.squaredNorm();
  }
  const double scale = std::sqrt(0.25 * depth / k_raw);
  for (int k = 0; k < 3; ++k) p.add(corners[k], scale * v[k], Eigen::Vector3d::Zero(), kR, m.density_kg_m3, 0);
  d::DemSettings settings;
  settings.time_step_s = 0.1 * rayleigh_time();
  settings.skin_m = 0.2 * kR;
  d::DemSystem sys(p, m, settings, -2 * pair.jkr_break_overlap_m);
  sys.initialise<d::JkrNormal, d::NoTangential>(no_body_force);
  ASSERT_EQ(sys.bonded_pairs().size(), 3u);
  const double e0 = jkr_energy(sys, branch);
  const double vibration = e0 - 3 * well;  // energy above the bottom of the wells
  const Eigen::Vector3d p0 = momentum(sys);
  const double p_scale = momentum_scale(sys);
  double worst = 0, first_mean = 0, last_mean = 0;
  int first_n = 0, last_n = 0;
  const int steps = 1000000, every = 1000;
  const auto start = Clock::now();
  for (int k = 1; k <= steps; ++k) {
    sys.step<d::JkrNormal, d::NoTangential>(no_body_force);
    if (k % every != 0) continue;
    const double de = (jkr_energy(sys, branch) - e0) / vibration;
    worst = std::max(worst, std::abs(de));
    if (k <= steps / 10) first_mean += de, ++first_n;
    if (k > steps - steps / 10) last_mean += de, ++last_n;
  }
  const double wall = seconds_since(start);
  first_mean /= first_n;
  last_mean /= last_n;
  ASSERT_TRUE(all_finite(sys));
  std::printf("  1e6 steps: vibration energy %.3g J (bond depth %.3g J), max |dE| %.3g, mean first/last tenth "
              "%.3g / %.3g of it, %.2f s\n",
              vibration, depth, worst, first_mean, last_mean, wall);
  EXPECT_EQ(sys.bonded_pairs().size(), 3u);  // nothing broke
  // Verlet's bounded error: (w dt)^2 / 8 ~ 2e-4 of the vibration energy at
  // ~160 steps per period (measured 1.2e-4): bound 1e-3. Drift: the means
  // over the first and last tenth agree to 1e-5 of it (measured 7e-7; a
  // drift of 1e-11 per step would show 1e-5).
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(last_mean, first_mean, 1e-5);
  EXPECT_LT((momentum(sys) - p0).norm(), 1e-12 * p_scale);  // pairwise forces: rounding only
  EXPECT_LT(wall, 20.0);
}

TEST(HardCasesDem, ContactTogglingEveryStepKeepsTheLawsFiniteAndConsistent) {
  // The contact laws driven directly with an overlap that crosses the
  // contact point every step, and JKR's break point every step, with a
  // tangential displacement that reverses every step: the history
  // bookkeeping (form at delta >= 0, hold to delta_f, reset on break,
  // tangential history reset with it) must keep every force finite and
  // bounded by the law's own limits.
  const d::Material m = material(0.2);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const double eps = 1e-3 * pair.jkr_zero_load_overlap_m;
  const Eigen::Vector3d n(1, 0, 0);
  // JKR force bounds on the stable branch between delta_f and 2 delta_0:
  // P >= -P_c (the minimum of the curve) and P <= P(2 delta_0).
  d::ContactHistory probe;
  const double p_top = d::JkrNormal::evaluate(pair, 2 * pair.jkr_zero_load_overlap_m, probe).force_n;
  struct Pattern {
    const char* label;
    std::function<double(int)> overlap;
  };
  const std::vector<Pattern> patterns = {
      {"around contact", [&](int k) { return k % 2 ? eps : -eps; }},
      {"exactly 0 and -0", [&](int k) { return k % 2 ? 0.0 : -0.0; }},
      {"around the break point",
       [&](int k) { return k % 4 == 0 ? eps : (k % 2 ? pair.jkr_break_overlap_m - eps : pair.jkr_break_overlap_m + eps); }},
      {"deep and apart", [&](int k) { return k % 2 ? 2 * pair.jkr_zero_load_overlap_m : -1e-6; }},
  };
  for (const auto& pattern : patterns) {
    d::ContactHistory jkr, hertz;
    int formed = 0, broken = 0;
    bool was_bonded = false;
    double t_max = 0;
    for (int k = 0; k < 100000; ++k) {
      const double delta = pattern.overlap(k);
      const bool bonded_before = jkr.bonded;
      const d::NormalResult normal = d::JkrNormal::evaluate(pair, delta, jkr);
      ASSERT_TRUE(std::isfinite(normal.force_n) && std::isfinite(normal.contact_radius_m)) << pattern.label << " " << k;
      // Hysteresis rule: forms only at delta >= 0; once formed, holds down to delta_f.
      const bool expect_bonded = bonded_before ? delta >= pair.jkr_break_overlap_m : delta >= 0.0;
      ASSERT_EQ(normal.in_contact, expect_bonded) << pattern.label << " " << k << " delta " << delta;
      if (normal.in_contact) {
        ASSERT_GE(normal.force_n, -pair.jkr_pull_off_force_n * (1 + 1e-9)) << pattern.label << " " << k;
        ASSERT_LE(normal.force_n, p_top * (1 + 1e-9)) << pattern.label << " " << k;
        // Tangential: a displacement reversing every step, 10% of a0.
        const Eigen::Vector3d dd(0, (k % 2 ? 1 : -1) * 0.1 * pair.jkr_zero_load_radius_m, 0);
        const Eigen::Vector3d t = d::ThorntonYinTangential::update<d::JkrNormal>(pair, normal, n, dd, jkr);
        jkr.normal_force_n = normal.force_n;
        jkr.contact_radius_m = normal.contact_radius_m;
        ASSERT_TRUE(t.allFinite()) << pattern.label << " " << k;
        // Never beyond the sliding limit eta (P + 2 P_c) (rounding 1e-9).
        const double limit = pair.friction_coefficient * d::JkrNormal::sliding_normal_load_n(pair, normal.force_n);
        ASSERT_LE(t.norm(), limit * (1 + 1e-9) + 1e-30) << pattern.label << " " << k;
        t_max = std::max(t_max, t.norm());
      } else {
        // A broken contact forgets everything (the next one starts fresh).
        ASSERT_EQ(jkr.tangential_force_n.norm(), 0.0) << pattern.label << " " << k;
      }
      if (normal.in_contact && !was_bonded) ++formed;
      if (!normal.in_contact && was_bonded) ++broken;
      was_bonded = normal.in_contact;
      // Hertz on the same sequence: repulsive only, zero apart.
      const d::NormalResult h = d::HertzNormal::evaluate(pair, delta, hertz);
      ASSERT_TRUE(std::isfinite(h.force_n)) << pattern.label << " " << k;
      ASSERT_GE(h.force_n, 0.0) << pattern.label << " " << k;
      if (delta <= 0) ASSERT_EQ(h.force_n, 0.0) << pattern.label << " " << k;
    }
    std::printf("  %s: JKR contact formed %d and broke %d times, max |T| %.3g N\n", pattern.label, formed, broken,
                t_max);
    if (std::string(pattern.label) == "around the break point" || std::string(pattern.label) == "deep and apart") {
      EXPECT_GE(broken, 20000) << pattern.label;  // the break really toggles
    }
  }
}

TEST(HardCasesDem, RepeatedMakeAndBreakLosesExactlyTheJkrLoopEnergy) {
  // Two particles, each held by a soft harmonic trap centred where the pair
  // just touches, start apart at rest with about 30 loop energies between
  // them (gamma = 0.2): they meet, bond, rebound past delta_f and break, the
  // traps bring them back, and so on, until the pair has too little energy
  // left and stays bonded. Each break loses the bond's energy at delta_f,
  // U(delta_f) = W (the JKR loop; forming at delta = 0 loses nothing), so
  //   K + U_trap + U_bonds = E0 - breaks x W,
  // never more: the hysteresis bookkeeping (form, hold, break, reset) is
  // checked against the energy it must dissipate.
  const double gamma = 0.2;
  const d::Material m = material(gamma);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const JkrBranch branch{pair.effective_modulus_pa, pair.effective_radius_m, gamma};
  const double loop = branch.potential(pair.jkr_break_overlap_m);  // W
  // The same W as the loop integral of PHYSICS.md's curve (Simpson, 1e-6).
  {
    const int n = 20000;
    const double a_lo = branch.a_break(), a_hi = branch.a_form(), h = (a_hi - a_lo) / n;
    auto f = [&](double a) {
      return -branch.force(a) * (2 * a / branch.r - 0.5 * std::sqrt(4 * kPi * gamma / (branch.e * a)));
    };
    double sum = f(a_lo) + f(a_hi);
    for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * f(a_lo + k * h);
    ASSERT_NEAR(sum * h / 3 / loop, 1.0, 1e-6);
  }
  // Traps: period 2000 steps at 0.1 T_R, ~12x slower than the bond's own
  // vibration, so a collision is over long before the trap turns it round.
  const double dt = 0.1 * rayleigh_time();
  const double w_trap = 2 * kPi / (2000 * dt), k_trap = mass * w_trap * w_trap;
  const std::vector<Eigen::Vector3d> centres = {{-kR, 0, 0}, {kR, 0, 0}};
  auto trap = [&](std::size_t k, const Eigen::Vector3d& x, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                  Eigen::Vector3d& force, Eigen::Vector3d&) { force += -k_trap * (x - centres[k]); };
  // Each particle x0 outwards: E0 = k x0^2 = 30 W.
  const double x0 = std::sqrt(30 * loop / k_trap);
  d::ParticleArrays p;
  p.add(centres[0] - Eigen::Vector3d(x0, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kR, 2600, 0);
  p.add(centres[1] + Eigen::Vector3d(x0, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kR, 2600, 0);
  d::DemSettings settings;
  settings.time_step_s = dt;
  settings.skin_m = 0.2 * kR;
  d::DemSystem sys(p, m, settings, -2 * pair.jkr_break_overlap_m);
  auto energy = [&] {
    double e = jkr_energy(sys, branch);
    const auto& x = sys.particles().position_m;
    for (std::size_t k = 0; k < 2; ++k) e += 0.5 * k_trap * (x[k] - centres[k]).squaredNorm();
    return e;
  };
  sys.initialise<d::JkrNormal, d::NoTangential>(trap);
  const double e0 = energy();
  // A force jump dF at an event (-8/9 P_c when the contact forms at
  // delta = 0, +5/9 P_c when it breaks at delta_f) lands on a step
  // boundary, not at the crossing: Verlet's energy error from it is at
  // most |dF| |v_rel| dt. Summed over the events, that is the budget the
  // bookkeeping must meet (plus 1e-3 E0 for the smooth O((w dt)^2) part).
  double budget = 1e-3 * e0;
  int breaks = 0, forms = 0;
  bool bonded = false;
  double worst_gain = 0, worst_error = 0;
  const auto start = Clock::now();
  for (int k = 0; k < 200000; ++k) {
    sys.step<d::JkrNormal, d::NoTangential>(trap);
    const bool now = !sys.bonded_pairs().empty();
    const double v_rel = (sys.particles().velocity_m_s[1] - sys.particles().velocity_m_s[0]).norm();
    if (now && !bonded) ++forms, budget += 8.0 / 9.0 * pair.jkr_pull_off_force_n * v_rel * dt;
    if (!now && bonded) ++breaks, budget += 5.0 / 9.0 * pair.jkr_pull_off_force_n * v_rel * dt;
    const bool event = now != bonded;
    bonded = now;
    if (k % 5 == 0 || event) {
      const double e = energy();
      worst_gain = std::max(worst_gain, (e - e0) / e0);
      worst_error = std::max(worst_error, std::abs(e - (e0 - breaks * loop)) / budget);
    }
  }
  ASSERT_TRUE(all_finite(sys));
  std::printf("  trap: formed %d, broke %d times; W = %.4g J, E0 = %.4g J = %.1f W; E_end = %.6g J, E0 - n W = "
              "%.6g J; budget %.3g E0; worst gain %.3g E0, worst bookkeeping error %.3g of the budget, %.2f s\n",
              forms, breaks, loop, e0, e0 / loop, energy(), e0 - breaks * loop, budget / e0, worst_gain, worst_error,
              seconds_since(start));
  // It toggled many times and ended captured (less than W left).
  EXPECT_GE(breaks, 10);
  EXPECT_TRUE(bonded);
  EXPECT_EQ(forms, breaks + 1);
  // The loss is n W within the event budget (measured 0.47 of it), and the
  // energy never rose by more than 1e-2 E0 over its start (measured 3.8e-3:
  // the formation jump's share of the budget, 0.24 E0 in all).
  EXPECT_LT(worst_error, 1.0);
  EXPECT_LT(worst_gain, 1e-2);
}

}  // namespace
}  // namespace sonodem
