// Physics tests of the single-bubble stage (docs/physics.md section 3).
//
// Every test compares against something the solver does not compute
// itself: linear theory written out here, the Rayleigh collapse time, an
// equilibrium radius found by bisection, or a classic RK4 reference
// integration of Rayleigh-Plesset implemented in this file from the
// equations in docs/physics.md. Each tolerance is stated next to its check with
// the reason for its size.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "analysis/rayleigh_collapse.hpp"
#include "bubble/bubble_models.hpp"
#include "bubble/bubble_parameters.hpp"
#include "bubble/pressure_drive.hpp"
#include "bubble/rk_merson.hpp"
#include "bubble_stage/single_bubble_stage.hpp"
#include "core/solver_error.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

using test_support::MemorySink;
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------
// Independent reference: liquid aluminium of docs/physics.md section 1 and the
// linear theory of section 3, written out here rather than taken from
// bubble_parameters.cpp.

struct ReferenceLiquid {
  double rho = 2375.0, c = 4600.0, mu = 1.0e-3, sigma = 0.860, p_v = 0.0, p0 = 101325.0;
  double kappa = 1.4, r0 = 10e-6;
  double p_g0() const { return p0 + 2.0 * sigma / r0 - p_v; }
  double w0() const {
    return std::sqrt((3.0 * kappa * p_g0() - 2.0 * sigma / r0) / (rho * r0 * r0));
  }
  double b() const { return 2.0 * mu / (rho * r0 * r0); }
  // docs/physics.md: R R'' + 3/2 R'^2 = p_s / rho with the drive p counted once.
  double rp_acceleration(double r, double v, double p, double p_inf = 0.0) const {
    const double p_b = p_g0() * std::pow(r0 / r, 3.0 * kappa);
    const double p_s = p_b + p_v - 2.0 * sigma / r - 4.0 * mu * v / r - p0 - p_inf - p;
    return (p_s / rho - 1.5 * v * v) / r;
  }
};

// ---------------------------------------------------------------------------
// Scenes and runs.

struct SceneSpec {
  ReferenceLiquid liquid;
  std::string model = "rayleigh_plesset";
  double initial_radius = kUnset;  // R0 when unset
  double initial_velocity = 0.0;
  double drive_amplitude = 0.0;  // harmonic drive when > 0
  double drive_frequency = 17.7e3;
  double static_pressure = 0.0;
  double end_time = 1e-5;
  double sample_interval = 1e-7;
  double rtol = 1e-8;
  double max_step = kUnset;  // 1/20 of the shorter of the drive and natural periods
  double min_step = 1e-22;
};

Scene make_scene(const SceneSpec& spec) {
  const ReferenceLiquid& l = spec.liquid;
  Scene s;
  s.name = "test";
  s.melt.density_kg_m3 = l.rho;
  s.melt.sound_speed_m_s = l.c;
  s.melt.viscosity_pa_s = l.mu;
  s.melt.surface_tension_n_m = l.sigma;
  s.melt.vapour_pressure_pa = l.p_v;
  s.melt.ambient_pressure_pa = l.p0;
  s.bubbles.equilibrium_radius_m = l.r0;
  s.bubbles.polytropic_exponent = l.kappa;
  s.bubbles.initial_radius_m = std::isnan(spec.initial_radius) ? l.r0 : spec.initial_radius;
  s.bubbles.initial_wall_velocity_m_s = spec.initial_velocity;
  if (spec.drive_amplitude > 0.0) {
    s.drive.waveform = PressureDrive::Waveform::kHarmonic;
    s.drive.harmonic.amplitude_pa = spec.drive_amplitude;
    s.drive.harmonic.frequency_hz = spec.drive_frequency;
  }
  s.drive.static_pressure_pa = spec.static_pressure;
  s.effects.bubbles = spec.model;
  s.end_time_s = spec.end_time;
  s.outputs.sample_interval_s = spec.sample_interval;
  s.numerics.bubble.relative_tolerance = spec.rtol;
  s.numerics.bubble.min_step_s = spec.min_step;
  double period = 2.0 * kPi / l.w0();
  if (spec.drive_amplitude > 0.0) period = std::min(period, 1.0 / spec.drive_frequency);
  s.numerics.bubble.max_step_s = std::isnan(spec.max_step) ? period / 20.0 : spec.max_step;
  return s;
}

struct RunResult {
  MemorySink sink;
  RunReport report;
  std::optional<std::string> error;  // SolverError message
  double error_time_s = 0.0;
  double wall_s = 0.0;

  const std::vector<double>& t() const { return sink.times("bubble/radius"); }
  const std::vector<double>& radius() const { return sink.values("bubble/radius"); }
  const std::vector<double>& velocity() const { return sink.values("bubble/wall_velocity"); }
};

void run_into(const Scene& scene, RunControl& control, RunResult& out) {
  const auto start = std::chrono::steady_clock::now();
  SingleBubbleStage stage(scene);
  stage.declare_outputs(out.sink);
  out.sink.begin();
  try {
    stage.run(out.sink, control, out.report);
  } catch (const SolverError& e) {
    out.error = e.what();
    out.error_time_s = e.sim_time_s();
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::unique_ptr<RunResult> run(const SceneSpec& spec) {
  auto out = std::make_unique<RunResult>();
  RunControl control;
  run_into(make_scene(spec), control, *out);
  return out;
}

double max_abs_deviation(const std::vector<double>& v, double centre) {
  double worst = 0.0;
  for (double x : v) worst = std::max(worst, std::abs(x - centre));
  return worst;
}

// Times where x(t) - centre changes sign, linearly interpolated between samples.
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& x,
                                   double centre) {
  std::vector<double> crossings;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double a = x[i - 1] - centre;
    const double b = x[i] - centre;
    if ((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0)) {
      crossings.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
    }
  }
  return crossings;
}

// ---------------------------------------------------------------------------
// Parameters and drive.

