// Physics tests of the per-cell bubble field (docs/physics.md section 3, one
// representative bubble per acoustic cell).
//
// References the field does not compute itself: the single-bubble stage
// (its own drive evaluation, sampling and run loop) for the two-time-scale
// coupling, the linear RP response written out here from docs/physics.md, and
// exact invariants (rest, empty cells, thread-count independence). Each
// tolerance is stated next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "bubble/bubble_field.hpp"
#include "bubble/bubble_models.hpp"
#include "bubble/bubble_parameters.hpp"
#include "bubble_stage/single_bubble_stage.hpp"
#include "core/solver_error.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

using test_support::MemorySink;
constexpr double kPi = std::numbers::pi;

// Liquid aluminium (the scene defaults, docs/physics.md section 1) with a chosen
// R0 and viscosity, and its linear constants written out here.
struct Liquid {
  double rho = 2375.0, c = 4600.0, mu = 1.0e-3, sigma = 0.860, p_v = 0.0, p0 = 101325.0;
  double kappa = 1.4, r0 = 10e-6;
  double p_g0() const { return p0 + 2.0 * sigma / r0 - p_v; }
  double w0() const {
    return std::sqrt((3.0 * kappa * p_g0() - 2.0 * sigma / r0) / (rho * r0 * r0));
  }
  double b() const { return 2.0 * mu / (rho * r0 * r0); }

  Melt melt() const {
    Melt m;
    m.density_kg_m3 = rho;
    m.sound_speed_m_s = c;
    m.viscosity_pa_s = mu;
    m.surface_tension_n_m = sigma;
    m.vapour_pressure_pa = p_v;
    m.ambient_pressure_pa = p0;
    return m;
  }
  Bubbles bubbles() const {
    Bubbles b;
    b.equilibrium_radius_m = r0;
    b.polytropic_exponent = kappa;
    return b;
  }
  BubbleParameters parameters() const { return make_bubble_parameters(melt(), bubbles()); }
};

struct FieldSpec {
  Liquid liquid;
  BubbleModel model = BubbleModel::kRayleighPlesset;
  double rtol = 1e-8;
  double min_step = 1e-22;
  double max_step = kUnset;  // 1/20 of the shorter of the natural and drive periods
  double drive_frequency = 17.7e3;
  std::int64_t max_substeps = 10'000'000;
};

BubbleFieldSettings settings_of(const FieldSpec& spec) {
  double max_step = spec.max_step;
  if (std::isnan(max_step)) {
    max_step = std::min(2.0 * kPi / spec.liquid.w0(), 1.0 / spec.drive_frequency) / 20.0;
  }
  return BubbleFieldSettings{spec.model, spec.liquid.parameters(), spec.rtol, spec.min_step,
                             max_step,   spec.max_substeps};
}

// p(t) = -A sin(w t + phase): the single-bubble stage's harmonic drive.
struct Harmonic {
  double amplitude, angular_frequency, phase = 0.0;
  double operator()(double t) const { return -amplitude * std::sin(angular_frequency * t + phase); }
};

// Drives a field for `steps` acoustic steps of dt with per-cell pressures
// pressure(cell, t); calls after_step(k, dphi) after step k (1-based).
void drive_field(
    BubbleField& field, double dt, std::int64_t steps,
    const std::function<double(std::size_t, double)>& pressure, int threads,
    const std::function<void(std::int64_t, const std::vector<double>&)>& after_step = nullptr) {
  const std::size_t n = field.size();
  std::vector<double> p_start(n), p_end(n), dphi(n);
  for (std::int64_t k = 0; k < steps; ++k) {
    const double t0 = static_cast<double>(k) * dt;
    const double t1 = static_cast<double>(k + 1) * dt;
    for (std::size_t c = 0; c < n; ++c) {
      p_start[c] = pressure(c, t0);
      p_end[c] = pressure(c, t1);
    }
    field.advance(t0, dt, p_start, p_end, dphi, threads);
    if (after_step) after_step(k + 1, dphi);
  }
}

void expect_finite_positive(const BubbleField& field, const std::string& label) {
  for (std::size_t c = 0; c < field.size(); ++c) {
    ASSERT_TRUE(std::isfinite(field.radius()[c]) && field.radius()[c] > 0.0) << label << " " << c;
    ASSERT_TRUE(std::isfinite(field.wall_velocity()[c])) << label << " " << c;
    ASSERT_TRUE(std::isfinite(field.void_fraction()[c])) << label << " " << c;
  }
}

// ---------------------------------------------------------------------------
// 1. The field against the single-bubble solver.

// R(t) of the single-bubble stage sampled every `interval` up to end_time.
std::vector<double> single_bubble_radius(const Liquid& l, BubbleModel model, const Harmonic& drive,
                                         double end_time, double interval, double rtol,
                                         double max_step) {
  Scene s;
  s.name = "reference";
  s.melt = l.melt();
  s.bubbles = l.bubbles();
  s.bubbles.initial_radius_m = l.r0;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = drive.amplitude;
  s.drive.harmonic.frequency_hz = drive.angular_frequency / (2.0 * kPi);
  s.drive.harmonic.phase_rad = drive.phase;
  s.effects.bubbles = std::string(bubble_model_keyword(model));
  s.end_time_s = end_time;
  s.outputs.sample_interval_s = interval;
  s.numerics.bubble.relative_tolerance = rtol;
  s.numerics.bubble.min_step_s = 1e-22;
  s.numerics.bubble.max_step_s = max_step;
  MemorySink sink;
  RunReport report;
  RunControl control;
  SingleBubbleStage stage(s);
  stage.declare_outputs(sink);
  sink.begin();
  stage.run(sink, control, report);
  return sink.values("bubble/radius");
}

