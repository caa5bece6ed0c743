// Hard cases of the single-bubble stage (docs/physics.md section 3), issue 6:
// violent collapses, the Blake threshold from below and above, R -> 0, and
// chaos. Each test drives a scene there through the public path
// (prepare_scene() then run_simulation()) and asserts something that can
// fail: finite values, a positive radius, the gas content invariant, or a
// clear SolverError naming the simulated time.
//
// References are written out here (the Blake threshold and critical radius
// in closed form, Rayleigh's growth speed), not taken from the solver. Every
// tolerance is stated next to its check with its reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "plan/validation.hpp"
#include "scene/scene.hpp"
#include "support/describe_violations.hpp"
#include "support/scene_run.hpp"

namespace sonodem {
namespace {

using test_support::describe;
using test_support::expect_clear_solver_error;
using test_support::run_scene;
using test_support::SceneRun;
constexpr double kPi = std::numbers::pi;

// Liquid Al of docs/physics.md section 1 (the scene defaults), written out.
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

}  // namespace
}  // namespace sonodem