TEST(BubbleParameters, EquilibriumGasPressureAndLinearConstantsForAluminium) {
  const ReferenceLiquid al;
  const BubbleParameters b = make_bubble_parameters(Melt{}, Bubbles{});
  // p_g0 = 101325 + 2 * 0.86 / 10e-6 = 273325 Pa; exact up to rounding.
  EXPECT_NEAR(b.gas_pressure_at_rest, 273325.0, 1e-9);
  // w0 = sqrt((3 * 1.4 * 273325 - 172000) / (2375 * 1e-10)) = 2.027147e6 rad/s.
  EXPECT_NEAR(natural_angular_frequency(b), 2.027147e6, 1.0);
  EXPECT_NEAR(natural_angular_frequency(b), al.w0(), 1e-9 * al.w0());
  // b = 2e-3 / (2375 * 1e-10) = 8421.05 1/s.
  EXPECT_NEAR(viscous_damping_rate(b), 8421.05, 0.01);
}

TEST(PrescribedPressure, HarmonicIsMinusSineWithItsDerivative) {
  PressureDrive d;
  d.waveform = PressureDrive::Waveform::kHarmonic;
  d.harmonic = {2.0e5, 17.7e3, 0.3};
  const PrescribedPressure p(d);
  const double w = 2.0 * kPi * 17.7e3;
  for (double t : {0.0, 1.3e-6, 2.9e-5, 1.0e-4}) {
    // Closed form; 1e-9 Pa is rounding of a 2e5 Pa amplitude.
    EXPECT_NEAR(p.pressure(t), -2.0e5 * std::sin(w * t + 0.3), 1e-9 * 2.0e5);
    // Central difference, truncation ~ A w^3 h^2 / 6 ~ 1e-4 relative at h = 1e-9.
    const double h = 1e-9;
    const double fd = (p.pressure(t + h) - p.pressure(t - h)) / (2.0 * h);
    EXPECT_NEAR(p.at(t).rate_pa_s, fd, 1e-5 * 2.0e5 * w);
  }
  // Rarefaction first: p < 0 just after t = 0 with zero phase.
  d.harmonic.phase_rad = 0.0;
  EXPECT_LT(PrescribedPressure(d).pressure(1e-7), 0.0);
}

TEST(PrescribedPressure, TableInterpolatesLinearlyAndHoldsItsEnds) {
  PressureDrive d;
  d.waveform = PressureDrive::Waveform::kTable;
  d.table.time_s = {1e-6, 2e-6, 4e-6};
  d.table.pressure_pa = {100.0, 300.0, -100.0};
  const PrescribedPressure p(d);
  EXPECT_DOUBLE_EQ(p.pressure(0.0), 100.0);  // held before the table
  EXPECT_DOUBLE_EQ(p.at(0.0).rate_pa_s, 0.0);
  EXPECT_DOUBLE_EQ(p.pressure(1e-6), 100.0);     // on a point
  EXPECT_NEAR(p.pressure(1.5e-6), 200.0, 1e-9);  // mid-segment
  EXPECT_NEAR(p.at(1.5e-6).rate_pa_s, 2e8, 1e-3);
  EXPECT_NEAR(p.pressure(3e-6), 100.0, 1e-9);
  EXPECT_NEAR(p.at(3e-6).rate_pa_s, -2e8, 1e-3);
  EXPECT_DOUBLE_EQ(p.pressure(4e-6), -100.0);
  EXPECT_DOUBLE_EQ(p.pressure(1.0), -100.0);  // held after the table
  EXPECT_DOUBLE_EQ(p.at(1.0).rate_pa_s, 0.0);

  PressureDrive none;
  EXPECT_EQ(PrescribedPressure(none).pressure(1e-5), 0.0);
  EXPECT_EQ(PrescribedPressure(none).at(1e-5).rate_pa_s, 0.0);
}

// ---------------------------------------------------------------------------
// Kernels.

TEST(BubbleKernels, RayleighPlessetMatchesTheEquationOfPhysicsMd) {
  const ReferenceLiquid al;
  Scene s = make_scene({});
  s.melt.vapour_pressure_pa = 1500.0;
  ReferenceLiquid ref = al;
  ref.p_v = 1500.0;
  const BubbleParameters b = make_bubble_parameters(s.melt, s.bubbles);
  for (double r : {0.2e-6, 5e-6, 10e-6, 40e-6}) {
    for (double v : {-300.0, -1.0, 0.0, 2.0, 50.0}) {
      const double expected = ref.rp_acceleration(r, v, 3.0e4, 2.0e3);
      // Same formula, different code: agreement to rounding (1e-12 relative).
      EXPECT_NEAR(rayleigh_plesset_acceleration(b, r, v, 3.0e4, 2.0e3), expected,
                  1e-12 * std::abs(expected));
    }
  }
}

TEST(BubbleKernels, KellerMiksisSatisfiesItsUnrearrangedEquation) {
  // Plug the kernel's R'' back into the standard form with the full
  // dp_B/dt (including -4 mu R''/R): the residual must vanish. Checks that
  // moving the viscous R'' term to the left side was done right.
  const Scene s = make_scene({});
  const BubbleParameters b = make_bubble_parameters(s.melt, s.bubbles);
  const double rho = b.density, c = b.sound_speed, mu = b.viscosity, sg = b.surface_tension;
  for (double r : {0.5e-6, 10e-6, 60e-6}) {
    for (double v : {-900.0, -20.0, 0.0, 5.0, 300.0}) {
      const double p = -4.0e4, p_inf = 1.0e3;
      const double a = keller_miksis_acceleration(b, r, v, p, p_inf);
      const double p_g = b.gas_pressure_at_rest * std::pow(b.equilibrium_radius / r, 3.0 * 1.4);
      const double p_B = p_g + b.vapour_pressure - 2.0 * sg / r - 4.0 * mu * v / r;
      const double dp_B = -3.0 * 1.4 * p_g * v / r + 2.0 * sg * v / (r * r) +
                          4.0 * mu * v * v / (r * r) - 4.0 * mu * a / r;
      const double lhs = (1.0 - v / c) * r * a + 1.5 * (1.0 - v / (3.0 * c)) * v * v;
      const double rhs =
          (1.0 + v / c) * (p_B - (b.ambient_pressure + p_inf + p)) / rho + r / (rho * c) * dp_B;
      // Residual relative to the largest term, rounding-level (1e-10).
      const double scale = std::abs(r * a) + v * v + std::abs(p_B) / rho + 1.0;
      EXPECT_NEAR(lhs, rhs, 1e-10 * scale) << "R = " << r << ", R' = " << v;
    }
  }
}