TEST(BubbleField, ReproducesTheSingleBubbleSolverToTheInterpolationError) {
  // A 10 um bubble at 0.1 MPa, 17.7 kHz (the typical drive: below the
  // inertial threshold but nonlinear, the bubble swings to about 1.5 R0),
  // two drive periods, the same model and rtol = 1e-11 in both solvers
  // (integration error ~1e-15 m, far below the ~1e-11 m studied here).
  //
  // The field sees the drive only through its values at the acoustic step
  // ends, linearly interpolated in between. Over a step the interpolant's
  // mean is (p(t0) + p(t1)) / 2 = p(t_mid) cos(w dt / 2), the drive's is
  // p(t_mid) sinc(w dt / 2): for a harmonic drive the interpolation is, to
  // leading order, the same drive with its amplitude scaled by
  //   1 - eps,  eps = (w dt)^2 / 12
  // plus a zero-mean ripple at the step frequency 1/dt >> w0 / 2 pi that
  // the bubble filters out. So the bound is the single-bubble solver's own
  // sensitivity to that amplitude change,
  //   bound = max_t |R_single(t; A (1 - eps)) - R_single(t; A)|,
  // which holds the bubble's nonlinearity (the linear quasi-static estimate
  // R0 eps A / (rho R0^2 w0^2) = 1.1e-11 m is 2.7x too small here).
  // Required: the field's error within [0.9, 1.1] x bound, the field within
  // 1% of bound of the amplitude-scaled reference (what is left is the
  // ripple and O(dt^4); measured 0.1-0.3%), and halving dt cutting the
  // error 4x (second order): ratio in [3.8, 4.2].
  const Liquid l;
  const double amplitude = 0.1e6;
  const double w = 2.0 * kPi * 17.7e3;
  const Harmonic drive{amplitude, w};
  const double dt_coarse = 1e-7, dt_fine = 5e-8;
  const std::int64_t coarse_steps = 1130;  // 2 periods, a whole number of coarse steps
  const double end_time = static_cast<double>(coarse_steps) * dt_coarse;
  const double rtol = 1e-11;
  for (BubbleModel model : {BubbleModel::kRayleighPlesset, BubbleModel::kKellerMiksis}) {
    const char* label = bubble_model_keyword(model).data();
    FieldSpec spec;
    spec.model = model;
    spec.rtol = rtol;
    const BubbleFieldSettings settings = settings_of(spec);
    const std::vector<double> reference =
        single_bubble_radius(l, model, drive, end_time, dt_fine, rtol, settings.max_step_s);
    ASSERT_EQ(reference.size(), static_cast<std::size_t>(2 * coarse_steps + 1)) << label;

    double error[2] = {0.0, 0.0}, bound[2] = {0.0, 0.0}, residual[2] = {0.0, 0.0};
    for (int level = 0; level < 2; ++level) {
      const double dt = level == 0 ? dt_coarse : dt_fine;
      const std::int64_t steps = level == 0 ? coarse_steps : 2 * coarse_steps;
      const std::size_t stride = level == 0 ? 2 : 1;  // reference samples per field step
      const double eps = std::pow(w * dt, 2) / 12.0;
      const std::vector<double> scaled =
          single_bubble_radius(l, model, Harmonic{amplitude * (1.0 - eps), w}, end_time, dt_fine,
                               rtol, settings.max_step_s);
      ASSERT_EQ(scaled.size(), reference.size());
      const double n0 = 1e9;
      BubbleField field(settings, {n0});
      double phi_before = field.void_fraction()[0];
      const double phi0 = 4.0 / 3.0 * kPi * n0 * std::pow(l.r0, 3);
      EXPECT_NEAR(phi_before, phi0, 1e-14 * phi0);
      drive_field(
          field, dt, steps, [&](std::size_t, double t) { return drive(t); }, 1,
          [&](std::int64_t k, const std::vector<double>& dphi) {
            const std::size_t i = static_cast<std::size_t>(k) * stride;
            error[level] = std::max(error[level], std::abs(field.radius()[0] - reference[i]));
            bound[level] = std::max(bound[level], std::abs(scaled[i] - reference[i]));
            residual[level] = std::max(residual[level], std::abs(field.radius()[0] - scaled[i]));
            // dphi is the exact change of phi = 4/3 pi n0 R^3 over the step
            // (to rounding of phi, 1e-14 phi0), phi follows R.
            const double phi_after = field.void_fraction()[0];
            ASSERT_NEAR(dphi[0], phi_after - phi_before, 1e-14 * phi0) << label << " step " << k;
            ASSERT_NEAR(phi_after, 4.0 / 3.0 * kPi * n0 * std::pow(field.radius()[0], 3),
                        1e-14 * phi0);
            phi_before = phi_after;
          });
    }
    const double x_static = amplitude / (l.rho * l.r0 * l.r0 * l.w0() * l.w0());
    std::printf(
        "  %s: max |R_field - R_single| = %.4e m (dt = 1e-7 s), %.4e m (dt = 5e-8 s), ratio "
        "%.4f; bound (amplitude x (1 - (w dt)^2/12)) %.4e, %.4e m; residual %.2e, %.2e m; "
        "linear quasi-static estimate %.3e m\n",
        label, error[0], error[1], error[0] / error[1], bound[0], bound[1], residual[0],
        residual[1], l.r0 * x_static * std::pow(w * dt_coarse, 2) / 12.0);
    for (int level = 0; level < 2; ++level) {
      EXPECT_GT(error[level], 0.9 * bound[level]) << label << " level " << level;
      EXPECT_LT(error[level], 1.1 * bound[level]) << label << " level " << level;
      EXPECT_LT(residual[level], 0.01 * bound[level]) << label << " level " << level;
    }
    EXPECT_GT(error[0] / error[1], 3.8) << label;
    EXPECT_LT(error[0] / error[1], 4.2) << label;
  }
}

// ---------------------------------------------------------------------------
// 2. Rest.

