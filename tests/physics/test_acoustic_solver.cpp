// Physics tests of the acoustic wave solver (docs/physics.md section 2).
//
// References the solver does not compute itself: the eigenfrequencies of
// the closed crucible (Bessel zeros), the 1-D standing wave, the spherical
// Gaussian pulse of 3-D linear acoustics (seen on the axis), the damped
// two-level oscillator a linear source produces, the amplification factors
// of the time schemes, and invariants (energy, rest). Each tolerance is
// stated next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "acoustic/acoustic_settings.hpp"
#include "acoustic/acoustic_solver.hpp"
#include "acoustic/stability.hpp"
#include "analysis/crucible_modes.hpp"
#include "analysis/standing_wave.hpp"

namespace sonodem::acoustic {
namespace {

constexpr double kPi = std::numbers::pi;
// Liquid Al (docs/physics.md section 1) and the paper's crucible.
constexpr double kRho = 2375.0, kC = 4600.0;
constexpr double kRadius = 0.06, kHeight = 0.175;

AcousticSettings crucible(int radial_cells, int axial_cells, int order, TimeScheme scheme, double courant_fraction) {
  AcousticSettings s;
  s.radius_m = kRadius;
  s.height_m = kHeight;
  s.radial_cells = radial_cells;
  s.axial_cells = axial_cells;
  s.order = order;
  s.time_scheme = scheme;
  s.medium.density_kg_m3 = kRho;
  s.medium.sound_speed_m_s = kC;
  s.time_step_s = courant_fraction * max_stable_time_step_s(s);
  return s;
}

AcousticSettings column(int cells, int order, TimeScheme scheme, double dt) {
  AcousticSettings s;
  s.geometry = Geometry::planar_z;
  s.height_m = kHeight;
  s.axial_cells = cells;
  s.order = order;
  s.time_scheme = scheme;
  s.medium.density_kg_m3 = kRho;
  s.medium.sound_speed_m_s = kC;
  s.time_step_s = dt;
  return s;
}

void add_sonotrode(AcousticSettings& s, double amplitude_m) {
  s.sonotrode.tip_radius_m = 0.01;
  s.sonotrode.immersion_depth_m = 0.02;
  s.sonotrode.frequency_hz = 17.7e3;
  s.sonotrode.amplitude_m = amplitude_m;
}

// Least-squares slope of log(error) against log(h).
double fitted_slope(const std::vector<double>& h, const std::vector<double>& error) {
  const double n = double(h.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double x = std::log(h[i]), y = std::log(error[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// ---------------------------------------------------------------------------
// Stability limit: derived from the amplification factors and the modified
// wavenumber, it must reproduce docs/physics.md's numbers.

TEST(AcousticStability, DerivedLimitsMatchTheoryAndPhysicsMd) {
  // Amplification limits on the imaginary axis: 2 (leapfrog), 2 sqrt 2
  // (RK4), found by bisection on the schemes' own |G(y)|; 1e-9 is the
  // bisection's resolution with margin.
  EXPECT_NEAR(imaginary_axis_limit(TimeScheme::leapfrog), 2.0, 1e-9);
  EXPECT_NEAR(imaginary_axis_limit(TimeScheme::rk4), 2.0 * std::sqrt(2.0), 1e-9);
  // Just inside / outside: |G| = 1 (to rounding) and > 1.
  EXPECT_LE(amplification_factor(TimeScheme::leapfrog, 1.999), 1.0 + 1e-12);
  EXPECT_GT(amplification_factor(TimeScheme::leapfrog, 2.001), 1.01);
  EXPECT_LT(amplification_factor(TimeScheme::rk4, 2.8), 1.0);
  EXPECT_GT(amplification_factor(TimeScheme::rk4, 2.9), 1.0);
  // Largest modified wavenumbers 2 sum |w_j|: exact fractions.
  EXPECT_NEAR(max_modified_wavenumber(2), 2.0, 1e-12);
  EXPECT_NEAR(max_modified_wavenumber(4), 7.0 / 3.0, 1e-12);
  EXPECT_NEAR(max_modified_wavenumber(6), 2.0 * (75.0 / 64 + 25.0 / 384 + 3.0 / 640), 1e-12);
  // docs/physics.md: leapfrog + 6-point stencil, 0.805 (1-D) and 0.570 (2-D).
  // The derivation gives 0.80537 and 0.56948 (= 0.80537 / sqrt 2; to three
  // decimals 0.569, which docs/physics.md rounds up), so +-1e-3.
  EXPECT_NEAR(stability_limit_courant(6, TimeScheme::leapfrog, 1), 0.805, 1e-3);
  EXPECT_NEAR(stability_limit_courant(6, TimeScheme::leapfrog, 2), 0.570, 1e-3);
  EXPECT_NEAR(stability_limit_courant(6, TimeScheme::leapfrog, 2) * std::sqrt(2.0),
              stability_limit_courant(6, TimeScheme::leapfrog, 1), 1e-12);
  // The rest of the table in stability.hpp (closed forms, 1e-9).
  EXPECT_NEAR(stability_limit_courant(2, TimeScheme::leapfrog, 1), 1.0, 1e-9);
  EXPECT_NEAR(stability_limit_courant(4, TimeScheme::leapfrog, 1), 6.0 / 7.0, 1e-9);
  EXPECT_NEAR(stability_limit_courant(2, TimeScheme::rk4, 2), 1.0, 1e-9);
  EXPECT_NEAR(stability_limit_courant(6, TimeScheme::rk4, 1), 2.0 * std::sqrt(2.0) / max_modified_wavenumber(6),
              1e-9);
  // A grid with dr = dz = h: c dt_max / h is the 2-D Courant limit (1e-12).
  AcousticSettings s = crucible(24, 70, 6, TimeScheme::leapfrog, 1.0);
  EXPECT_NEAR(kC * max_stable_time_step_s(s) / 2.5e-3, stability_limit_courant(6, TimeScheme::leapfrog, 2), 1e-12);
  EXPECT_THROW(stability_limit_courant(5, TimeScheme::leapfrog, 1), std::invalid_argument);
  EXPECT_THROW(stability_limit_courant(6, TimeScheme::leapfrog, 3), std::invalid_argument);
}

// Test 4: at 0.99 of the limit 1e4 steps stay bounded; at 1.01 the
// constructor refuses, and an unchecked solver at 1.01 does blow up, so the
// limit is real, not just asserted. Geometry: the crucible WITH the
// sonotrode body (at rest), so the axis, the body's walls and its corner
// are all in the test; the initial state is random noise, which puts
// energy into the fastest grid modes.
TEST(AcousticStability, BoundedJustBelowTheLimitAndBlowsUpJustAbove) {
  for (TimeScheme scheme : {TimeScheme::leapfrog, TimeScheme::rk4}) {
    for (int order : {2, 4, 6}) {
      SCOPED_TRACE(std::string(time_scheme_name(scheme)) + " order " + std::to_string(order));
      auto noisy_solver = [&](double fraction) {
        AcousticSettings s = crucible(24, 70, order, scheme, fraction);
        add_sonotrode(s, 0.0);
        s.check_stability = false;
        auto solver = std::make_unique<AcousticSolver>(s);
        std::mt19937_64 rng(42);
        std::uniform_real_distribution<double> noise(-1.0, 1.0);
        const double v_scale = 1.0 / (kRho * kC);
        solver->set_state([&](double, double) { return noise(rng); },
                          [&](double, double) { return v_scale * noise(rng); },
                          [&](double, double) { return v_scale * noise(rng); });
        return solver;
      };
      {
        auto solver = noisy_solver(0.99);
        const double e0 = solver->acoustic_energy_j();
        double e_max = e0;
        for (int step = 1; step <= 10000; ++step) {
          solver->step();
          if (step % 100 == 0) e_max = std::max(e_max, solver->acoustic_energy_j());
        }
        ASSERT_TRUE(solver->all_finite());
        // Leapfrog conserves a modified energy; the plain functional of
        // grid-scale noise near the limit swings up to ~1.4 E0 (the
        // (w dt / 2)^2 term is O(1) there): bound 2. RK4 only dissipates:
        // E never exceeds E0 (1e-12 for rounding).
        if (scheme == TimeScheme::leapfrog) EXPECT_LT(e_max / e0, 2.0);
        else EXPECT_LE(e_max / e0, 1.0 + 1e-12);
      }
      {
        auto solver = noisy_solver(1.01);
        const double e0 = solver->acoustic_energy_j();
        // Growth per step of the fastest mode at 1.01: ~1.15 (leapfrog),
        // ~1.07 (RK4), so 1e6 is passed within a few hundred steps; 2000
        // leaves margin.
        int blew_up_at = -1;
        for (int step = 1; step <= 2000 && blew_up_at < 0; ++step) {
          solver->step();
          if (step % 10 == 0 && !(solver->acoustic_energy_j() < 1e6 * e0)) blew_up_at = step;
        }
        EXPECT_GT(blew_up_at, 0) << "an unchecked solver at 1.01 x the limit stayed bounded";
      }
      {
        AcousticSettings s = crucible(24, 70, order, scheme, 1.01);
        add_sonotrode(s, 0.0);
        const double limit = max_stable_time_step_s(s);
        try {
          AcousticSolver refused(s);
          ADD_FAILURE() << "a step 1.01 x the limit was accepted";
        } catch (const std::invalid_argument& e) {
          const std::string message = e.what();
          EXPECT_NE(message.find("largest allowed step"), std::string::npos) << message;
          char expected[64];
          std::snprintf(expected, sizeof expected, "%.6g s", limit);
          EXPECT_NE(message.find(expected), std::string::npos) << message << " lacks " << expected;
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Test 1: eigenfrequencies of the closed crucible. The analytic modes with
// a rigid side wall and bottom and p = 0 at z = 0 are
//   p = J0(j'_{0,m} r / a) sin((2n+1) pi z / (2H)) cos(w t)
// (sin, with z from the surface: docs/physics.md's origin; the brief's cos form
// measures z from the bottom), f = (c / 2 pi) sqrt((j'_{0,m}/a)^2 +
// ((2n+1) pi / 2H)^2) (analysis/crucible_modes.hpp, which the accuracy
// study measures against too). Start from the shape at rest, follow its projection
// (r-weighted) onto the shape, and count zero crossings over 10 periods.

double measured_mode_frequency(AcousticSolver& solver, const AcousticSolver::Field& shape, double periods,
                               double f_guess) {
  std::vector<double> weight(solver.pressure().size(), 0.0);
  double norm = 0.0;
  for (int index : solver.fluid_cells()) {
    const auto [i, k] = solver.cell_ik(index);
    weight[index] = shape(solver.cell_r_m(i), solver.cell_z_m(k)) * solver.cell_volume_m3(i);
    norm += weight[index] * solver.pressure()[index];
  }
  auto projection = [&] {
    double sum = 0.0;
    const auto p = std::as_const(solver).pressure();
    for (int index : solver.fluid_cells()) sum += weight[index] * p[index];
    return sum / norm;
  };
  std::vector<double> crossings;
  double previous = projection(), t_previous = solver.time_s();
  const double t_end = solver.time_s() + periods / f_guess;
  while (solver.time_s() < t_end) {
    solver.step();
    const double current = projection();
    if ((previous < 0) != (current < 0)) {
      crossings.push_back(t_previous + (solver.time_s() - t_previous) * previous / (previous - current));
    }
    previous = current;
    t_previous = solver.time_s();
  }
  if (crossings.size() < 2) return 0.0;
  return double(crossings.size() - 1) / (2.0 * (crossings.back() - crossings.front()));
}

TEST(AcousticEigenmodes, ClosedCrucibleFrequenciesWithinHalfAPercent) {
  struct Case {
    TimeScheme scheme;
    int order;
  };
  const std::vector<std::pair<int, int>> modes = {{0, 0}, {0, 1}, {0, 2}, {1, 0}, {1, 1}, {2, 0}};
  for (const Case c : {Case{TimeScheme::leapfrog, 6}, Case{TimeScheme::leapfrog, 4}, Case{TimeScheme::rk4, 6}}) {
    for (const auto& [m, n] : modes) {
      if (c.scheme == TimeScheme::rk4 && n > 0) continue;  // RK4: the three radial orders suffice
      SCOPED_TRACE(std::string(time_scheme_name(c.scheme)) + " order " + std::to_string(c.order) + " mode (m, n) = (" +
                   std::to_string(m) + ", " + std::to_string(n) + ")");
      // 2.5 mm cells (24 x 70): a moderate grid, 8 to 50 cells per wavelength.
      AcousticSolver solver(crucible(24, 70, c.order, c.scheme, 0.5));
      const analysis::CrucibleMode mode = analysis::crucible_mode(m, n, kRadius, kHeight);
      const double f_exact = mode.frequency_hz(kC);
      auto shape = [&](double r, double z) { return mode.shape(r, z); };
      solver.set_state(shape);
      const double f = measured_mode_frequency(solver, shape, 10.0, f_exact);
      // The brief's bound. Measured: |error| <= 4.5e-4 (leapfrog, orders 4
      // and 6) and 7.4e-4 (RK4, mode (2, 0)) for the J0 modes, from the
      // axis and wall mirrors (2nd order in r, acoustic_solver.hpp); 1.7e-6
      // for (0, 0), leapfrog's own phase error (w dt)^2 / 24 (RK4: 2e-10).
      EXPECT_NEAR(f / f_exact, 1.0, 5e-3) << "f = " << f << " Hz, exact " << f_exact << " Hz";
    }
  }
}

// ---------------------------------------------------------------------------
// Test 2: spatial convergence on the 1-D standing wave (planar_z):
//   p = sin(k z) cos(w t), v = -(1/(rho c)) cos(k z) sin(w t),
// k = 5 pi / (2H) (n = 2), compared at t = 2.25 periods, where p's error is
// first order in the phase error (at whole periods it would be second
// order and the slope would double). The mirrors are exact for this mode,
// so the error is the interior stencil's (analysis/standing_wave.hpp, the
// accuracy study's reference too).

double standing_wave_error(int cells, int order, TimeScheme scheme, double dt) {
  const analysis::ColumnStandingWave wave = analysis::column_standing_wave(kHeight, kC);
  const double t_end = wave.comparison_time_s;
  const int steps = int(std::ceil(t_end / dt));
  AcousticSolver solver(column(cells, order, scheme, t_end / steps));
  solver.set_state([&](double, double z) { return wave.pressure(z, 0.0); });
  solver.advance(steps);
  double error = 0.0;
  for (int c = 0; c < cells; ++c) {
    const double exact = wave.pressure(solver.cell_z_m(c), solver.time_s());
    error = std::max(error, std::abs(solver.pressure()[solver.cell(0, c)] - exact));
  }
  return error;
}

TEST(AcousticConvergence, ErrorFallsAtTheSpatialOrder) {
  for (int order : {2, 4, 6}) {
    SCOPED_TRACE("order " + std::to_string(order));
    // Order 6 on coarser grids keeps its finest error (~2e-7) far above
    // the time error and rounding.
    const std::vector<int> cells = order == 6 ? std::vector<int>{12, 24, 48} : std::vector<int>{16, 32, 64};
    std::vector<double> h, rk4_error, leapfrog_error;
    // RK4 with one small step for all grids, c dt = 0.05 h_finest: its
    // time error (~(w dt)^4 w t / 120 ~ 1e-10) is far below the finest
    // spatial error; checked below by halving dt.
    const double dt_rk4 = 0.05 * (kHeight / cells.back()) / kC;
    for (int n : cells) {
      h.push_back(kHeight / n);
      rk4_error.push_back(standing_wave_error(n, order, TimeScheme::rk4, dt_rk4));
      // Leapfrog is 2nd order in time: scale dt ~ h^(order/2) so its time
      // error falls at the spatial order too.
      const double dt = 0.5 * (kHeight / n) / kC * std::pow(double(cells.front()) / n, (order - 2) / 2.0);
      leapfrog_error.push_back(standing_wave_error(n, order, TimeScheme::leapfrog, dt));
    }
    // The brief's bound: fitted slope within +-0.3 of the order (measured:
    // 1.99-2.00, 3.98-4.00, 5.94-6.00).
    EXPECT_NEAR(fitted_slope(h, rk4_error), order, 0.3);
    EXPECT_NEAR(fitted_slope(h, leapfrog_error), order, 0.3);
    // Time error does not mask the spatial one: halving RK4's step moves
    // the finest grid's error by less than 1%.
    const double halved = standing_wave_error(cells.back(), order, TimeScheme::rk4, 0.5 * dt_rk4);
    EXPECT_NEAR(halved / rk4_error.back(), 1.0, 0.01);
  }
}

// ---------------------------------------------------------------------------
// Test 3: energy with lossless boundaries (rigid wall and bottom, free
// surface, and the rigid sonotrode body at rest) over 100 periods of the
// lowest mode (6571 Hz, 15.2 ms): a smooth Gaussian pulse (sigma = 12 mm)
// off the axis, order 6, dt = 0.5 x the limit.

struct EnergyHistory {
  double min_ratio = 1e300, max_ratio = 0, first_mean = 0, last_mean = 0;
  bool monotone_non_increasing = true;
};

EnergyHistory run_energy(TimeScheme scheme, bool with_body) {
  AcousticSettings s = crucible(24, 70, 6, scheme, 0.5);
  if (with_body) add_sonotrode(s, 0.0);
  AcousticSolver solver(s);
  const double sigma = 0.012;
  solver.set_state([&](double r, double z) {
    return 1e5 * std::exp(-((r - 0.02) * (r - 0.02) + (z + 0.08) * (z + 0.08)) / (2 * sigma * sigma));
  });
  const double e0 = solver.acoustic_energy_j();
  const double period = 4 * kHeight / kC;
  EnergyHistory h;
  int first = 0, last = 0, step = 0;
  double previous = 1.0;
  while (solver.time_s() < 100 * period) {
    solver.step();
    if (++step % 50 != 0) continue;
    const double ratio = solver.acoustic_energy_j() / e0;
    h.min_ratio = std::min(h.min_ratio, ratio);
    h.max_ratio = std::max(h.max_ratio, ratio);
    if (ratio > previous * (1 + 1e-13)) h.monotone_non_increasing = false;
    previous = ratio;
    if (solver.time_s() < 10 * period) h.first_mean += ratio, ++first;
    if (solver.time_s() > 90 * period) h.last_mean += ratio, ++last;
  }
  h.first_mean /= first;
  h.last_mean /= last;
  return h;
}

TEST(AcousticEnergy, LeapfrogEnergyBoundedWithoutDrift) {
  for (bool body : {false, true}) {
    SCOPED_TRACE(body ? "with the sonotrode body" : "closed crucible");
    const EnergyHistory h = run_energy(TimeScheme::leapfrog, body);
    // Leapfrog conserves E - dt^2/(8 rho) |grad p|^2 exactly, so the plain E
    // oscillates by (c dt k)^2 / 8: measured -7.2e-4 .. -1.3e-4. Bound 2e-3.
    EXPECT_LT(h.max_ratio - 1, 2e-3);
    EXPECT_GT(h.min_ratio - 1, -2e-3);
    // No drift: the means over the first and last 10 periods agree
    // (measured 1.9e-6); bound 2e-5, 20x below the oscillation.
    EXPECT_NEAR(h.last_mean, h.first_mean, 2e-5);
  }
}

TEST(AcousticEnergy, Rk4EnergyOnlyDecaysByLessThanHalfAPercent) {
  const EnergyHistory h = run_energy(TimeScheme::rk4, false);
  // RK4 loses (dt^6 / 72) |L^3 u|^2 per step and never gains.
  EXPECT_TRUE(h.monotone_non_increasing);
  EXPECT_LE(h.max_ratio, 1.0 + 1e-12);
  // Measured loss over 100 periods: 2.76e-3 for this pulse at 0.5 x the
  // limit (it is the pulse's 3rd time derivative that is damped, so a
  // sharper pulse loses more). Bound 5e-3.
  EXPECT_GT(h.min_ratio, 1.0 - 5e-3);
}

// ---------------------------------------------------------------------------
// Test 5: the sonotrode drives the melt: the paper's 20 mm tip immersed
// 2 cm at 17.7 kHz and 5 um amplitude, from rest (an impulsive start:
// v_tip(0) = A w).

TEST(AcousticSonotrode, TipDrivesTheMeltFromRest) {
  AcousticSettings s = crucible(24, 70, 6, TimeScheme::leapfrog, 0.5);
  add_sonotrode(s, 5e-6);
  AcousticSolver solver(s);
  EXPECT_EQ(solver.sonotrode_columns(), 4);
  EXPECT_EQ(solver.sonotrode_rows(), 8);
  EXPECT_DOUBLE_EQ(solver.acoustic_energy_j(), 0.0);  // the prescribed tip faces are not fluid energy
  const double period = 1 / 17.7e3, v0 = 5e-6 * 2 * kPi * 17.7e3, plane_wave = kRho * kC * v0;
  double energy_at_period[4] = {0, 0, 0, 0};
  double p_under_tip_max = 0, vz_error_max = 0;
  for (int n = 1; n <= 3; ++n) {
    while (solver.time_s() < n * period) {
      solver.step();
      p_under_tip_max = std::max(p_under_tip_max, std::abs(solver.probe(0.0, -0.022).pressure_pa));
      // v_z a tenth of a millimetre below the tip follows V(t).
      vz_error_max = std::max(vz_error_max, std::abs(solver.probe(0.005, -0.0201).velocity_z_m_s -
                                                     solver.tip_velocity_m_s(solver.time_s())));
    }
    energy_at_period[n] = solver.acoustic_energy_j();
    ASSERT_TRUE(solver.all_finite()) << "at period " << n;
  }
  // Energy grows from zero, period after period (within a period it also
  // swings with the reactive near field, so whole periods are compared;
  // measured ~1.6e-3, 2.5e-3, 3.5e-3 J).
  EXPECT_GT(energy_at_period[1], 0.0);
  EXPECT_GT(energy_at_period[2], 1.2 * energy_at_period[1]);
  EXPECT_GT(energy_at_period[3], 1.2 * energy_at_period[2]);
  // Under the tip the pressure is of the order of the plane-wave value
  // rho c V0 (6.1 MPa; measured peak 1.02 rho c V0 from the impulsive
  // start): between 0.3 and 1.5 of it.
  EXPECT_GT(p_under_tip_max, 0.3 * plane_wave);
  EXPECT_LT(p_under_tip_max, 1.5 * plane_wave);
  // 0.1 mm below the tip v_z interpolates between the tip face (= V) and
  // the next face 2.5 mm down: within 10% of V0 (measured 3.8% at worst,
  // during the impulsive start).
  EXPECT_LT(vz_error_max, 0.1 * v0);
  // Free surface: the odd mirror makes p = 0 on z = 0 (rounding only),
  // and the top cells, half a cell below it, carry a small fraction of
  // the field's peak (measured < 8%; bound 25%).
  double field_max = 0.0, top_row_max = 0.0;
  for (int index : solver.fluid_cells()) field_max = std::max(field_max, std::abs(std::as_const(solver).pressure()[index]));
  for (int i = solver.sonotrode_columns(); i < solver.radial_cells(); ++i) {
    top_row_max = std::max(top_row_max, std::abs(std::as_const(solver).pressure()[solver.cell(i, solver.axial_cells() - 1)]));
  }
  for (double r : {0.0105, 0.02, 0.04, 0.0599}) {
    EXPECT_LE(std::abs(solver.probe(r, 0.0).pressure_pa), 1e-9 * field_max) << "r = " << r;
  }
  EXPECT_LT(top_row_max, 0.25 * field_max);
}

// The tip is a piston: under a wide tip (r_s = 4.5 cm), until the wave
// diffracted at the tip's edge arrives, the field on the axis is the plane
// wave p = -rho c V(t - x/c), v_z = V(t - x/c) (x: distance below the tip;
// z points up, so V > 0 pulls the tip out of the melt: rarefaction). The
// drive starts smoothly (phase -pi/2: V = A w sin(w t)); 50 kHz so that
// the window before the edge wave (t < 9 us, probe 2 mm below the tip)
// holds a good part of a period.
TEST(AcousticSonotrode, TipRadiatesAPlaneWaveBeforeTheEdgeWaveArrives) {
  for (int order : {2, 4, 6}) {
    SCOPED_TRACE("order " + std::to_string(order));
    AcousticSettings s;
    s.radius_m = 0.06;
    s.height_m = 0.06;
    s.radial_cells = 60;  // 1 mm
    s.axial_cells = 60;
    s.order = order;
    s.sonotrode.tip_radius_m = 0.045;
    s.sonotrode.immersion_depth_m = 0.02;
    s.sonotrode.amplitude_m = 1e-6;
    s.sonotrode.frequency_hz = 50e3;
    s.sonotrode.phase_rad = -kPi / 2;
    s.time_step_s = 0.5 * max_stable_time_step_s(s);
    AcousticSolver solver(s);
    const double w = 2 * kPi * 50e3, v0 = 1e-6 * w, x = 0.002;
    double p_error = 0.0, v_error = 0.0;
    while (solver.time_s() < 9e-6) {
      solver.step();
      const double retarded = solver.time_s() - x / kC;
      if (retarded < 1e-6) continue;  // the front itself rings (grid dispersion)
      const ProbeValue value = solver.probe(0.0, -0.02 - x);
      p_error = std::max(p_error, std::abs(value.pressure_pa + kRho * kC * v0 * std::sin(w * retarded)));
      v_error = std::max(v_error, std::abs(value.velocity_z_m_s - v0 * std::sin(w * retarded)));
    }
    // Relative to rho c V0 and V0. Measured <= 1.6e-3 (orders 2, 4, 6);
    // a tip mirror without V (v ghost = -v) is 8-11% off. Bound 1e-2.
    EXPECT_LT(p_error, 1e-2 * kRho * kC * v0);
    EXPECT_LT(v_error, 1e-2 * v0);
  }
}

// Two time schemes, one spatial operator: with a smooth start (a
// one-period ramp) they agree on the driven field (RK4 is 4th order,
// leapfrog's phase error (w dt)^2 / 24 ~ 1e-5 here).
TEST(AcousticSonotrode, LeapfrogAndRk4AgreeOnTheRampedDrive) {
  double energy[2], pressure[2];
  int j = 0;
  for (TimeScheme scheme : {TimeScheme::leapfrog, TimeScheme::rk4}) {
    AcousticSettings s = crucible(24, 70, 6, scheme, 0.5);
    add_sonotrode(s, 5e-6);
    s.sonotrode.ramp_periods = 1.0;
    const double t_end = 3 / 17.7e3;
    s.time_step_s = t_end / std::ceil(t_end / s.time_step_s);
    AcousticSolver solver(s);
    while (solver.time_s() < t_end - 1e-12) solver.step();
    energy[j] = solver.acoustic_energy_j();
    pressure[j] = solver.probe(0.02, -0.05).pressure_pa;
    ++j;
  }
  // Measured 2.7e-5 (energy) and 1e-4 (pressure); bounds 1e-3 of E and of
  // the probe's value.
  EXPECT_NEAR(energy[1] / energy[0], 1.0, 1e-3);
  EXPECT_NEAR(pressure[1], pressure[0], 1e-3 * std::abs(pressure[0]));
}

// ---------------------------------------------------------------------------
// Test 6: the axis. (a) A spherical Gaussian pulse centred ON the axis
// focuses nothing but itself: 3-D linear acoustics gives
//   p(R, t) = [(R - ct) f(R - ct) + (R + ct) f(R + ct)] / (2R),
// f = exp(-x^2 / 2 sigma^2), so at the centre p = (1 - s^2) exp(-s^2/2),
// s = ct / sigma, with its minimum -2 exp(-3/2) = -0.446 at s = sqrt 3.
// On the cylindrical grid this is an axisymmetric field; any 1/r trouble
// at r = 0 would show at the first cells.

TEST(AcousticAxis, SphericalPulseOnTheAxisFollowsTheAnalyticSolution) {
  const double sigma = 4e-3, zc = -0.03;
  AcousticSettings s;
  s.radius_m = 0.03;  // walls 26 mm from the centre: no reflection before t = 4 sigma / c
  s.height_m = 0.06;
  s.radial_cells = 60;  // 0.5 mm, 8 cells per sigma
  s.axial_cells = 120;
  s.order = 6;
  s.time_step_s = 0.5 * max_stable_time_step_s(s);
  AcousticSolver solver(s);
  auto f = [&](double x) { return std::exp(-x * x / (2 * sigma * sigma)); };
  auto exact = [&](double radius, double t) {
    const double ct = kC * t;
    return ((radius - ct) * f(radius - ct) + (radius + ct) * f(radius + ct)) / (2 * radius);
  };
  solver.set_state([&](double r, double z) { return f(std::hypot(r, z - zc)); });
  const double e0 = solver.acoustic_energy_j();
  const int kc = int(std::floor((zc + s.height_m) / solver.dz_m()));  // the row just below the centre
  double axis_error = 0.0, near_axis_error = 0.0, centre_min = 1.0;
  while (solver.time_s() < 4 * sigma / kC) {
    solver.step();
    for (int i = 0; i < 3; ++i) {
      const double radius = std::hypot(solver.cell_r_m(i), solver.cell_z_m(kc) - zc);
      const double e = std::abs(std::as_const(solver).pressure()[solver.cell(i, kc)] - exact(radius, solver.time_s()));
      (i == 0 ? axis_error : near_axis_error) = std::max(i == 0 ? axis_error : near_axis_error, e);
    }
    centre_min = std::min(centre_min, std::as_const(solver).pressure()[solver.cell(0, kc)]);
  }
  ASSERT_TRUE(solver.all_finite());
  // Errors relative to the peak 1. Measured 2.6e-3 (axis cell) and 1.7e-3
  // (cells 1, 2) at 0.5 mm, falling ~3x per halving of h (the axis mirror
  // is 2nd order); bounds 5e-3.
  EXPECT_LT(axis_error, 5e-3);
  EXPECT_LT(near_axis_error, 5e-3);
  EXPECT_NEAR(centre_min, -2 * std::exp(-1.5), 5e-3);
  // Energy: leapfrog's bounded oscillation (measured -2.4e-4); bound 1e-3.
  EXPECT_NEAR(solver.acoustic_energy_j() / e0, 1.0, 1e-3);
}

// (b) The J0 mode (m, n) = (1, 0), whose maximum is on the axis, keeps its
// amplitude there over 20 periods.
TEST(AcousticAxis, J0ModeStaysFiniteAndSteadyOnTheAxis) {
  AcousticSolver solver(crucible(24, 70, 6, TimeScheme::leapfrog, 0.5));
  const analysis::CrucibleMode mode = analysis::crucible_mode(1, 0, kRadius, kHeight);
  const double kr = mode.radial_wavenumber_per_m, kz = mode.axial_wavenumber_per_m;
  const double f = mode.frequency_hz(kC), period = 1 / f;
  solver.set_state([&](double r, double z) { return mode.shape(r, z); });
  const int k = 35;  // mid-depth row
  const double amplitude = std::abs(mode.shape(solver.cell_r_m(0), solver.cell_z_m(k)));
  double first_period_max = 0.0, last_period_max = 0.0, vr_max = 0.0;
  while (solver.time_s() < 20 * period) {
    solver.step();
    const double p = std::abs(std::as_const(solver).pressure()[solver.cell(0, k)]);
    if (solver.time_s() < period) first_period_max = std::max(first_period_max, p);
    if (solver.time_s() > 19 * period) last_period_max = std::max(last_period_max, p);
    vr_max = std::max(vr_max, std::abs(solver.velocity_r()[solver.r_face(1, k)]));
  }
  ASSERT_TRUE(solver.all_finite());
  // The axis cell swings with the analytic amplitude (1%: the mode is
  // 0.03% off in frequency, which leaves the peaks alone) and does not
  // grow or decay over 20 periods (0.5%).
  EXPECT_NEAR(first_period_max / amplitude, 1.0, 0.01);
  EXPECT_NEAR(last_period_max / first_period_max, 1.0, 0.005);
  // v_r on the first face (r = dr) stays at the mode's (1/(rho w)) kr
  // J1(kr dr) |sin(kz z)|: no 1/r growth. Measured 1.09 of it: the
  // energy-conserving axis mirror (r v_r odd) makes the divergence of the
  // first cell ~9% off for a field v_r ~ r (acoustic_solver.hpp), which
  // shows in this small velocity; bound 1.25.
  const double vr_bound = kr * std::cyl_bessel_j(1.0, kr * solver.dr_m()) * std::abs(std::sin(kz * solver.cell_z_m(k))) /
                          (kRho * 2 * kPi * f);
  EXPECT_LT(vr_max, 1.25 * vr_bound);
}

// ---------------------------------------------------------------------------
// The bubble source protocol (acoustic_solver.hpp).

// A hook that damps: dphi = -(gamma / K) int p dt with p linear over the
// step (the protocol's interpolation, integrated exactly: the trapezoid).
// Then dp/dt = -K div v - gamma p, which for one standing mode is the
// damped oscillator  p(t) = exp(-gamma t/2) [cos(W t) - gamma/(2W) sin(W t)],
// W = sqrt(w^2 - gamma^2/4), starting from p = mode, v = 0.
class DampingHook : public SourceHook {
 public:
  explicit DampingHook(double gamma) : gamma_(gamma) {}
  void add_source(const StepSource& s) override {
    for (std::size_t c = 0; c < s.void_fraction_change.size(); ++c) {
      const double mean_p = 0.5 * (s.pressure_start_pa[c] + s.pressure_end_pa[c]);
      s.void_fraction_change[c] = -gamma_ / s.stiffness_pa * mean_p * s.time_step_s;
    }
  }

 private:
  double gamma_;
};

TEST(AcousticSource, DampingHookGivesTheAnalyticDampedMode) {
  const int cells = 64;
  const double k = 3 * kPi / (2 * kHeight), w = kC * k, gamma = 0.05 * w;
  // Small dt (c dt = 0.1 h) so leapfrog's phase error (~1e-4 over the run)
  // stays below the tolerance.
  AcousticSolver solver(column(cells, 6, TimeScheme::leapfrog, 0.1 * (kHeight / cells) / kC));
  solver.set_state([&](double, double z) { return std::sin(k * z); });
  DampingHook hook(gamma);
  const double big_w = std::sqrt(w * w - 0.25 * gamma * gamma);
  double norm = 0.0;
  for (int c = 0; c < cells; ++c) norm += std::pow(std::sin(k * solver.cell_z_m(c)), 2);
  double worst = 0.0;
  const double period = 2 * kPi / w;
  for (int sample = 1; sample <= 40; ++sample) {
    while (solver.time_s() < sample * period / 4) solver.step(&hook);
    double amplitude = 0.0;
    for (int c = 0; c < cells; ++c) {
      amplitude += std::sin(k * solver.cell_z_m(c)) * std::as_const(solver).pressure()[solver.cell(0, c)];
    }
    amplitude /= norm;
    const double t = solver.time_s();
    const double exact = std::exp(-0.5 * gamma * t) * (std::cos(big_w * t) - 0.5 * gamma / big_w * std::sin(big_w * t));
    worst = std::max(worst, std::abs(amplitude - exact));
  }
  // 10 periods, amplitude down to exp(-gamma t / 2) = 0.21. Measured
  // deviation ~1e-4 (time discretisation and the 1st-order splitting);
  // bound 2e-3 of the initial amplitude. Were p_end taken after the source
  // or p_start from the wrong level, the rate would be off by O(1).
  EXPECT_LT(worst, 2e-3);
}

// The hook sees exactly p(t_n) and the source-free p(t_n + dt), and its
// dphi lands as rho c^2 dphi.
class RecordingHook : public SourceHook {
 public:
  void add_source(const StepSource& s) override {
    start.assign(s.pressure_start_pa.begin(), s.pressure_start_pa.end());
    end.assign(s.pressure_end_pa.begin(), s.pressure_end_pa.end());
    t = s.start_time_s;
    dt = s.time_step_s;
    stiffness = s.stiffness_pa;
    for (std::size_t c = 0; c < s.void_fraction_change.size(); ++c) {
      EXPECT_EQ(s.void_fraction_change[c], 0.0);
      s.void_fraction_change[c] = 1e-9 * double(c % 7);
    }
  }
  std::vector<double> start, end;
  double t = -1, dt = 0, stiffness = 0;
};

TEST(AcousticSource, HookSeesStartAndSourceFreeEndPressures) {
  for (TimeScheme scheme : {TimeScheme::leapfrog, TimeScheme::rk4}) {
    SCOPED_TRACE(std::string(time_scheme_name(scheme)));
    AcousticSettings s = crucible(12, 35, 6, scheme, 0.5);
    add_sonotrode(s, 5e-6);
    AcousticSolver with_hook(s), without(s);
    auto shape = [](double r, double z) { return 1e4 * std::cos(30 * r) * std::sin(20 * z); };
    with_hook.set_state(shape);
    without.set_state(shape);
    for (int n = 0; n < 5; ++n) {
      with_hook.step();
      without.step();
    }
    RecordingHook hook;
    const std::vector<double> before(with_hook.pressure().begin(), with_hook.pressure().end());
    with_hook.step(&hook);
    without.step();
    const auto cells = with_hook.fluid_cells();
    ASSERT_EQ(hook.start.size(), cells.size());
    EXPECT_DOUBLE_EQ(hook.t, 5 * s.time_step_s);
    EXPECT_DOUBLE_EQ(hook.dt, s.time_step_s);
    EXPECT_DOUBLE_EQ(hook.stiffness, kRho * kC * kC);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      ASSERT_EQ(hook.start[c], before[cells[c]]);
      ASSERT_EQ(hook.end[c], std::as_const(without).pressure()[cells[c]]);  // bit-identical: same operations
      ASSERT_DOUBLE_EQ(std::as_const(with_hook).pressure()[cells[c]], hook.end[c] + hook.stiffness * 1e-9 * double(c % 7));
    }
  }
}

class ThrowingHook : public SourceHook {
 public:
  void add_source(const StepSource&) override { throw std::runtime_error("bubble failed"); }
};

TEST(AcousticSource, ThrowingHookLeavesTheStateOfTheStepStart) {
  for (TimeScheme scheme : {TimeScheme::leapfrog, TimeScheme::rk4}) {
    AcousticSettings s = crucible(12, 35, 4, scheme, 0.5);
    add_sonotrode(s, 5e-6);
    AcousticSolver solver(s);
    solver.advance(20);
    const std::vector<double> p(solver.pressure().begin(), solver.pressure().end());
    const std::vector<double> vr(solver.velocity_r().begin(), solver.velocity_r().end());
    const double t = solver.time_s();
    ThrowingHook hook;
    EXPECT_THROW(solver.step(&hook), std::runtime_error);
    EXPECT_EQ(solver.time_s(), t);
    EXPECT_EQ(solver.step_count(), 20);
    for (int index : solver.fluid_cells()) ASSERT_EQ(std::as_const(solver).pressure()[index], p[index]);
    const auto vr_after = solver.velocity_r();
    for (std::size_t i = 0; i < vr.size(); ++i) ASSERT_EQ(vr_after[i], vr[i]);
    // And it goes on as if nothing happened.
    AcousticSolver reference(s);
    reference.advance(21);
    solver.step();
    for (int index : solver.fluid_cells()) {
      ASSERT_EQ(std::as_const(solver).pressure()[index], std::as_const(reference).pressure()[index]);
    }
  }
}

// ---------------------------------------------------------------------------
// Nonlinear convective terms (effect "nonlinear", off by default): on a
// standing wave their effect is quadratic in the amplitude, so the
// relative change they make doubles when the amplitude doubles, and both
// time schemes see the same change.

TEST(AcousticNonlinear, ConvectiveTermsAreQuadraticAndSchemeIndependent) {
  const int cells = 64;
  const double k = 3 * kPi / (2 * kHeight), w = kC * k, t_end = 1.3 * 2 * kPi / w;
  auto run = [&](TimeScheme scheme, bool nonlinear, double amplitude) {
    AcousticSettings s = column(cells, 6, scheme, 0.2 * (kHeight / cells) / kC);
    EXPECT_FALSE(s.nonlinear);  // off by default
    s.nonlinear = nonlinear;
    AcousticSolver solver(s);
    solver.set_state([&](double, double z) { return amplitude * std::sin(k * z); });
    while (solver.time_s() < t_end) solver.step();
    EXPECT_TRUE(solver.all_finite());
    std::vector<double> p;
    for (int c = 0; c < cells; ++c) p.push_back(std::as_const(solver).pressure()[solver.cell(0, c)]);
    return p;
  };
  auto relative_change = [&](TimeScheme scheme, double amplitude) {
    const auto linear = run(scheme, false, amplitude), nonlinear = run(scheme, true, amplitude);
    double diff = 0.0, norm = 0.0;
    for (int c = 0; c < cells; ++c) {
      diff += std::pow(nonlinear[c] - linear[c], 2);
      norm += linear[c] * linear[c];
    }
    return std::sqrt(diff / norm);
  };
  const double p1 = 1e6;  // 1 MPa: Mach number p / (rho c^2) = 2e-5
  const double d1 = relative_change(TimeScheme::leapfrog, p1), d2 = relative_change(TimeScheme::leapfrog, 2 * p1);
  const double d1_rk4 = relative_change(TimeScheme::rk4, p1);
  // The change is O(Mach x w t) ~ 1e-4: present, far above rounding, and
  // small.
  EXPECT_GT(d1, 1e-7);
  EXPECT_LT(d1, 1e-2);
  // Quadratic terms: relative change proportional to the amplitude (the
  // cubic correction is O(Mach) smaller): 2 within 1%.
  EXPECT_NEAR(d2 / d1, 2.0, 0.02);
  // Leapfrog (lagged convective terms) and RK4 agree within 5%.
  EXPECT_NEAR(d1_rk4 / d1, 1.0, 0.05);
}

// An independent reference for the convective terms' sign and size: with
// them, the model admits the exact up-going simple wave p = rho c v,
// v_t + (c + v) v_z = 0 (substitute p = rho c v into both equations), so
// each value travels at c + v and the peak U at c + U until a shock forms
// (at t = sigma e^(1/2) / U = 82 us here; the run ends at 20 us). The
// nonlinear peak is ahead of the linear one by U t = 2 mm.
TEST(AcousticNonlinear, SimpleWavePeakTravelsAtCPlusV) {
  const double sigma = 0.005, z0 = -0.12, u = 100.0, t_end = 20e-6;
  auto g = [&](double z) { return u * std::exp(-(z - z0) * (z - z0) / (2 * sigma * sigma)); };
  for (TimeScheme scheme : {TimeScheme::leapfrog, TimeScheme::rk4}) {
    SCOPED_TRACE(std::string(time_scheme_name(scheme)));
    double peak_z[2] = {0, 0}, peak_p[2] = {0, 0};
    for (int nonlinear = 0; nonlinear < 2; ++nonlinear) {
      const int cells = 1750;  // 0.1 mm: 50 cells per sigma
      AcousticSettings s = column(cells, 6, scheme, 1.0);
      s.time_step_s = 0.5 * max_stable_time_step_s(s);
      s.time_step_s = t_end / std::ceil(t_end / s.time_step_s);
      s.nonlinear = nonlinear == 1;
      AcousticSolver solver(s);
      solver.set_state([&](double, double z) { return kRho * kC * g(z); }, {}, [&](double, double z) { return g(z); });
      solver.advance(std::llround(t_end / s.time_step_s));
      const auto p = std::as_const(solver).pressure();
      int best = 1;
      for (int k = 1; k < cells - 1; ++k) {
        if (p[solver.cell(0, k)] > p[solver.cell(0, best)]) best = k;
      }
      // Parabola through the three largest samples.
      const double ym = p[solver.cell(0, best - 1)], y0 = p[solver.cell(0, best)], yp = p[solver.cell(0, best + 1)];
      const double curvature = ym - 2 * y0 + yp;
      peak_z[nonlinear] = solver.cell_z_m(best) + 0.5 * (ym - yp) / curvature * solver.dz_m();
      peak_p[nonlinear] = y0 - 0.125 * (ym - yp) * (ym - yp) / curvature;
    }
    // Linear: the peak at z0 + c t (to 1e-3 of the shift).
    EXPECT_NEAR(peak_z[0], z0 + kC * t_end, 1e-3 * u * t_end);
    // Nonlinear: ahead by U t within 2% (measured +0.3% leapfrog, whose
    // convective terms are lagged half a step, and -0.02% RK4), with the
    // peak value kept (1%; measured 0.17%, 0.002%).
    EXPECT_NEAR((peak_z[1] - peak_z[0]) / (u * t_end), 1.0, 0.02);
    EXPECT_NEAR(peak_p[1] / (kRho * kC * u), 1.0, 0.01);
  }
}

TEST(AcousticNonlinear, DrivenCrucibleStaysFinite) {
  AcousticSettings s = crucible(24, 70, 6, TimeScheme::leapfrog, 0.5);
  add_sonotrode(s, 10e-6);
  s.nonlinear = true;
  AcousticSolver solver(s);
  while (solver.time_s() < 3 / 17.7e3) solver.step();
  EXPECT_TRUE(solver.all_finite());
  EXPECT_GT(solver.acoustic_energy_j(), 0.0);
}

// ---------------------------------------------------------------------------
// Grid, probes, settings.

TEST(AcousticGrid, LayoutMaskAndProbeInterpolation) {
  AcousticSettings s = crucible(12, 35, 6, TimeScheme::leapfrog, 0.5);
  add_sonotrode(s, 0.0);
  AcousticSolver solver(s);
  EXPECT_DOUBLE_EQ(solver.dr_m(), 0.005);
  EXPECT_DOUBLE_EQ(solver.dz_m(), 0.005);
  EXPECT_EQ(solver.sonotrode_columns(), 2);
  EXPECT_EQ(solver.sonotrode_rows(), 4);
  EXPECT_DOUBLE_EQ(solver.sonotrode_radius_m(), 0.01);
  EXPECT_DOUBLE_EQ(solver.sonotrode_depth_m(), 0.02);
  // 12 x 35 cells less the 2 x 4 of the body.
  EXPECT_EQ(solver.fluid_cells().size(), std::size_t(12 * 35 - 2 * 4));
  std::size_t marked = 0;
  for (auto m : solver.fluid_mask()) marked += m;
  EXPECT_EQ(marked, solver.fluid_cells().size());
  EXPECT_FALSE(solver.is_fluid(0, 34));
  EXPECT_TRUE(solver.is_fluid(2, 34));
  EXPECT_TRUE(solver.is_fluid(0, 30));
  for (int index : solver.fluid_cells()) {
    const auto [i, k] = solver.cell_ik(index);
    ASSERT_EQ(solver.cell(i, k), std::size_t(index));
  }
  EXPECT_TRUE(solver.contains(0.01, -0.01));  // on the body's side wall
  EXPECT_FALSE(solver.contains(0.005, -0.01));
  EXPECT_FALSE(solver.contains(0.07, -0.01));
  EXPECT_THROW(solver.probe(0.005, -0.01), std::invalid_argument);
  // A field bilinear in (r, z) is interpolated exactly between cell
  // centres away from the boundaries (1e-9 relative).
  solver.set_state([](double r, double z) { return 1e5 * (1 + 20 * r + 7 * z + 300 * r * z); });
  for (auto [r, z] : {std::pair{0.0234, -0.0817}, std::pair{0.041, -0.15}, std::pair{0.0126, -0.031}}) {
    const double exact = 1e5 * (1 + 20 * r + 7 * z + 300 * r * z);
    EXPECT_NEAR(solver.probe(r, z).pressure_pa, exact, 1e-9 * std::abs(exact)) << r << ", " << z;
  }
  // At rest the tip does not move and nothing happens.
  AcousticSolver rest(s);
  rest.advance(50);
  EXPECT_EQ(rest.acoustic_energy_j(), 0.0);
}

TEST(AcousticGrid, BadSettingsAreRefusedWithTheFieldAndRange) {
  auto message_of = [](const AcousticSettings& s) -> std::string {
    try {
      AcousticSolver solver(s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const AcousticSettings good = crucible(24, 70, 6, TimeScheme::leapfrog, 0.5);
  auto with = [&](auto change) {
    AcousticSettings s = good;
    change(s);
    return message_of(s);
  };
  EXPECT_EQ(message_of(good), "");
  EXPECT_NE(with([](auto& s) { s.order = 5; }).find("order = 5: valid one of [2, 4, 6]"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.radial_cells = 2; }).find("radial_cells = 2: valid [3,"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.axial_cells = 0; }).find("axial_cells = 0"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.height_m = -1; }).find("height_m = -1"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.medium.sound_speed_m_s = 0; }).find("medium.sound_speed_m_s = 0"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.time_step_s = 0; }).find("time_step_s = 0: valid (0,"), std::string::npos);
  EXPECT_NE(with([](auto& s) { s.sonotrode.tip_radius_m = 0.059; }).find("sonotrode.tip_radius_m = 0.059: valid"),
            std::string::npos);
  EXPECT_NE(with([](auto& s) {
              s.sonotrode.tip_radius_m = 0.01;
              s.sonotrode.immersion_depth_m = 0.174;
            }).find("sonotrode.immersion_depth_m = 0.174: valid"),
            std::string::npos);
  EXPECT_NE(with([](auto& s) {
              s.geometry = Geometry::planar_z;
              s.sonotrode.tip_radius_m = 0.01;
              s.sonotrode.immersion_depth_m = 0.02;
            }).find("valid 0 for the planar_z geometry"),
            std::string::npos);
  EXPECT_EQ(parse_time_scheme("rk4"), TimeScheme::rk4);
  EXPECT_EQ(parse_time_scheme("leapfrog"), TimeScheme::leapfrog);
  EXPECT_THROW(parse_time_scheme("euler"), std::invalid_argument);
}

// set_time_step_s re-staggers leapfrog: halving dt mid-run changes the
// mode's frequency only by leapfrog's own (w dt)^2 / 24.
TEST(AcousticGrid, ChangingTheTimeStepKeepsTheSolution) {
  const int cells = 32;
  const double k = kPi / (2 * kHeight), w = kC * k, period = 2 * kPi / w;
  const double dt = 0.5 * (kHeight / cells) / kC;
  AcousticSolver solver(column(cells, 6, TimeScheme::leapfrog, dt));
  solver.set_state([&](double, double z) { return std::sin(k * z); });
  while (solver.time_s() < 0.3 * period) solver.step();
  solver.set_time_step_s(0.5 * dt);
  while (solver.time_s() < 1.25 * period) solver.step();
  double error = 0.0;
  for (int c = 0; c < cells; ++c) {
    const double exact = std::sin(k * solver.cell_z_m(c)) * std::cos(w * solver.time_s());
    error = std::max(error, std::abs(std::as_const(solver).pressure()[solver.cell(0, c)] - exact));
  }
  // Without the re-staggering the velocity would be half a step off, an
  // error O(w dt / 2) ~ 1e-2; with it, measured 1.0e-4.
  EXPECT_LT(error, 1e-3);
  EXPECT_THROW(solver.set_time_step_s(10 * dt), std::invalid_argument);
}

}  // namespace
}  // namespace sonodem::acoustic