TEST(BubbleKernels, KellerMiksisTendsToRayleighPlessetAsSoundSpeedGrows) {
  Scene s = make_scene({});
  s.melt.sound_speed_m_s = 1e14;
  const BubbleParameters b = make_bubble_parameters(s.melt, s.bubbles);
  for (double r : {0.5e-6, 10e-6, 60e-6}) {
    for (double v : {-900.0, 0.0, 300.0}) {
      const double rp = rayleigh_plesset_acceleration(b, r, v, 2e4, 0.0);
      const double km = keller_miksis_acceleration(b, r, v, 2e4, 0.0);
      // Corrections are O(R'/c) ~ 1e-11 and O(mu/(rho c R)) ~ 1e-12.
      EXPECT_NEAR(km, rp, 1e-9 * std::abs(rp) + 1e-6);
    }
  }
}

// ---------------------------------------------------------------------------
// 1. At rest it stays at rest.

TEST(SingleBubble, StaysAtRestWithoutDrive) {
  struct Case {
    const char* label;
    double sigma, mu, p_v;
    const char* model;
  };
  for (const Case& k : {Case{"clean gas", 0.0, 0.0, 0.0, "rayleigh_plesset"},
                        Case{"Al sigma and mu", 0.860, 1.0e-3, 0.0, "rayleigh_plesset"},
                        Case{"Al with vapour", 0.860, 1.0e-3, 3.0e3, "rayleigh_plesset"},
                        Case{"Al, Keller-Miksis", 0.860, 1.0e-3, 0.0, "keller_miksis"}}) {
    SceneSpec spec;
    spec.liquid.sigma = k.sigma;
    spec.liquid.mu = k.mu;
    spec.liquid.p_v = k.p_v;
    spec.model = k.model;
    const double period = 2.0 * kPi / spec.liquid.w0();
    spec.end_time = 200.0 * period;  // many natural periods
    spec.sample_interval = period / 4.0;
    const auto r = run(spec);
    ASSERT_FALSE(r->error) << *r->error;
    const double r0 = spec.liquid.r0;
    // The equilibrium is exact up to rounding of p_g0 (~1e-16 relative); any
    // error in the p_g0 convention or the drive bookkeeping would show at
    // 1e-3 or more. Bound: 1e-12 relative.
    EXPECT_LT(max_abs_deviation(r->radius(), r0) / r0, 1e-12) << k.label;
    EXPECT_LT(max_abs_deviation(r->velocity(), 0.0) / (r0 * spec.liquid.w0()), 1e-12) << k.label;
    EXPECT_EQ(r->radius().size(), 801u) << k.label;
  }
}

TEST(SingleBubble, StaticPressureCompressesToTheEquilibriumRadius) {
  // With p_inf the new rest radius solves
  //   p_g0 (R0/R)^(3 kappa) + p_v - 2 sigma / R = p_0 + p_inf,
  // found here by bisection. A large viscosity damps the ring-down fast
  // (b = 0.5 w0 gives decay e^-(b t), here e^-60 by the end).
  SceneSpec spec;
  const double w0 = spec.liquid.w0();
  spec.liquid.mu = 0.25 * w0 * spec.liquid.rho * spec.liquid.r0 * spec.liquid.r0;
  spec.static_pressure = 5.0e4;
  spec.end_time = 60.0 / spec.liquid.b();
  spec.sample_interval = spec.end_time / 100.0;
  const ReferenceLiquid& l = spec.liquid;
  auto imbalance = [&](double radius) {
    return l.p_g0() * std::pow(l.r0 / radius, 3.0 * l.kappa) + l.p_v - 2.0 * l.sigma / radius -
           l.p0 - spec.static_pressure;
  };
  double lo = 0.5 * l.r0, hi = l.r0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (imbalance(mid) > 0.0 ? lo : hi) = mid;
  }
  const double r_eq = 0.5 * (lo + hi);
  const auto r = run(spec);
  ASSERT_FALSE(r->error) << *r->error;
  // Remaining ring-down ~ e^-60 and integration error ~ rtol: 1e-7 relative.
  EXPECT_NEAR(r->radius().back(), r_eq, 1e-7 * r_eq);
  EXPECT_LT(r_eq, 0.97 * l.r0);  // the check is not trivially R0 (r_eq = 0.955 R0)
}

// ---------------------------------------------------------------------------
// 2. Free small oscillation at the linear natural frequency.

TEST(SingleBubble, FreeSmallOscillationRingsAtTheLinearFrequency) {
  struct Case {
    const char* label;
    double sigma, mu;
  };
  const ReferenceLiquid al;
  // mu for b = 0.3 w0: there sqrt(w0^2 - b^2) is 4.6% below w0, so this
  // case tells the damped frequency from the undamped one at 1%.
  const double mu_heavy = 0.3 * al.w0() * al.rho * al.r0 * al.r0 / 2.0;
  for (const Case& k : {Case{"Al (R0 = 10 um)", 0.860, 1.0e-3}, Case{"Minnaert", 0.0, 0.0},
                        Case{"heavily damped", 0.860, mu_heavy}}) {
    SceneSpec spec;
    spec.liquid.sigma = k.sigma;
    spec.liquid.mu = k.mu;
    const double w0 = spec.liquid.w0();
    const double b = spec.liquid.b();
    const double wd = std::sqrt(w0 * w0 - b * b);
    const double period = 2.0 * kPi / wd;
    spec.initial_radius = spec.liquid.r0 * (1.0 + 1e-4);
    spec.end_time = (b > 0.1 * w0 ? 4.0 : 20.0) * period;
    spec.sample_interval = period / 400.0;
    spec.rtol = 1e-11;  // the heavily damped ring-down falls to ~1e-7 of R0
    const auto r = run(spec);
    ASSERT_FALSE(r->error) << *r->error;
    const std::vector<double> zc = zero_crossings(r->t(), r->radius(), spec.liquid.r0);
    ASSERT_GE(zc.size(), 6u) << k.label;
    // Successive zero crossings of a damped sinusoid are pi / w_d apart.
    const double measured = kPi * static_cast<double>(zc.size() - 1) / (zc.back() - zc.front());
    // Linear theory holds to O(epsilon^2) = 1e-8 at a 1e-4 displacement;
    // crossing interpolation at 400 samples/period adds < 1e-5. Required: 1%.
    EXPECT_NEAR(measured, wd, 0.01 * wd) << k.label;
    // The real accuracy is far better; a tighter bound guards regressions.
    EXPECT_NEAR(measured, wd, 1e-4 * wd) << k.label;
  }
}