TEST(BubbleField, ZeroPressureKeepsEveryCellAtRest) {
  // R = R0, dR/dt = 0, p = 0 is the equilibrium (p_g0 = p_0 + 2 sigma / R0
  // - p_v). Only rounding of the balance (~1e-16 p_0) drives anything:
  // required |R - R0| <= 1e-12 R0, |dphi| <= 1e-12 phi0 per step, over
  // 2000 acoustic steps of 5e-8 s (a tenth of a millisecond).
  for (BubbleModel model : {BubbleModel::kRayleighPlesset, BubbleModel::kKellerMiksis}) {
    for (double r0 : {1e-6, 10e-6, 100e-6}) {
      FieldSpec spec;
      spec.model = model;
      spec.liquid.r0 = r0;
      const std::vector<double> n0 = {1e9, 0.0, 3e7, 1e12, 5e10};
      BubbleField field(settings_of(spec), n0);
      double worst_dphi = 0.0;
      drive_field(
          field, 5e-8, 2000, [](std::size_t, double) { return 0.0; }, 2,
          [&](std::int64_t, const std::vector<double>& dphi) {
            for (std::size_t c = 0; c < n0.size(); ++c) {
              const double phi0 = 4.0 / 3.0 * kPi * n0[c] * r0 * r0 * r0;
              if (phi0 > 0.0)
                worst_dphi = std::max(worst_dphi, std::abs(dphi[c]) / phi0);
              else
                EXPECT_EQ(dphi[c], 0.0);
            }
          });
      const std::string label =
          std::string(bubble_model_keyword(model)) + ", R0 = " + std::to_string(r0);
      for (std::size_t c = 0; c < n0.size(); ++c) {
        EXPECT_NEAR(field.radius()[c], r0, 1e-12 * r0) << label << " cell " << c;
        // A velocity that moves R by < 1e-12 R0 in a natural period.
        EXPECT_LT(std::abs(field.wall_velocity()[c]), 1e-12 * r0 * spec.liquid.w0())
            << label << " cell " << c;
        const double phi0 = 4.0 / 3.0 * kPi * n0[c] * r0 * r0 * r0;
        EXPECT_NEAR(field.void_fraction()[c], phi0, 1e-12 * phi0) << label << " cell " << c;
        EXPECT_NEAR(field.bubble_pressure(c), spec.liquid.p_g0(), 1e-9 * spec.liquid.p_g0())
            << label;
      }
      EXPECT_LE(worst_dphi, 1e-12) << label;
      EXPECT_EQ(field.cells_out_of_validity(), 0u) << label;
      EXPECT_TRUE(std::isnan(field.first_out_of_validity_time_s())) << label;
    }
  }
}

// ---------------------------------------------------------------------------
// 3. Cells without bubbles.

TEST(BubbleField, CellsWithoutBubblesCostNothingAndGiveNoSource) {
  FieldSpec spec;
  const Harmonic drive{0.1e6, 2.0 * kPi * 17.7e3};
  // An empty field: no sub-step at all, dphi = 0 exactly, whatever the
  // pressure (3 MPa would make a bubble collapse violently).
  {
    const std::size_t n = 100'000;
    BubbleField empty(settings_of(spec), std::vector<double>(n, 0.0));
    const std::vector<double> p_start(n, -3e6), p_end(n, 3e6);
    std::vector<double> dphi(n, 1.0);
    double wall = 0.0;
    for (int k = 0; k < 100; ++k) {
      const auto start = std::chrono::steady_clock::now();
      empty.advance(k * 5e-8, 5e-8, p_start, p_end, dphi, 2);
      wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      for (double d : dphi) ASSERT_EQ(d, 0.0);
    }
    EXPECT_EQ(empty.substeps(), 0);
    for (std::size_t c = 0; c < empty.size(); c += 997) {
      EXPECT_EQ(empty.radius()[c], spec.liquid.r0);
      EXPECT_EQ(empty.wall_velocity()[c], 0.0);
      EXPECT_EQ(empty.void_fraction()[c], 0.0);
      EXPECT_EQ(empty.max_wall_mach()[c], 0.0);
    }
    // 100 calls on 1e5 empty cells write 1e7 zeros (~10 ms); integrating
    // them would take ~3 s (0.3 us per cell and step): 0.5 s is a generous
    // bound that only an accidental integration would break.
    std::printf("  100 advances of 1e5 empty cells: %.3f s\n", wall);
    EXPECT_LT(wall, 0.5);
  }
  // Mixed: two bubble cells among empty ones cost exactly twice one bubble
  // cell under the same pressure; the empty cells (under a pressure that
  // would destroy a bubble) stay untouched with dphi = 0 exactly.
  BubbleField one(settings_of(spec), {1e9});
  BubbleField mixed(settings_of(spec), {0.0, 1e9, 0.0, 0.0, 1e9, 0.0});
  std::vector<double> dphi_one;
  drive_field(
      one, 5e-8, 400, [&](std::size_t, double t) { return drive(t); }, 1);
  drive_field(
      mixed, 5e-8, 400,
      [&](std::size_t c, double t) { return (c == 1 || c == 4) ? drive(t) : 3e6; }, 2,
      [](std::int64_t, const std::vector<double>& dphi) {
        for (std::size_t c : {0, 2, 3, 5}) ASSERT_EQ(dphi[c], 0.0) << c;
      });
  EXPECT_GT(one.substeps(), 0);
  EXPECT_EQ(mixed.substeps(), 2 * one.substeps());
  EXPECT_EQ(mixed.radius()[1], one.radius()[0]);
  EXPECT_EQ(mixed.radius()[4], one.radius()[0]);
  for (std::size_t c : {0, 2, 3, 5}) {
    EXPECT_EQ(mixed.radius()[c], spec.liquid.r0);
    EXPECT_EQ(mixed.void_fraction()[c], 0.0);
    EXPECT_EQ(mixed.max_wall_mach()[c], 0.0);
  }
}

