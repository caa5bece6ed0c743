// Physics tests of the pulse field (coupling/pulse_field.hpp,
// docs/physics.md section 5): the prescribed pulse signal and the radial
// flow it drives around a bubble.
//
// References are computed here independently of the code under test: the
// inverse-square decay and continuity at the core, the material derivative
// by finite differences along a fluid-particle path, and the divergence and
// curl by finite differences. Each tolerance is stated next to its check
// with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "coupling/pulse_field.hpp"
#include "support/paper_particle_constants.hpp"

namespace sonodem {
namespace {

using Eigen::Vector3d;
using test_support::kMeltDensity;
using test_support::kMeltViscosity;

// ---------------------------------------------------------------------------
// Pulse field (docs/physics.md section 5)

constexpr double kBubbleRadius = 10e-6;  // core radius a = 5 R_b = 50 um

dem::PulseField test_pulse(dem::PulseSignal signal) {
  return dem::PulseField(Vector3d(0.02, -0.05, 0.0), kBubbleRadius, std::move(signal), kMeltDensity,
                         kMeltViscosity);
}

// U: 0 -> 100 m/s over 1 us, then down to 20 m/s at 2 us.
dem::PulseSignal ramp_signal() { return dem::PulseSignal::table({0.0, 1e-6, 2e-6}, {0.0, 100.0, 20.0}); }

TEST(PulseSignal, TableInterpolatesAndHoldsEnds) {
  const auto s = ramp_signal();
  EXPECT_NEAR(s.at(0.5e-6).velocity_m_s, 50.0, 1e-12);
  EXPECT_NEAR(s.at(0.5e-6).rate_m_s2, 1e8, 1e-4);
  EXPECT_NEAR(s.at(1.5e-6).velocity_m_s, 60.0, 1e-12);
  EXPECT_NEAR(s.at(1.5e-6).rate_m_s2, -8e7, 1e-4);
  EXPECT_EQ(s.at(-1.0).velocity_m_s, 0.0);
  EXPECT_EQ(s.at(-1.0).rate_m_s2, 0.0);
  EXPECT_EQ(s.at(5e-6).velocity_m_s, 20.0);
  EXPECT_EQ(s.at(5e-6).rate_m_s2, 0.0);
  const auto c = dem::PulseSignal::constant(100.0);
  EXPECT_EQ(c.at(3.0).velocity_m_s, 100.0);
  EXPECT_EQ(c.at(3.0).rate_m_s2, 0.0);
  EXPECT_THROW(dem::PulseSignal::table({0.0, 0.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(dem::PulseSignal::table({0.0, 1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(dem::PulseSignal::table({}, {}), std::invalid_argument);
}

TEST(PulseSignal, AnAccelerationColumnGivesTheRateAndLeavesTheVelocity) {
  // The column is the mean dU/dt over [t_i, t_i+1): used as the rate there,
  // even where it disagrees with the velocities' slope (here 0); the
  // velocity is the linear interpolant either way, held with rate 0
  // outside the table (the last point's value is never used).
  const auto s = dem::PulseSignal::table({0.0, 1e-6, 2e-6}, {1.0, 1.0, 1.0}, {5.0, -3.0, 7.0});
  EXPECT_EQ(s.at(0.0).rate_m_s2, 5.0);
  EXPECT_EQ(s.at(0.5e-6).rate_m_s2, 5.0);
  EXPECT_EQ(s.at(1e-6).rate_m_s2, -3.0);
  EXPECT_EQ(s.at(1.5e-6).rate_m_s2, -3.0);
  EXPECT_EQ(s.at(2e-6).rate_m_s2, 0.0);
  EXPECT_EQ(s.at(-1.0).rate_m_s2, 0.0);
  EXPECT_EQ(s.at(0.5e-6).velocity_m_s, 1.0);
  // Without the column: the slope of the interpolant, as before.
  const auto plain = dem::PulseSignal::table({0.0, 1e-6, 2e-6}, {1.0, 1.0, 1.0});
  EXPECT_EQ(plain.at(0.5e-6).rate_m_s2, 0.0);
  EXPECT_THROW(dem::PulseSignal::table({0.0, 1.0}, {1.0, 2.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(dem::PulseSignal::table({0.0, 1.0}, {1.0, 2.0}, {1.0, std::nan("")}), std::invalid_argument);
}

TEST(PulseField, MaterialDerivativeMatchesAClosedFormPulse) {
  // A bubble wall R(t) = R0 + A sin(w t): U = dR/dt = A w cos(w t) and
  // dU/dt = -A w^2 sin(w t), exact. The table holds U at t_i = i h and, as
  // its acceleration column, the exact mean of dU/dt over [t_i, t_i+1),
  // (U(t_i+1) - U(t_i)) / h from the closed form (what the bubble
  // integrator records for its step). The field's Dv/Dt is compared with
  // the closed form U'(t) q - 2 (U(t) q)^2 / r (q = (a/r)^2 beyond the core;
  // U'(t) inside) at the intervals' midpoints.
  constexpr double kPi = std::numbers::pi;
  const double amplitude = 20e-6, w = 2 * kPi * 1e5;  // |U| <= 12.6 m/s, |U'| <= 7.9e6 m/s2
  const double period = 2 * kPi / w, h = period / 64;
  const auto U = [&](double t) { return amplitude * w * std::cos(w * t); };
  const auto dU = [&](double t) { return -amplitude * w * w * std::sin(w * t); };
  std::vector<double> time, velocity, acceleration;
  for (int i = 0; i <= 128; ++i) {
    time.push_back(i * h);
    velocity.push_back(U(i * h));
  }
  for (int i = 0; i < 128; ++i) acceleration.push_back((velocity[i + 1] - velocity[i]) / h);
  acceleration.push_back(0.0);
  const auto field = test_pulse(dem::PulseSignal::table(time, velocity, acceleration));
  const auto differenced = test_pulse(dem::PulseSignal::table(time, velocity));
  const double a = field.core_radius_m();
  const Vector3d dir = Vector3d(0.6, -0.48, 0.64).normalized();
  double worst_convective_share = 0;
  for (double r : {0.5 * a, 1.5 * a, 3.0 * a}) {
    const Vector3d x = field.centre_m() + r * dir;
    const double q = r <= a ? 1.0 : (a / r) * (a / r);
    for (int i = 0; i < 128; i += 5) {
      const double t = (i + 0.5) * h;
      const double local = dU(t) * q;
      const double convective = r <= a ? 0.0 : -2.0 * std::pow(U(t) * q, 2) / r;
      const double expected = local + convective;
      const Vector3d got = field.sample(x, t).material_derivative;
      // The mean of U' over an interval differs from U' at its midpoint by
      // at most |d3U/dt3| h^2 / 24 = A w^2 (w h)^2 / 24 = 4.0e-4 A w^2; the
      // linear interpolant of U misses U(mid) by at most |U''| h^2 / 8 =
      // 1.2e-3 A w, so U^2 by 2.4e-3 (A w)^2. Tolerance: those, rounded up.
      const double tolerance = 5e-4 * amplitude * w * w * q + 3e-3 * 2.0 * std::pow(amplitude * w * q, 2) / r;
      EXPECT_NEAR(got.dot(dir), expected, tolerance) << "r / a = " << r / a << ", t = " << t;
      EXPECT_NEAR((got - got.dot(dir) * dir).norm(), 0.0, 1e-9 * amplitude * w * w) << "radial";
      // With the column equal to the interpolant's slope (a consistent
      // trace), differencing gives the same to rounding.
      EXPECT_NEAR(differenced.sample(x, t).material_derivative.dot(dir), got.dot(dir), 1e-9 * amplitude * w * w);
      if (r > a) worst_convective_share = std::max(worst_convective_share, std::abs(convective / expected));
    }
  }
  // The convective part is large enough here to be checked, not lost in
  // the tolerance: beyond the core it reaches more than 5% of Dv/Dt.
  EXPECT_GT(worst_convective_share, 0.05);
  // The impulse: inside the core, the field's Dv/Dt integrated over a run
  // of whole intervals is the closed form's velocity change (to rounding):
  // the pressure-gradient force on a particle delivers exactly rho V dU.
  const Vector3d x = field.centre_m() + 0.5 * a * dir;
  double integral = 0;
  for (int i = 3; i < 70; ++i) integral += h * field.sample(x, (i + 0.5) * h).material_derivative.dot(dir);
  EXPECT_NEAR(integral, U(70 * h) - U(3 * h), 1e-12 * amplitude * w);
}

TEST(PulseField, InverseSquareDecayBeyondCoreAndContinuityAtCore) {
  const auto field = test_pulse(dem::PulseSignal::constant(100.0));
  const double a = field.core_radius_m();
  EXPECT_DOUBLE_EQ(a, 5 * kBubbleRadius);
  const Vector3d dir = Vector3d(0.3, -0.8, 0.52).normalized();
  const Vector3d c = field.centre_m();
  // Radial and of magnitude U inside the core.
  const Vector3d inside = field.velocity(c + 0.3 * a * dir, 0.0);
  EXPECT_NEAR((inside - 100.0 * dir).norm(), 0.0, 1e-12 * 100.0);
  // 1/r^2 beyond: |v(2r)| / |v(r)| = 1/4, |v(r)| = U (a/r)^2. 1e-9 relative:
  // r - c loses ~1e-11 relative to rounding (centimetre centre, 1e-4 m offset).
  for (double r : {1.5 * a, 3.0 * a, 20.0 * a}) {
    const Vector3d v1 = field.velocity(c + r * dir, 0.0);
    const Vector3d v2 = field.velocity(c + 2 * r * dir, 0.0);
    EXPECT_NEAR(v2.norm() / v1.norm(), 0.25, 1e-9) << "r / a = " << r / a;
    EXPECT_NEAR(v1.norm(), 100.0 * (a / r) * (a / r), 1e-9 * v1.norm());
    EXPECT_NEAR(v1.normalized().dot(dir), 1.0, 1e-12);
  }
  // Continuity at r = a: the jump across [a (1 - 1e-8), a (1 + 1e-8)] is
  // U * O(2e-8) from the slope; 1e-6 U bounds it with rounding.
  const Vector3d just_in = field.velocity(c + a * (1 - 1e-8) * dir, 0.0);
  const Vector3d just_out = field.velocity(c + a * (1 + 1e-8) * dir, 0.0);
  EXPECT_NEAR((just_in - just_out).norm(), 0.0, 1e-6 * 100.0);
  // The centre: zero, not NaN.
  const auto at_centre = field.sample(c, 0.0);
  EXPECT_EQ(at_centre.velocity, Vector3d::Zero());
  EXPECT_EQ(at_centre.material_derivative, Vector3d::Zero());
  EXPECT_EQ(at_centre.density, kMeltDensity);
  EXPECT_EQ(at_centre.viscosity, kMeltViscosity);
}

// The position at time t1 of the fluid particle that is at x0 at t0
// (classic RK4, `steps` steps).
Vector3d follow_path(const dem::PulseField& field, Vector3d x, double t0, double t1, int steps) {
  const double h = (t1 - t0) / steps;
  double t = t0;
  for (int k = 0; k < steps; ++k) {
    const Vector3d k1 = field.velocity(x, t);
    const Vector3d k2 = field.velocity(x + 0.5 * h * k1, t + 0.5 * h);
    const Vector3d k3 = field.velocity(x + 0.5 * h * k2, t + 0.5 * h);
    const Vector3d k4 = field.velocity(x + h * k3, t + h);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
  }
  return x;
}

TEST(PulseField, MaterialDerivativeMatchesFiniteDifferencesAlongAPath) {
  const auto field = test_pulse(ramp_signal());
  const double a = field.core_radius_m();
  const Vector3d c = field.centre_m();
  const Vector3d dir = Vector3d(-0.4, 0.7, 0.2).normalized();
  // Inside the ramp segments (U linear there), beyond the core and inside.
  for (double t0 : {0.4e-6, 1.3e-6}) {
    for (double r : {0.5 * a, 1.6 * a, 2.0 * a, 5.0 * a}) {
      const Vector3d x0 = c + r * dir;
      const double h = 1e-9;
      const Vector3d x_plus = follow_path(field, x0, t0, t0 + h, 8);
      const Vector3d x_minus = follow_path(field, x0, t0, t0 - h, 8);
      const Vector3d fd = (field.velocity(x_plus, t0 + h) - field.velocity(x_minus, t0 - h)) / (2 * h);
      const Vector3d analytic = field.sample(x0, t0).material_derivative;
      // Central differences: error ~ C (h |v| / r)^2 (the path's time scale
      // is r/|v| >= 2 us here; C ~ 10 from the r^-2 profile), seen up to
      // 1.4e-6 (r = 1.6 a); rounding ~1e-16 |v| / (h |Dv/Dt|) ~ 1e-13. The
      // RK4 path error (8 steps of h/8) is far smaller. Tolerance 1e-5
      // relative; dropping the convective term fails it by ~0.1-0.4.
      EXPECT_NEAR((fd - analytic).norm(), 0.0, 1e-5 * analytic.norm())
          << "t0 = " << t0 << ", r / a = " << r / a;
    }
  }
  // The convective part matters beyond the core: at t = 0.5 us, r = 2a,
  // Dv/Dt = U' (1/4) - 2 U^2 / (16 r) = 2.5e7 - 3.125e6 m/s2 (radial).
  const Vector3d x = c + 2 * a * dir;
  const Vector3d dvdt = field.sample(x, 0.5e-6).material_derivative;
  EXPECT_NEAR(dvdt.dot(dir), 2.5e7 - 2.0 * 50.0 * 50.0 / 16.0 / (2 * a), 1e-6 * 2.5e7);
}

TEST(PulseField, DivergenceFreeBeyondCoreAndIrrotational) {
  const auto field = test_pulse(dem::PulseSignal::constant(100.0));
  const double a = field.core_radius_m();
  const Vector3d c = field.centre_m();
  for (const Vector3d& dir : {Vector3d(1, 0, 0), Vector3d(0.3, -0.8, 0.52).normalized(),
                              Vector3d(-1, 1, 1).normalized()}) {
    for (double r : {1.5 * a, 4.0 * a}) {
      const Vector3d x = c + r * dir;
      const double h = 1e-4 * r;
      double div = 0.0;
      Eigen::Matrix3d grad;  // grad(i, j) = d v_i / d x_j
      for (int j = 0; j < 3; ++j) {
        const Vector3d e = h * Vector3d::Unit(j);
        grad.col(j) = (field.velocity(x + e, 0.0) - field.velocity(x - e, 0.0)) / (2 * h);
        div += grad(j, j);
      }
      const double scale = field.velocity(x, 0.0).norm() / r;  // size of each gradient entry
      // Truncation (h/r)^2 ~ 1e-8 of the entries; rounding ~1e-16 |v| / h
      // ~ 1e-10 of them (offsets are 1e-4 m on a 5e-2 m centre: 1e-11).
      // Tolerance 1e-6 of the scale.
      EXPECT_NEAR(div, 0.0, 1e-6 * scale) << "r / a = " << r / a;
      const Vector3d curl(grad(2, 1) - grad(1, 2), grad(0, 2) - grad(2, 0), grad(1, 0) - grad(0, 1));
      EXPECT_NEAR(curl.norm(), 0.0, 1e-6 * scale);
      EXPECT_EQ(field.sample(x, 0.0).vorticity, Vector3d::Zero());
    }
  }
  // Inside the core the flow is a source: div v = 2 U / r.
  const double r = 0.5 * a;
  const Vector3d x = c + r * Vector3d(0, 1, 0);
  const double h = 1e-4 * r;
  double div = 0.0;
  for (int j = 0; j < 3; ++j) {
    const Vector3d e = h * Vector3d::Unit(j);
    div += (field.velocity(x + e, 0.0)[j] - field.velocity(x - e, 0.0)[j]) / (2 * h);
  }
  EXPECT_NEAR(div, 2 * 100.0 / r, 1e-6 * 2 * 100.0 / r);
}

}  // namespace
}  // namespace sonodem