// ---------------------------------------------------------------------------
// 3. Small-amplitude forced response vs linear theory.

TEST(SingleBubble, SmallForcedResponseMatchesLinearTheory) {
  // Linearised RP with R = R0 (1 + x): x'' + 2 b x' + w0^2 x = -p / (rho R0^2)
  // and p = -P_a sin(w t): x = |x| sin(w t - phi) with
  //   |x| = (P_a / (rho R0^2)) / sqrt((w0^2 - w^2)^2 + (2 b w)^2),
  //   phi = atan2(2 b w, w0^2 - w^2).
  struct Case {
    const char* label;
    double frequency_ratio;  // w / w0
    double mu;
  };
  const ReferenceLiquid al;
  for (const Case& k : {Case{"below resonance", 0.5, al.mu}, Case{"above resonance", 2.0, al.mu},
                        Case{"at resonance, damping-controlled", 1.0, 10.0 * al.mu}}) {
    SceneSpec spec;
    spec.liquid.mu = k.mu;
    const ReferenceLiquid& l = spec.liquid;
    const double w0 = l.w0(), b = l.b();
    const double w = k.frequency_ratio * w0;
    const double pa = 1e-4 * l.p0;
    spec.drive_amplitude = pa;
    spec.drive_frequency = w / (2.0 * kPi);
    const double period = 2.0 * kPi / w;
    // Start from rest; the free transient decays as e^(-b t). Settle for
    // 10 / b (e^-10 = 5e-5 of the transient left), then fit 20 periods.
    const int settle_periods = static_cast<int>(std::ceil(10.0 / b / period));
    const int fit_periods = 20;
    const int samples_per_period = 64;
    spec.end_time = (settle_periods + fit_periods) * period;
    spec.sample_interval = period / samples_per_period;
    spec.rtol = 1e-10;
    const auto r = run(spec);
    ASSERT_FALSE(r->error) << *r->error;

    // Discrete Fourier projection on sin(w t), cos(w t) over whole periods:
    // exact for uniform samples, blind to the mean and to harmonics.
    const std::size_t n = static_cast<std::size_t>(fit_periods * samples_per_period);
    const std::vector<double>& t = r->t();
    const std::vector<double>& radius = r->radius();
    ASSERT_GT(radius.size(), n);
    double s_sin = 0.0, s_cos = 0.0;
    for (std::size_t i = radius.size() - n; i < radius.size(); ++i) {
      const double x = radius[i] / l.r0 - 1.0;
      s_sin += x * std::sin(w * t[i]);
      s_cos += x * std::cos(w * t[i]);
    }
    const double a_sin = 2.0 * s_sin / static_cast<double>(n);
    const double a_cos = 2.0 * s_cos / static_cast<double>(n);
    const double amplitude = std::hypot(a_sin, a_cos);
    const double phase = std::atan2(-a_cos, a_sin);

    const double forcing = pa / (l.rho * l.r0 * l.r0);
    const double expected =
        forcing / std::sqrt(std::pow(w0 * w0 - w * w, 2) + std::pow(2.0 * b * w, 2));
    const double expected_phase = std::atan2(2.0 * b * w, w0 * w0 - w * w);
    // Nonlinear corrections are O(|x|) <= 1.3e-4 and the transient left is
    // < 1e-4: required 1% on the amplitude.
    EXPECT_NEAR(amplitude, expected, 0.01 * expected) << k.label;
    // Phase: 0 below, pi/2 at, pi above resonance; 0.01 rad.
    EXPECT_NEAR(phase, expected_phase, 0.01) << k.label;
  }
}

// ---------------------------------------------------------------------------
// 4. Order of the method and convergence of the tolerance knob.