// ---------------------------------------------------------------------------
// 4. Thread-count independence.

TEST(BubbleField, ResultsAreBitIdenticalForAnyThreadCount) {
  // 1000 cells, each with its own amplitude (0.02..0.3 MPa: linear to
  // inertial, so the cost per cell is very uneven), phase and number density
  // (every 7th cell empty), 400 acoustic steps of 5e-8 s.
  const std::size_t n = 1000;
  std::vector<double> n0(n);
  for (std::size_t c = 0; c < n; ++c) n0[c] = c % 7 == 3 ? 0.0 : 1e8 * (1.0 + 0.01 * c);
  const double w = 2.0 * kPi * 17.7e3;
  auto pressure = [w](std::size_t c, double t) {
    const double amplitude = 0.02e6 + 0.28e6 * static_cast<double>((c * 37) % 1000) / 1000.0;
    return -amplitude * std::sin(w * t + 0.013 * static_cast<double>(c));
  };
  struct Run {
    std::vector<double> radius, velocity, phi, mach, dphi_sum;
    std::int64_t substeps;
    std::size_t invalid;
    double first_invalid;
  };
  auto run = [&](int threads) {
    FieldSpec spec;
    BubbleField field(settings_of(spec), n0);
    Run r;
    r.dphi_sum.assign(n, 0.0);
    drive_field(field, 5e-8, 400, pressure, threads,
                [&](std::int64_t, const std::vector<double>& dphi) {
                  for (std::size_t c = 0; c < n; ++c) r.dphi_sum[c] += dphi[c];
                });
    r.radius.assign(field.radius().begin(), field.radius().end());
    r.velocity.assign(field.wall_velocity().begin(), field.wall_velocity().end());
    r.phi.assign(field.void_fraction().begin(), field.void_fraction().end());
    r.mach.assign(field.max_wall_mach().begin(), field.max_wall_mach().end());
    r.substeps = field.substeps();
    r.invalid = field.cells_out_of_validity();
    r.first_invalid = field.first_out_of_validity_time_s();
    expect_finite_positive(field, "threads " + std::to_string(threads));
    return r;
  };
  const Run serial = run(1);
  for (int threads : {2, 3}) {
    const Run parallel = run(threads);
    // Bit-identical: EXPECT_EQ on doubles, no tolerance.
    for (std::size_t c = 0; c < n; ++c) {
      ASSERT_EQ(parallel.radius[c], serial.radius[c]) << threads << " threads, cell " << c;
      ASSERT_EQ(parallel.velocity[c], serial.velocity[c]) << threads << " threads, cell " << c;
      ASSERT_EQ(parallel.phi[c], serial.phi[c]) << threads << " threads, cell " << c;
      ASSERT_EQ(parallel.mach[c], serial.mach[c]) << threads << " threads, cell " << c;
      ASSERT_EQ(parallel.dphi_sum[c], serial.dphi_sum[c]) << threads << " threads, cell " << c;
    }
    EXPECT_EQ(parallel.substeps, serial.substeps) << threads;
    EXPECT_EQ(parallel.invalid, serial.invalid) << threads;
    EXPECT_EQ(parallel.first_invalid, serial.first_invalid) << threads;
  }
  // The cells really differ (not a trivially identical field).
  EXPECT_NE(serial.radius[0], serial.radius[1]);
  std::printf("  1000 cells x 400 steps: %lld sub-steps, %zu cells out of validity\n",
              static_cast<long long>(serial.substeps), serial.invalid);
}

TEST(BubbleField, AFailureNamesTheSameCellForAnyThreadCount) {
  // Several cells cannot follow their collapse with a step floor of 1e-12 s;
  // the error names the lowest of them whatever the partition into threads.
  // 400 cells, so that up to 4 threads get a block each (64 cells at least).
  FieldSpec spec;
  spec.min_step = 1e-12;
  const std::size_t n = 400;
  std::vector<double> n0(n, 1e9);
  auto pressure = [](std::size_t c, double t) {
    // Cells 170, 171, 350 are driven at 1 MPa (inertial collapse within the
    // first 100 kHz period), the rest at 10 kPa.
    const double amplitude = (c == 170 || c == 171 || c == 350) ? 1e6 : 1e4;
    return -amplitude * std::sin(2.0 * kPi * 100e3 * t);
  };
  std::optional<std::string> serial_message;
  for (int threads : {1, 2, 3, 4}) {
    BubbleField field(settings_of(spec), n0);
    try {
      drive_field(field, 5e-8, 400, pressure, threads);
      ADD_FAILURE() << "expected a SolverError with " << threads << " threads";
    } catch (const SolverError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("cell 170 "), std::string::npos) << message;
      if (!serial_message) serial_message = message;
      EXPECT_EQ(message, *serial_message) << threads << " threads";
    }
  }
}

// ---------------------------------------------------------------------------
// 5. Hard cases.

void expect_clear_failure(const SolverError& e, const std::string& cell, double end_time,
                          const std::string& label) {
  const std::string m = e.what();
  // "cell 2 (" names a given cell; an empty `cell` only asks for one.
  EXPECT_NE(m.find(cell.empty() ? std::string("cell ") : "cell " + cell + " "), std::string::npos)
      << label << ": " << m;
  EXPECT_NE(m.find("t = "), std::string::npos) << label << ": " << m;
  EXPECT_NE(m.find("R = "), std::string::npos) << label << ": " << m;
  EXPECT_NE(m.find("dR/dt = "), std::string::npos) << label << ": " << m;
  EXPECT_GE(e.sim_time_s(), 0.0) << label;
  EXPECT_LE(e.sim_time_s(), end_time) << label;
}