// Classic RK4, fixed step, on the test's own RP (no drive): the reference.
std::vector<double> reference_radius(const ReferenceLiquid& l, double r_start, double step,
                                     int steps_per_sample, int samples) {
  auto f = [&](double r, double v, double& dr, double& dv) {
    dr = v;
    dv = l.rp_acceleration(r, v, 0.0);
  };
  std::vector<double> out = {r_start};
  double r = r_start, v = 0.0;
  for (int s = 0; s < samples; ++s) {
    for (int i = 0; i < steps_per_sample; ++i) {
      double k1r, k1v, k2r, k2v, k3r, k3v, k4r, k4v;
      f(r, v, k1r, k1v);
      f(r + 0.5 * step * k1r, v + 0.5 * step * k1v, k2r, k2v);
      f(r + 0.5 * step * k2r, v + 0.5 * step * k2v, k3r, k3v);
      f(r + step * k3r, v + step * k3v, k4r, k4v);
      r += step / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
      v += step / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    out.push_back(r);
  }
  return out;
}

// Least-squares slope of log(y) against log(x).
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST(RungeKuttaMerson, FixedStepHalvingShowsFourthOrder) {
  // y' = 1 + y^2, y(0) = 0 has y = tan(t); integrate to t = 1. A nonlinear
  // problem, so Merson shows its general order 4 (it is higher on some
  // linear problems).
  auto f = [](double, const OdeState<1>& y) { return OdeState<1>{1.0 + y[0] * y[0]}; };
  std::vector<double> errors;
  for (int n : {10, 20, 40, 80}) {
    OdeState<1> y = {0.0};
    const double h = 1.0 / n;
    for (int i = 0; i < n; ++i) y = merson_step<1>(f, i * h, y, h).state;
    errors.push_back(std::abs(y[0] - std::tan(1.0)));
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double ratio = errors[i - 1] / errors[i];
    // Order 4 halves to 1/16; the pre-asymptotic band 13.5 .. 18.5.
    EXPECT_GT(ratio, 13.5) << "halving " << i;
    EXPECT_LT(ratio, 18.5) << "halving " << i;
  }
}

// Merson's estimate E is O(h^5) only for linear problems with constant
// coefficients; in general it is O(h^4), one order below the true local
// error O(h^5), so it overestimates more the smaller the step (safe side).
// This decides the slope of the tolerance convergence test below.
struct EstimateSample {
  double true_error, estimate;
};
template <class F, class Exact>
std::vector<EstimateSample> one_step_errors(const F& f, const Exact& exact, double t0,
                                            const std::vector<double>& steps) {
  std::vector<EstimateSample> out;
  for (double h : steps) {
    const MersonTrial<1> trial = merson_step<1>(f, t0, OdeState<1>{exact(t0)}, h);
    out.push_back({std::abs(trial.state[0] - exact(t0 + h)), std::abs(trial.error_estimate[0])});
  }
  return out;
}

TEST(RungeKuttaMerson, ErrorEstimateIsConservativeAndOfTheExpectedOrder) {
  const std::vector<double> steps = {0.04, 0.02, 0.01};
  // Nonlinear: y' = 1 + y^2, y = tan t.
  const auto nonlinear =
      one_step_errors([](double, const OdeState<1>& y) { return OdeState<1>{1.0 + y[0] * y[0]}; },
                      [](double t) { return std::tan(t); }, 0.8, steps);
  // Linear: y' = -2 y, y = exp(-2 t).
  const auto linear =
      one_step_errors([](double, const OdeState<1>& y) { return OdeState<1>{-2.0 * y[0]}; },
                      [](double t) { return std::exp(-2.0 * t); }, 0.3, steps);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    // Never below the true local error: the controller errs on the safe side.
    EXPECT_GE(nonlinear[i].estimate, nonlinear[i].true_error) << "h = " << steps[i];
    EXPECT_GE(linear[i].estimate, linear[i].true_error) << "h = " << steps[i];
  }
  for (std::size_t i = 1; i < steps.size(); ++i) {
    // Halving h: the true error falls as h^5 (ratio 32, band 28 .. 36) ...
    const double true_ratio = nonlinear[i - 1].true_error / nonlinear[i].true_error;
    EXPECT_GT(true_ratio, 28.0);
    EXPECT_LT(true_ratio, 36.0);
    // ... the estimate as h^4 on the nonlinear problem (16, band 14 .. 18.5)
    const double nonlinear_ratio = nonlinear[i - 1].estimate / nonlinear[i].estimate;
    EXPECT_GT(nonlinear_ratio, 14.0);
    EXPECT_LT(nonlinear_ratio, 18.5);
    // ... and as h^5 on the linear one (32, band 28 .. 36).
    const double linear_ratio = linear[i - 1].estimate / linear[i].estimate;
    EXPECT_GT(linear_ratio, 28.0);
    EXPECT_LT(linear_ratio, 36.0);
  }
}

TEST(RungeKuttaMerson, GlobalErrorConvergesWithTheToleranceKnob) {
  // Nonlinear free oscillation from R = 1.5 R0 at rest (Al, no drive) over
  // about 4 oscillations. Reference: classic RK4 with 20000 fixed steps per
  // natural period (error ~1e-14 R0, checked below by step halving).
  SceneSpec spec;
  const ReferenceLiquid& l = spec.liquid;
  const double period = 2.0 * kPi / l.w0();
  const int samples = 160;
  const int steps_per_sample = 400;
  spec.initial_radius = 1.5 * l.r0;
  spec.sample_interval = 4.0 * period / samples;
  spec.end_time = samples * spec.sample_interval;
  spec.max_step = period;  // let the tolerance, not the ceiling, set the step
  const double ref_step = spec.sample_interval / steps_per_sample;
  const std::vector<double> ref =
      reference_radius(l, spec.initial_radius, ref_step, steps_per_sample, samples);
  const std::vector<double> ref_half =
      reference_radius(l, spec.initial_radius, ref_step / 2.0, 2 * steps_per_sample, samples);
  const double ref_error = max_abs_deviation(
      [&] {
        std::vector<double> d(ref.size());
        for (std::size_t i = 0; i < d.size(); ++i) d[i] = ref[i] - ref_half[i];
        return d;
      }(),
      0.0);

  std::vector<double> tolerances = {1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
  std::vector<double> errors;
  for (double tol : tolerances) {
    spec.rtol = tol;
    const auto r = run(spec);
    ASSERT_FALSE(r->error) << *r->error;
    ASSERT_EQ(r->radius().size(), ref.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      worst = std::max(worst, std::abs(r->radius()[i] - ref[i]));
    }
    errors.push_back(worst / l.r0);
  }
  // The reference must be far more accurate than the best run measured.
  EXPECT_LT(ref_error / l.r0, 1e-3 * *std::min_element(errors.begin(), errors.end()));
  const double slope = log_log_slope(tolerances, errors);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    std::printf("  rtol %.0e: max |R - R_ref| / R0 = %.3e\n", tolerances[i], errors[i]);
  }
  std::printf("  log-log slope %.3f\n", slope);
  // Error-per-step control of a 4th-order method: global error ~ h^4.
  // With an estimate E ~ h^5 (linear problems) h ~ tol^(1/5) and the slope
  // is 4/5; Merson's E is ~ h^4 on nonlinear problems (test above), then
  // h ~ tol^(1/4) and the slope is 1. This oscillation is nonlinear (the
  // radius swings 1.5 R0 .. 0.6 R0) and gives ~0.97. Accepted band
  // 0.75 .. 1.1: both limits with pre-asymptotic margin; a slope outside
  // means the controller or the order is broken (e.g. an order-3 update
  // would give 3/4 or less, a controller ignoring the tolerance ~0).
  EXPECT_GT(slope, 0.75);
  EXPECT_LT(slope, 1.1);
  // And the knob means what it says: error within a few hundred x rtol.
  for (std::size_t i = 0; i < errors.size(); ++i) EXPECT_LT(errors[i], 1e3 * tolerances[i]);
}

// ---------------------------------------------------------------------------
// 5. Keller-Miksis vs Rayleigh-Plesset.

TEST(SingleBubble, KellerMiksisReducesToRayleighPlessetForIncompressibleLiquid) {
  SceneSpec spec;
  spec.liquid.c = 1e12;           // effectively incompressible
  spec.drive_amplitude = 0.15e6;  // just below the inertial (Blake) threshold
  spec.end_time = 2.0 / spec.drive_frequency;
  spec.sample_interval = 1.0 / (100.0 * spec.drive_frequency);
  spec.rtol = 1e-10;
  const auto rp = run(spec);
  spec.model = "keller_miksis";
  const auto km = run(spec);
  ASSERT_FALSE(rp->error) << *rp->error;
  ASSERT_FALSE(km->error) << *km->error;
  ASSERT_EQ(rp->radius().size(), km->radius().size());
  // The radius swings by +-35% here (a nonlinear test, not a linear one).
  EXPECT_GT(rp->report.summary.at("bubble.radius_max_m"), 1.3 * spec.liquid.r0);
  // 1/c corrections ~ |R'|/c ~ 1e-12; the two runs take different steps,
  // each with error ~1e-10 R0: bound 1e-8 R0.
  for (std::size_t i = 0; i < rp->radius().size(); ++i) {
    ASSERT_NEAR(km->radius()[i], rp->radius()[i], 1e-8 * spec.liquid.r0) << "sample " << i;
  }
}

TEST(SingleBubble, KellerMiksisWallSpeedStaysBelowRayleighPlesset) {
  // Liquid compressibility radiates energy and limits the wall speed: at
  // the same drive KM's peak |dR/dt| is lower than RP's. Below the inertial
  // threshold (0.15 MPa) by a few percent (acoustic radiation damping),
  // beyond it (0.2 MPa, inertial collapse) by orders of magnitude.
  struct Case {
    double amplitude, max_ratio;
  };
  for (const Case& k : {Case{0.15e6, 0.98}, Case{0.2e6, 0.1}}) {
    SceneSpec spec;
    spec.drive_amplitude = k.amplitude;
    spec.end_time = 2.0 / spec.drive_frequency;
    spec.sample_interval = 1.0 / (40.0 * spec.drive_frequency);
    const auto rp = run(spec);
    spec.model = "keller_miksis";
    const auto km = run(spec);
    ASSERT_FALSE(rp->error) << *rp->error;
    ASSERT_FALSE(km->error) << *km->error;
    const double v_rp = rp->report.summary.at("bubble.wall_velocity_max_abs_m_s");
    const double v_km = km->report.summary.at("bubble.wall_velocity_max_abs_m_s");
    std::printf("  max |dR/dt| at %.2f MPa: RP %.4g m/s, KM %.4g m/s\n", k.amplitude / 1e6, v_rp,
                v_km);
    EXPECT_LT(v_km, k.max_ratio * v_rp) << k.amplitude << " Pa";
  }
}

// ---------------------------------------------------------------------------
// 6. Hard cases.

void expect_clean_samples(const RunResult& r, const char* label) {
  EXPECT_EQ(r.sink.non_finite_values(), 0u) << label;
  for (double radius : r.radius()) ASSERT_GT(radius, 0.0) << label;
}

void expect_clear_failure(const RunResult& r, const char* label) {
  ASSERT_TRUE(r.error);
  // The message says what, where and in which state.
  EXPECT_NE(r.error->find("t = "), std::string::npos) << label << ": " << *r.error;
  EXPECT_NE(r.error->find("R = "), std::string::npos) << label << ": " << *r.error;
  EXPECT_NE(r.error->find("dR/dt = "), std::string::npos) << label << ": " << *r.error;
  EXPECT_GT(r.error_time_s, 0.0) << label;
}

TEST(SingleBubbleHardCases, MicronBubbleAtMegapascalDriveStaysFiniteOrFailsClearly) {
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    for (double amplitude : {3e6, 5e6}) {
      SceneSpec spec;
      spec.liquid.r0 = 1e-6;
      spec.model = model;
      spec.drive_amplitude = amplitude;
      spec.end_time = 4.0 / spec.drive_frequency;
      spec.sample_interval = 1.0 / (40.0 * spec.drive_frequency);
      const auto r = run(spec);
      const std::string label = std::string(model) + " at " + std::to_string(amplitude) + " Pa";
      expect_clean_samples(*r, label.c_str());
      std::printf(
          "  %s: %s, R %.3g..%.3g m, max |dR/dt| %.3g m/s, steps %.0f + %.0f rejected, "
          "%.3f s\n",
          label.c_str(), r->error ? "SolverError" : "completed",
          r->report.summary.at("bubble.radius_min_m"), r->report.summary.at("bubble.radius_max_m"),
          r->report.summary.at("bubble.wall_velocity_max_abs_m_s"),
          r->report.summary.at("bubble.steps_accepted"),
          r->report.summary.at("bubble.steps_rejected"), r->wall_s);
      if (r->error) {
        expect_clear_failure(*r, label.c_str());
        std::printf("    %s\n", r->error->c_str());
      } else {
        EXPECT_EQ(r->t().back(), spec.end_time);
      }
      EXPECT_LT(r->wall_s, 5.0) << label;  // never a hang
    }
  }
}