TEST(BubbleFieldHardCases, MicronBubblesAtMegapascalDriveStayFiniteOrFailClearly) {
  // R0 = 1 um (w0 = 5e7 rad/s) at 0.5, 1, 2 and 3 MPa, 17.7 kHz, three drive
  // periods in acoustic steps of 5e-8 s (3390 steps): inertial growth to
  // tens of R0 and violent collapses. Every cell must stay finite and
  // positive, or the run stop with a SolverError naming the cell and the
  // time (RP's collapses reach |dR/dt| >> c and R -> 1e-10 m, where even a
  // 1e-22 s step cannot follow them: that failure is accepted, with its
  // message). RP leaves |dR/dt|/c = 0.1: the validity record must say so,
  // with a first time inside the run (also when it failed: the failing
  // cell's record keeps its attempt). KM, valid to Mach 0.3 and radiating
  // energy, run over the same acoustic steps as RP managed, must leave its
  // range in no more cells, and reach a lower wall Mach number in every
  // cell RP took out of its range; then KM goes on to the end (finite, or
  // a clear failure). KM itself is not valid at these drives either (Mach
  // 26-41 at 1-3 MPa): the record must show that too.
  const std::vector<double> amplitudes = {0.5e6, 1e6, 2e6, 3e6};
  const double w = 2.0 * kPi * 17.7e3;
  const double dt = 5e-8;
  const std::int64_t steps = 3390;
  const double end_time = static_cast<double>(steps) * dt;

  struct Outcome {
    std::optional<double> failed_at;
    std::int64_t steps_done = 0;
    std::vector<double> mach;
    std::size_t invalid = 0;
    double first_invalid = 0.0;
  };
  auto run = [&](BubbleModel model, std::int64_t step_count) {
    const std::string label(bubble_model_keyword(model));
    FieldSpec spec;
    spec.model = model;
    spec.liquid.r0 = 1e-6;
    BubbleField field(settings_of(spec), std::vector<double>(amplitudes.size(), 1e10));
    const auto start = std::chrono::steady_clock::now();
    Outcome out;
    try {
      drive_field(
          field, dt, step_count,
          [&](std::size_t c, double t) { return -amplitudes[c] * std::sin(w * t); }, 2,
          [&](std::int64_t k, const std::vector<double>& dphi) {
            out.steps_done = k;
            for (double d : dphi) ASSERT_TRUE(std::isfinite(d)) << label;
          });
    } catch (const SolverError& e) {
      out.failed_at = e.sim_time_s();
      std::printf("  %s: SolverError: %s\n", label.c_str(), e.what());
      expect_clear_failure(e, "", end_time, label);
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    expect_finite_positive(field, label);
    out.mach.assign(field.max_wall_mach().begin(), field.max_wall_mach().end());
    out.invalid = field.cells_out_of_validity();
    out.first_invalid = field.first_out_of_validity_time_s();
    std::printf(
        "  %s over %lld steps: %s after %lld, %lld sub-steps, %.2f s; max |dR/dt|/c per "
        "cell:",
        label.c_str(), static_cast<long long>(step_count), out.failed_at ? "failed" : "completed",
        static_cast<long long>(out.steps_done), static_cast<long long>(field.substeps()), wall);
    for (double m : out.mach) std::printf(" %.3g", m);
    std::printf("; out of validity: %zu cells, first at %.6g s\n", out.invalid, out.first_invalid);
    EXPECT_LT(wall, 8.0) << label;  // never a hang
    // The count agrees with the per-cell record, the first time with the run.
    const double limit = validity_mach_limit(model);
    const auto count = static_cast<std::size_t>(
        std::count_if(out.mach.begin(), out.mach.end(), [limit](double m) { return m > limit; }));
    EXPECT_EQ(count, out.invalid) << label;
    if (out.invalid > 0) {
      EXPECT_GT(out.first_invalid, 0.0) << label;
      EXPECT_LE(out.first_invalid, out.failed_at.value_or(end_time)) << label;
    } else {
      EXPECT_TRUE(std::isnan(out.first_invalid)) << label;
    }
    return out;
  };

  const Outcome rp = run(BubbleModel::kRayleighPlesset, steps);
  EXPECT_GE(rp.invalid, 1u);
  EXPECT_GT(*std::max_element(rp.mach.begin(), rp.mach.end()), 0.1);
  // KM over the steps RP completed plus the one it failed in, if it did.
  const std::int64_t window = rp.failed_at ? rp.steps_done + 1 : steps;
  const Outcome km = run(BubbleModel::kKellerMiksis, window);
  EXPECT_LE(km.invalid, rp.invalid);
  for (std::size_t c = 0; c < amplitudes.size(); ++c) {
    if (rp.mach[c] > 0.1) {
      EXPECT_LT(km.mach[c], rp.mach[c]) << "cell " << c;
    }
  }
  if (window < steps) {
    const Outcome km_full = run(BubbleModel::kKellerMiksis, steps);
    EXPECT_GE(km_full.invalid, 1u);  // 1-3 MPa on 1 um exceed even KM's range
  }
}

TEST(BubbleFieldHardCases, StepFloorTooHighFailsClearlyAndLeavesTheStateUntouched) {
  // min_step_s = 1e-12 s cannot follow the collapse of a 1 um bubble at
  // 3 MPa: SolverError naming the cell (2 of an otherwise quiet field),
  // the floor, R, dR/dt and the time; the field keeps its state at the
  // start of the failing acoustic step (finite, unchanged), never NaN.
  for (BubbleModel model : {BubbleModel::kRayleighPlesset, BubbleModel::kKellerMiksis}) {
    const std::string label(bubble_model_keyword(model));
    FieldSpec spec;
    spec.model = model;
    spec.liquid.r0 = 1e-6;
    spec.min_step = 1e-12;
    BubbleField field(settings_of(spec), {1e10, 0.0, 1e10, 1e10});
    const double w = 2.0 * kPi * 17.7e3;
    const double dt = 5e-8;
    const std::size_t n = field.size();
    std::vector<double> p_start(n), p_end(n), dphi(n);
    const auto start = std::chrono::steady_clock::now();
    bool failed = false;
    for (std::int64_t k = 0; k < 3390 && !failed; ++k) {
      const double t0 = static_cast<double>(k) * dt;
      for (std::size_t c = 0; c < n; ++c) {
        const double a = c == 2 ? 3e6 : 1e4;
        p_start[c] = -a * std::sin(w * t0);
        p_end[c] = -a * std::sin(w * (t0 + dt));
      }
      const std::vector<double> r_before(field.radius().begin(), field.radius().end());
      const std::vector<double> v_before(field.wall_velocity().begin(),
                                         field.wall_velocity().end());
      const std::int64_t substeps_before = field.substeps();
      try {
        field.advance(t0, dt, p_start, p_end, dphi, 2);
      } catch (const SolverError& e) {
        failed = true;
        std::printf("  %s: %s\n", label.c_str(), e.what());
        expect_clear_failure(e, "2", t0 + dt, label);
        EXPECT_GE(e.sim_time_s(), t0) << label;
        EXPECT_NE(std::string(e.what()).find("min_step_s"), std::string::npos) << label;
        for (std::size_t c = 0; c < n; ++c) {
          EXPECT_EQ(field.radius()[c], r_before[c]) << label << " cell " << c;
          EXPECT_EQ(field.wall_velocity()[c], v_before[c]) << label << " cell " << c;
        }
        EXPECT_EQ(field.substeps(), substeps_before) << label;
      }
    }
    EXPECT_TRUE(failed) << label;
    expect_finite_positive(field, label);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(wall, 2.0) << label;  // no hang
  }
}

TEST(BubbleFieldHardCases, SubstepLimitAndNonFinitePressureFailClearly) {
  FieldSpec spec;
  spec.max_step = 1e-9;
  spec.max_substeps = 20;  // an acoustic step of 1e-7 s needs >= 100
  BubbleField field(settings_of(spec), {0.0, 0.0, 1e9});
  std::vector<double> p_start(3, 1e3), p_end(3, 2e3), dphi(3);
  const auto start = std::chrono::steady_clock::now();
  try {
    field.advance(1e-4, 1e-7, p_start, p_end, dphi, 1);
    ADD_FAILURE() << "expected a SolverError for the sub-step limit";
  } catch (const SolverError& e) {
    expect_clear_failure(e, "2", 1e-4 + 1e-7, "sub-step limit");
    EXPECT_NE(std::string(e.what()).find("max_substeps_per_cell_step = 20"), std::string::npos)
        << e.what();
    EXPECT_GE(e.sim_time_s(), 1e-4);
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
  EXPECT_EQ(field.radius()[2], spec.liquid.r0);  // untouched

  // A non-finite wave-solver pressure in a bubble cell is a SolverError
  // (never a NaN radius); in an empty cell it is never read.
  FieldSpec relaxed;
  BubbleField quiet(settings_of(relaxed), {1e9, 0.0, 1e9});
  std::vector<double> bad_start = {0.0, std::numeric_limits<double>::quiet_NaN(), 0.0};
  std::vector<double> bad_end = {0.0, 0.0, std::numeric_limits<double>::infinity()};
  try {
    quiet.advance(0.0, 5e-8, bad_start, bad_end, dphi, 2);
    ADD_FAILURE() << "expected a SolverError for a non-finite pressure";
  } catch (const SolverError& e) {
    expect_clear_failure(e, "2", 5e-8, "non-finite pressure");
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
  expect_finite_positive(quiet, "non-finite pressure");
  bad_end[2] = 0.0;
  quiet.advance(0.0, 5e-8, bad_start, bad_end, dphi, 2);  // the NaN sits in an empty cell
  EXPECT_EQ(dphi[1], 0.0);
}

TEST(BubbleField, RefusesSettingsAndArgumentsThatCannotWork) {
  FieldSpec spec;
  const BubbleFieldSettings good = settings_of(spec);
  auto with = [&](auto change) {
    BubbleFieldSettings s = good;
    change(s);
    return s;
  };
  EXPECT_THROW(BubbleField(with([](auto& s) { s.relative_tolerance = 0.0; }), {1e9}),
               std::invalid_argument);
  EXPECT_THROW(BubbleField(with([](auto& s) { s.min_step_s = 0.0; }), {1e9}),
               std::invalid_argument);
  EXPECT_THROW(BubbleField(with([](auto& s) { s.max_step_s = s.min_step_s / 2.0; }), {1e9}),
               std::invalid_argument);
  EXPECT_THROW(BubbleField(with([](auto& s) { s.max_substeps_per_cell_step = 0; }), {1e9}),
               std::invalid_argument);
  EXPECT_THROW(BubbleField(good, {1e9, -1.0}), std::invalid_argument);
  EXPECT_THROW(BubbleField(good, {std::numeric_limits<double>::quiet_NaN()}),
               std::invalid_argument);
  BubbleField field(good, {1e9, 1e9});
  std::vector<double> two(2, 0.0), three(3, 0.0);
  EXPECT_THROW(field.advance(0.0, 1e-8, two, three, two, 1), std::invalid_argument);
  EXPECT_THROW(field.advance(0.0, -1e-8, two, two, two, 1), std::invalid_argument);
  EXPECT_THROW(field.bubble_pressure(2), std::out_of_range);
  // dt = 0 is a no-op.
  std::vector<double> dphi(2, 7.0);
  field.advance(0.0, 0.0, two, two, dphi, 1);
  EXPECT_EQ(dphi[0], 0.0);
  EXPECT_EQ(field.substeps(), 0);
}

// ---------------------------------------------------------------------------
// 6. Linear response.

TEST(BubbleField, SmallHarmonicPressureGivesTheLinearVoidFractionResponse) {
  // Linearised RP with R = R0 (1 + x): x'' + 2 b x' + w0^2 x = -p / (rho R0^2);
  // p = -P sin(w t) gives x = |x| sin(w t - delta),
  //   |x| = (P / (rho R0^2)) / sqrt((w0^2 - w^2)^2 + (2 b w)^2),
  //   delta = atan2(2 b w, w0^2 - w^2),
  // and phi - phi0 = 4 pi n0 R0^3 x + O(x^2) (phi = 4/3 pi n0 R0^3 (1 + x)^3).
  // The source per acoustic step is then
  //   dphi_k = phi(t_k + dt) - phi(t_k) = 2 sin(w dt / 2) 4 pi n0 R0^3 |x| cos(w (t_k + dt/2) -
  //   delta).
  // Required within 1% (amplitude) and 0.01 rad (phase): the nonlinear
  // corrections are O(|x|) ~ 1e-3, the linear interpolation of the drive
  // changes it by (w dt)^2 / 12 = 2e-4 at 128 steps per period, the
  // transient left after 10 / b is e^-10 = 5e-5.
  struct Case {
    const char* label;
    double frequency_ratio;  // w / w0
    double mu;
  };
  const Liquid al;
  for (const Case& k : {Case{"below resonance", 0.5, al.mu}, Case{"above resonance", 2.0, al.mu},
                        Case{"at resonance, damping-controlled", 1.0, 10.0 * al.mu}}) {
    FieldSpec spec;
    spec.liquid.mu = k.mu;
    spec.rtol = 1e-10;
    const Liquid& l = spec.liquid;
    const double w0 = l.w0(), b = l.b();
    const double w = k.frequency_ratio * w0;
    spec.drive_frequency = w / (2.0 * kPi);
    const double pa = 1e-3 * l.p0;
    const Harmonic drive{pa, w};
    const double period = 2.0 * kPi / w;
    const int steps_per_period = 128;
    const double dt = period / steps_per_period;  // 4.8e-8 s (below), 1.2e-8 s (above)
    const int settle_periods = static_cast<int>(std::ceil(10.0 / b / period));
    const int fit_periods = 20;
    const std::int64_t steps =
        static_cast<std::int64_t>(settle_periods + fit_periods) * steps_per_period;
    const std::int64_t fit_from = steps - static_cast<std::int64_t>(fit_periods) * steps_per_period;
    // Two cells, different n0: the source scales with n0.
    const std::vector<double> n0 = {1e9, 3e10};
    BubbleField field(settings_of(spec), n0);
    double d_sin[2] = {0, 0}, d_cos[2] = {0, 0}, f_sin = 0, f_cos = 0;
    drive_field(
        field, dt, steps, [&](std::size_t, double t) { return drive(t); }, 1,
        [&](std::int64_t step, const std::vector<double>& dphi) {
          if (step <= fit_from) return;
          // dphi of step k (1-based) belongs to the interval's midpoint.
          const double t_mid = (static_cast<double>(step) - 0.5) * dt;
          for (int c = 0; c < 2; ++c) {
            d_sin[c] += dphi[c] * std::sin(w * t_mid);
            d_cos[c] += dphi[c] * std::cos(w * t_mid);
          }
          // The accumulated void fraction at the step end, from the accessor.
          const double t_end = static_cast<double>(step) * dt;
          const double phi0 = 4.0 / 3.0 * kPi * n0[0] * l.r0 * l.r0 * l.r0;
          f_sin += (field.void_fraction()[0] - phi0) * std::sin(w * t_end);
          f_cos += (field.void_fraction()[0] - phi0) * std::cos(w * t_end);
        });
    const double samples = static_cast<double>(fit_periods * steps_per_period);
    const double forcing = pa / (l.rho * l.r0 * l.r0);
    const double x_expected =
        forcing / std::sqrt(std::pow(w0 * w0 - w * w, 2) + std::pow(2.0 * b * w, 2));
    const double delta = std::atan2(2.0 * b * w, w0 * w0 - w * w);
    for (int c = 0; c < 2; ++c) {
      const double phi_amplitude = 4.0 * kPi * n0[c] * std::pow(l.r0, 3) * x_expected;
      const double expected = 2.0 * std::sin(w * dt / 2.0) * phi_amplitude;
      // dphi = D cos(w t - delta) = D (cos delta cos w t + sin delta sin w t).
      const double a_cos = 2.0 * d_cos[c] / samples, a_sin = 2.0 * d_sin[c] / samples;
      const double amplitude = std::hypot(a_sin, a_cos);
      const double phase = std::atan2(a_sin, a_cos);
      std::printf(
          "  %s, n0 = %.0e: dphi amplitude %.6e vs linear %.6e (%.2e rel), phase %.4f "
          "vs %.4f\n",
          k.label, n0[c], amplitude, expected, amplitude / expected - 1.0, phase, delta);
      EXPECT_NEAR(amplitude, expected, 0.01 * expected) << k.label << ", cell " << c;
      EXPECT_NEAR(phase, delta, 0.01) << k.label << ", cell " << c;
      // Sharper: the linear interpolation of the drive scales its amplitude
      // by 1 - (w dt)^2 / 12 (2.0e-4, see the single-bubble comparison);
      // with it the linear theory holds to 1e-4 (transient 5e-5, O(x^2)).
      const double interpolated = expected * (1.0 - std::pow(w * dt, 2) / 12.0);
      EXPECT_NEAR(amplitude, interpolated, 1e-4 * expected) << k.label << ", cell " << c;
    }
    // phi - phi0 = Phi sin(w t - delta): amplitude within 1%, phase 0.01 rad.
    const double phi_amplitude = 4.0 * kPi * n0[0] * std::pow(l.r0, 3) * x_expected;
    const double b_sin = 2.0 * f_sin / samples, b_cos = 2.0 * f_cos / samples;
    EXPECT_NEAR(std::hypot(b_sin, b_cos), phi_amplitude, 0.01 * phi_amplitude) << k.label;
    EXPECT_NEAR(std::atan2(-b_cos, b_sin), delta, 0.01) << k.label;
  }
}

TEST(BubbleField, StepMeanWallAccelerationIsTheIntegralOfTheLinearOscillation) {
  // A pressure step P from rest: the linearised RP, R = R0 (1 + x),
  //   x'' + 2 b x' + w0^2 x = -F,  F = P / (rho R0^2),  x(0) = x'(0) = 0,
  // has x'(t) = -(F / wd) e^(-b t) sin(wd t), wd = sqrt(w0^2 - b^2), so
  // the mean of d2R/dt2 over an acoustic step [t, t + dt] is, exactly,
  //   (1/dt) integral R0 x'' = R0 (x'(t + dt) - x'(t)) / dt.
  // The field's step mean is compared with it for coarse steps (dt = a
  // tenth of the natural period: the mean then differs from R'' at the
  // step's end by tens of percent, which is checked to be far outside the
  // tolerance), and with the field's own velocity change.
  FieldSpec spec;
  spec.rtol = 1e-10;
  const Liquid& l = spec.liquid;
  const double w0 = l.w0(), b = l.b(), wd = std::sqrt(w0 * w0 - b * b);
  const double pa = 1e-4 * l.p0;  // x up to 2 F / w0^2 = 5e-5: O(x) nonlinearity ~1e-4
  const double force = pa / (l.rho * l.r0 * l.r0);
  const auto x_dot = [&](double t) { return -(force / wd) * std::exp(-b * t) * std::sin(wd * t); };
  const auto x_ddot = [&](double t) {
    return -(force / wd) * std::exp(-b * t) * (wd * std::cos(wd * t) - b * std::sin(wd * t));
  };
  const double dt = 2.0 * kPi / w0 / 10.0;
  const double scale = l.r0 * force;  // the size of R'' (the step's initial R'')
  BubbleField field(settings_of(spec), {3e10, 0.0});
  double largest_end_point_gap = 0;
  drive_field(
      field, dt, 40, [&](std::size_t, double) { return pa; }, 1,
      [&](std::int64_t step, const std::vector<double>&) {
        const double t0 = static_cast<double>(step - 1) * dt, t1 = static_cast<double>(step) * dt;
        const double exact_mean = l.r0 * (x_dot(t1) - x_dot(t0)) / dt;
        const double got = field.step_mean_wall_acceleration()[0];
        // Nonlinear terms O(x) ~ 1e-4 of R''; the Merson error at rtol
        // 1e-10 is far below. Tolerance 1e-3 of the scale.
        EXPECT_NEAR(got, exact_mean, 1e-3 * scale) << "step " << step;
        EXPECT_NEAR(field.wall_velocity()[0], l.r0 * x_dot(t1), 1e-3 * scale * dt) << "step " << step;
        largest_end_point_gap = std::max(largest_end_point_gap, std::abs(exact_mean - l.r0 * x_ddot(t1)));
        // A cell without bubbles has none.
        EXPECT_EQ(field.step_mean_wall_acceleration()[1], 0.0);
      });
  EXPECT_GT(largest_end_point_gap, 0.1 * scale) << "the mean must differ from the end point's R'' here";

  // Consistent with the recorded velocity: R'(t) + mean dt = R'(t + dt) to
  // rounding, over a strong drive too (0.1 MPa tension then compression,
  // which takes many sub-steps per acoustic step).
  BubbleField strong(settings_of(spec), {3e10});
  double before = strong.wall_velocity()[0];
  drive_field(
      strong, dt, 40, [&](std::size_t, double t) { return t < 10 * dt ? -0.1e6 : 0.1e6; }, 1,
      [&](std::int64_t step, const std::vector<double>&) {
        const double after = strong.wall_velocity()[0];
        const double mean = strong.step_mean_wall_acceleration()[0];
        EXPECT_NEAR(before + mean * dt, after, 1e-12 * std::max(1.0, std::abs(after))) << "step " << step;
        before = after;
      });
}

// ---------------------------------------------------------------------------
// Cost.

TEST(BubbleField, TypicalDriveCostsAFewSubstepsPerCellAndAcousticStep) {
  // 0.1 MPa at 17.7 kHz on R0 = 10 um, acoustic steps of 5e-8 s, default
  // rtol 1e-8, ten drive periods (11300 steps). Each cell keeps its step
  // across acoustic steps, so the cost is set by the bubble's own time
  // scale (natural period 3.1 us, shorter near the minimum radius), not by
  // restarting: required at most 4 accepted sub-steps per cell per acoustic
  // step on average (measured 1.0: the step the bubble allows, about 1/20
  // of its natural period, exceeds the acoustic step, so one Merson step
  // covers each acoustic step).
  FieldSpec spec;
  const Harmonic drive{0.1e6, 2.0 * kPi * 17.7e3};
  BubbleField field(settings_of(spec), std::vector<double>(16, 1e9));
  const std::int64_t steps = 11300;
  const auto start = std::chrono::steady_clock::now();
  drive_field(
      field, 5e-8, steps, [&](std::size_t, double t) { return drive(t); }, 1);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double per_cell_step =
      static_cast<double>(field.substeps()) / (16.0 * static_cast<double>(steps));
  std::printf(
      "  typical drive: %.3f accepted sub-steps per cell per acoustic step, %.3g us per "
      "cell per acoustic step (1 thread)\n",
      per_cell_step, 1e6 * wall / (16.0 * static_cast<double>(steps)));
  EXPECT_GE(per_cell_step, 1.0);  // at least one per acoustic step
  EXPECT_LE(per_cell_step, 4.0);
  EXPECT_EQ(field.cells_out_of_validity(), 0u);
}

}  // namespace
}  // namespace sonodem