TEST(SingleBubbleHardCases, InertialCollapseKeepsTheRayleighCollapseTime) {
  // R(0) = 10 R0 at rest, no drive, no surface tension or viscosity: the
  // gas (6 Pa at 10 R0) is negligible until the very end, so the first
  // minimum comes at the Rayleigh collapse time 0.91468 R_max sqrt(rho / p0).
  for (const char* model : {"rayleigh_plesset", "keller_miksis"}) {
    SceneSpec spec;
    spec.model = model;
    spec.liquid.sigma = 0.0;
    spec.liquid.mu = 0.0;
    const double r_max = 10.0 * spec.liquid.r0;
    const double t_collapse = analysis::rayleigh_collapse_time_s(r_max, spec.liquid.rho, spec.liquid.p0);
    spec.initial_radius = r_max;
    spec.end_time = 1.2 * t_collapse;
    spec.sample_interval = t_collapse / 2000.0;
    const auto r = run(spec);
    ASSERT_FALSE(r->error) << *r->error;
    expect_clean_samples(*r, model);
    const auto& radius = r->radius();
    const std::size_t i_min =
        static_cast<std::size_t>(std::min_element(radius.begin(), radius.end()) - radius.begin());
    const double t_min = r->t()[i_min];
    std::printf(
        "  %s: collapse at %.5g s (Rayleigh %.5g s), R_min %.3g m, max |dR/dt| %.3g m/s, "
        "%.0f steps\n",
        model, t_min, t_collapse, r->report.summary.at("bubble.radius_min_m"),
        r->report.summary.at("bubble.wall_velocity_max_abs_m_s"),
        r->report.summary.at("bubble.steps_accepted"));
    if (std::string(model) == "rayleigh_plesset") {
      // Incompressible: the Rayleigh time to the sampling resolution and the
      // gas cushion's last instants (0.2%).
      EXPECT_NEAR(t_min, t_collapse, 2e-3 * t_collapse);
    } else {
      // Compressibility changes the last stage only: within 2%.
      EXPECT_NEAR(t_min, t_collapse, 2e-2 * t_collapse);
    }
    EXPECT_LT(r->report.summary.at("bubble.radius_min_m"), 0.1 * spec.liquid.r0);
  }
}

TEST(SingleBubbleHardCases, AbsurdStepFloorFailsWithAClearError) {
  // min_step_s = 1e-9 s (the largest the validation allows) cannot follow a
  // collapse: a SolverError naming the floor, never NaN and never a hang.
  SceneSpec spec;
  spec.initial_radius = 10.0 * spec.liquid.r0;
  spec.end_time = 30e-6;
  spec.sample_interval = 1e-8;
  spec.min_step = 1e-9;
  const auto r = run(spec);
  expect_clear_failure(*r, "min_step_s = 1e-9");
  EXPECT_NE(r->error->find("min_step_s"), std::string::npos) << *r->error;
  EXPECT_LT(r->error_time_s, spec.end_time);
  expect_clean_samples(*r, "min_step_s = 1e-9");
  // The samples before the failure reached the sink (partial results).
  ASSERT_FALSE(r->t().empty());
  EXPECT_LE(r->t().back(), r->error_time_s);
  EXPECT_LT(r->wall_s, 1.0);
}

TEST(SingleBubbleHardCases, StepLimitFailsWithAClearError) {
  Scene scene = make_scene({});
  scene.numerics.bubble.max_step_count = 1000;
  scene.end_time_s = 1e-3;
  RunResult r;
  RunControl control;
  run_into(scene, control, r);
  ASSERT_TRUE(r.error);
  EXPECT_NE(r.error->find("max_step_count"), std::string::npos) << *r.error;
  EXPECT_EQ(r.sink.non_finite_values(), 0u);
}

TEST(SingleBubbleHardCases, RayleighPlessetRecordsLeavingItsRangeOfValidity) {
  // docs/physics.md: at 0.5 MPa a 10 um bubble collapses with |dR/dt| >> c
  // under RP. One warning, naming the model, the Mach number and the limit.
  SceneSpec spec;
  spec.drive_amplitude = 0.5e6;
  spec.end_time = 2.0 / spec.drive_frequency;
  spec.sample_interval = 1.0 / (40.0 * spec.drive_frequency);
  const auto r = run(spec);
  ASSERT_FALSE(r->error) << *r->error;
  ASSERT_EQ(r->report.warnings.size(), 1u);
  const std::string& w = r->report.warnings.front();
  EXPECT_NE(w.find("rayleigh_plesset"), std::string::npos) << w;
  EXPECT_NE(w.find("range of validity"), std::string::npos) << w;
  EXPECT_NE(w.find("valid below 0.1"), std::string::npos) << w;
  EXPECT_GT(r->report.summary.at("bubble.wall_mach_max"), 0.1);
  std::printf("  %s\n", w.c_str());

  // A gentle drive stays valid: no warning.
  spec.drive_amplitude = 0.1e6;
  const auto gentle = run(spec);
  EXPECT_TRUE(gentle->report.warnings.empty());
  EXPECT_LT(gentle->report.summary.at("bubble.wall_mach_max"), 0.1);
}

// ---------------------------------------------------------------------------
// Outputs, progress and stop.

TEST(SingleBubbleOutputs, SeriesSampleTimesAndSummaryAreConsistent) {
  SceneSpec spec;
  spec.drive_amplitude = 0.1e6;
  spec.end_time = 3.35e-5;      // not a multiple of the interval:
  spec.sample_interval = 1e-6;  // 34 intervals, the last one 0.5e-6 long
  const auto r = run(spec);
  ASSERT_FALSE(r->error) << *r->error;
  const MemorySink& sink = r->sink;
  EXPECT_EQ(sink.series_count(), 5u);
  EXPECT_EQ(sink.series("bubble/radius").unit, "m");
  EXPECT_EQ(sink.series("bubble/wall_velocity").unit, "m/s");
  EXPECT_EQ(sink.series("bubble/driving_pressure").unit, "Pa");
  EXPECT_EQ(sink.series("bubble/gas_pressure").unit, "Pa");
  EXPECT_EQ(sink.series("bubble/wall_mach").unit, "1");

  // t = 0 first, uniform spacing, the last sample exactly at end_time.
  const std::vector<double>& t = r->t();
  ASSERT_EQ(t.size(), 35u);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_EQ(t.back(), spec.end_time);
  for (std::size_t i = 1; i + 1 < t.size(); ++i) EXPECT_NEAR(t[i], i * 1e-6, 1e-18);

  const ReferenceLiquid& l = spec.liquid;
  const double w = 2.0 * kPi * spec.drive_frequency;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double radius = sink.values("bubble/radius")[i];
    const double v = sink.values("bubble/wall_velocity")[i];
    EXPECT_NEAR(sink.values("bubble/driving_pressure")[i],
                -spec.drive_amplitude * std::sin(w * t[i]), 1e-6);
    const double p_gas = l.p_g0() * std::pow(l.r0 / radius, 3.0 * l.kappa);
    EXPECT_NEAR(sink.values("bubble/gas_pressure")[i], p_gas, 1e-12 * p_gas);
    EXPECT_NEAR(sink.values("bubble/wall_mach")[i], std::abs(v) / l.c, 1e-15);
    for (const char* name :
         {"radius", "wall_velocity", "driving_pressure", "gas_pressure", "wall_mach"}) {
      EXPECT_EQ(sink.times(std::string("bubble/") + name)[i], t[i]);
    }
  }
  // Extremes are over every step, so they bracket the samples.
  const auto& radius = r->radius();
  EXPECT_GE(r->report.summary.at("bubble.radius_max_m"),
            *std::max_element(radius.begin(), radius.end()));
  EXPECT_LE(r->report.summary.at("bubble.radius_min_m"),
            *std::min_element(radius.begin(), radius.end()));
  EXPECT_GT(r->report.summary.at("bubble.steps_accepted"), 0.0);
  EXPECT_GE(r->report.summary.at("bubble.steps_rejected"), 0.0);
  EXPECT_NEAR(r->report.summary.at("bubble.wall_mach_max"),
              r->report.summary.at("bubble.wall_velocity_max_abs_m_s") / l.c, 1e-15);
  EXPECT_EQ(r->report.sim_time_reached_s, spec.end_time);
  EXPECT_FALSE(r->report.cancelled);
  EXPECT_GE(r->report.stage_wall_time_s.at("bubble"), 0.0);
}

TEST(SingleBubbleOutputs, ProgressIsRateLimitedAndEndsAtOne) {
  SceneSpec spec;
  spec.drive_amplitude = 0.1e6;
  spec.end_time = 200.0 / spec.drive_frequency;
  spec.sample_interval = 1.0 / (40.0 * spec.drive_frequency);
  Scene scene = make_scene(spec);
  std::vector<ProgressSample> seen;
  RunControl control;
  control.progress_interval_s = 0.005;
  control.on_progress = [&](const ProgressSample& p) { seen.push_back(p); };
  RunResult r;
  run_into(scene, control, r);
  ASSERT_FALSE(r.error) << *r.error;
  ASSERT_FALSE(seen.empty());
  // At most one report per interval of wall time, plus the final one.
  EXPECT_LE(seen.size(), static_cast<std::size_t>(r.wall_s / 0.005) + 2);
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GE(seen[i].fraction, seen[i - 1].fraction);
  EXPECT_EQ(seen.back().fraction, 1.0);
  EXPECT_EQ(seen.back().stage, "bubble");
  EXPECT_EQ(seen.back().sim_time_s, spec.end_time);
  ASSERT_EQ(seen.back().observables.size(), 3u);
  EXPECT_EQ(seen.back().observables[0].first, "radius");
  EXPECT_EQ(seen.back().observables[0].second, r.radius().back());
}

TEST(SingleBubbleStop, StopFromAnotherThreadReturnsCancelledQuickly) {
  // 10 s of simulated time would take tens of seconds of wall time. With
  // 40 samples per period the stop is seen between sample intervals; with
  // a 5 s sample interval only the poll inside the step loop can see it.
  for (const double sample_interval : {1.0 / (40.0 * 17.7e3), 5.0}) {
    SceneSpec spec;
    spec.drive_amplitude = 0.1e6;
    spec.end_time = 10.0;
    spec.sample_interval = sample_interval;
    const Scene scene = make_scene(spec);
    RunResult r;
    RunControl control;
    std::atomic<bool> started{false};
    std::chrono::steady_clock::time_point requested;
    std::thread stopper([&] {
      while (!started.load()) std::this_thread::yield();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      requested = std::chrono::steady_clock::now();
      control.request_stop();
    });
    started = true;
    run_into(scene, control, r);
    const auto returned = std::chrono::steady_clock::now();
    stopper.join();
    const std::string label = "sample interval " + std::to_string(spec.sample_interval) + " s";
    EXPECT_FALSE(r.error) << label;
    EXPECT_TRUE(r.report.cancelled) << label;
    // "Within a fraction of a second": 0.2 s allows for a loaded machine.
    EXPECT_LT(std::chrono::duration<double>(returned - requested).count(), 0.2) << label;
    // What was computed reached the sink, consistently and without NaN.
    ASSERT_GE(r.t().size(), 1u) << label;
    EXPECT_EQ(r.sink.non_finite_values(), 0u) << label;
    EXPECT_EQ(r.report.sim_time_reached_s, r.t().back()) << label;
    EXPECT_LT(r.report.sim_time_reached_s, spec.end_time) << label;
    for (const char* name :
         {"radius", "wall_velocity", "driving_pressure", "gas_pressure", "wall_mach"}) {
      EXPECT_EQ(r.sink.times(std::string("bubble/") + name).size(), r.t().size()) << label;
    }
    EXPECT_GT(r.report.summary.at("bubble.steps_accepted"), 0.0) << label;
  }
}

TEST(SingleBubbleStop, StopBeforeTheRunReturnsAtOnce) {
  SceneSpec spec;
  spec.end_time = 10.0;
  RunResult r;
  RunControl control;
  control.request_stop();
  run_into(make_scene(spec), control, r);
  EXPECT_TRUE(r.report.cancelled);
  EXPECT_LE(r.t().size(), 1u);
  EXPECT_LT(r.wall_s, 0.1);
}

TEST(SingleBubbleStage, RefusesAnUnresolvedScene) {
  Scene scene = make_scene({});
  scene.numerics.bubble.max_step_s = kUnset;
  EXPECT_THROW(SingleBubbleStage{scene}, std::invalid_argument);
  scene = make_scene({});
  scene.effects.bubbles = "off";
  EXPECT_THROW(SingleBubbleStage{scene}, std::invalid_argument);
}

}  // namespace
}  // namespace sonodem
