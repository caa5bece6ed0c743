// Physics tests of the fluid force kernels (dem/fluid/fluid_forces.hpp,
// docs/physics.md section 4 table): Di Felice drag, gravity and buoyancy,
// the pressure gradient, Saffman lift, and the Magnus torque and lift.
//
// References are computed here independently of the code under test: the
// drag law written out from the Di Felice formula, its Stokes limit, and
// each force's closed form for the paper's particles in the melt
// (tests/support/paper_particle_constants.hpp). Each tolerance is stated
// next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <numbers>

#include "dem/fluid/fluid_forces.hpp"
#include "support/paper_particle_constants.hpp"

namespace sonodem {
namespace {

constexpr double kPi = std::numbers::pi;
using Eigen::Vector3d;
using test_support::kMeltDensity;
using test_support::kMeltViscosity;
using test_support::kParticleDensity;
using test_support::kRadius;

// ---------------------------------------------------------------------------
// Fluid forces (docs/physics.md section 4 table)

dem::FluidSample melt_moving_at(const Vector3d& v) {
  dem::FluidSample f;
  f.velocity = v;
  f.density = kMeltDensity;
  f.viscosity = kMeltViscosity;
  return f;
}

double particle_mass() { return kParticleDensity * 4.0 / 3.0 * kPi * std::pow(kRadius, 3); }

// Relative speed at which Re = rho eps 2R |v-u| / mu takes a given value.
double speed_for_reynolds(double re, double eps) {
  return re * kMeltViscosity / (kMeltDensity * eps * 2.0 * kRadius);
}

TEST(DiFeliceDrag, StokesLimitAtLowReynolds) {
  const double re = 1e-4;
  const double speed = speed_for_reynolds(re, 1.0);
  const Vector3d dir = Vector3d(1, 2, -2).normalized();
  const auto fluid = melt_moving_at(speed * dir);
  const Vector3d u = Vector3d::Zero();
  const auto drag = dem::di_felice_drag(fluid, u, kRadius, 1.0);
  EXPECT_NEAR(drag.reynolds_number, re, 1e-12 * re);
  const Vector3d stokes = 3.0 * kPi * kMeltViscosity * 2.0 * kRadius * (fluid.velocity - u);
  // Within 5% of Stokes (the brief's check): the Re -> 0 limit of Di Felice
  // is 0.96 Stokes (4.8^2 / 24), and at Re = 1e-4 the factor is
  // 0.96 (1 + (0.63/4.8) sqrt Re)^2 = 0.9625.
  EXPECT_NEAR(drag.force_n.norm() / stokes.norm(), 1.0, 0.05);
  // Exactly: F = 0.96 Stokes (1 + (0.63/4.8) sqrt Re)^2 at eps = 1
  // (an identity of the formula; 1e-12 for rounding).
  const double factor = std::pow(1.0 + 0.63 / 4.8 * std::sqrt(re), 2);
  EXPECT_NEAR((drag.force_n - 0.96 * factor * stokes).norm(), 0.0, 1e-12 * stokes.norm());
}

TEST(DiFeliceDrag, StokesLimitWithVoidFraction) {
  const double eps = 0.7;
  const double re = 1e-6;
  const double speed = speed_for_reynolds(re, eps);
  const auto fluid = melt_moving_at(Vector3d(0, speed, 0));
  const auto drag = dem::di_felice_drag(fluid, Vector3d::Zero(), kRadius, eps);
  // Limit: 0.96 Stokes eps^-(1 + 3.7). The remaining corrections are
  // (1 + 0.13125 sqrt Re)^2 - 1 = 2.6e-4 and beta - 3.7 ~ 1e-9 (log10 Re = -6):
  // 3e-4 relative covers both.
  const double limit = 0.96 * 3.0 * kPi * kMeltViscosity * 2.0 * kRadius * speed * std::pow(eps, -4.7);
  EXPECT_NEAR(drag.force_n.y(), limit, 3e-4 * limit);
  EXPECT_NEAR(drag.beta, 3.7, 1e-8);
}

TEST(DiFeliceDrag, ZeroRelativeVelocityIsFiniteZero) {
  const auto fluid = melt_moving_at(Vector3d(0.3, 0, 0));
  const auto drag = dem::di_felice_drag(fluid, Vector3d(0.3, 0, 0), kRadius, 0.8);
  EXPECT_TRUE(drag.force_n.allFinite());
  EXPECT_EQ(drag.force_n, Vector3d::Zero());
  EXPECT_EQ(drag.reynolds_number, 0.0);
  EXPECT_EQ(drag.beta, 3.7);
}

TEST(DiFeliceDrag, HandComputedValueAtReynoldsTen) {
  const double re = 10.0;
  const double speed = speed_for_reynolds(re, 1.0);  // 0.421 m/s
  const Vector3d u(0.1, -0.2, 0.05);
  const Vector3d dir = Vector3d(-3, 1, 2).normalized();
  const auto fluid = melt_moving_at(u + speed * dir);
  const auto drag = dem::di_felice_drag(fluid, u, kRadius, 1.0);
  // C_d = (0.63 + 4.8 / sqrt 10)^2 = (0.63 + 1.5178933)^2 = 2.1478933^2 = 4.6134455.
  EXPECT_NEAR(drag.drag_coefficient, 4.6134455, 1e-6);
  const double cd = std::pow(0.63 + 4.8 / std::sqrt(10.0), 2);
  const double magnitude = 0.5 * kMeltDensity * speed * speed * cd * kPi * kRadius * kRadius;
  // 1e-12: same formula, evaluated by another route (C_d from Re).
  EXPECT_NEAR(drag.force_n.norm(), magnitude, 1e-12 * magnitude);
  // Along v - u, opposite to the particle's velocity relative to the fluid.
  EXPECT_NEAR(drag.force_n.normalized().dot(dir), 1.0, 1e-14);
  EXPECT_LT(drag.force_n.dot(u - fluid.velocity), 0.0);
  // beta at Re = 10: 3.7 - 0.65 exp(-(1.5 - 1)^2 / 2) = 3.7 - 0.65 e^-0.125.
  EXPECT_NEAR(drag.beta, 3.7 - 0.65 * std::exp(-0.125), 1e-14);
}

TEST(DiFeliceDrag, VoidFractionEntersReynoldsAndExponent) {
  const double eps = 0.6;
  const double re = 10.0;
  const double speed = speed_for_reynolds(re, eps);
  const auto fluid = melt_moving_at(Vector3d(speed, 0, 0));
  const auto drag = dem::di_felice_drag(fluid, Vector3d::Zero(), kRadius, eps);
  EXPECT_NEAR(drag.reynolds_number, re, 1e-12 * re);
  const double beta = 3.7 - 0.65 * std::exp(-0.125);
  const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
  const double expected = 0.5 * kMeltDensity * speed * speed * cd * kPi * kRadius * kRadius * std::pow(eps, -beta);
  EXPECT_NEAR(drag.force_n.x(), expected, 1e-12 * expected);
}

TEST(GravityBuoyancy, AluminiumParticleSinksInAluminiumMelt) {
  const double m = particle_mass();
  const Vector3d g(0, -9.81, 0);  // y up, negative downwards (the paper's frame)
  const Vector3d f = dem::gravity_buoyancy_force(m, kParticleDensity, kMeltDensity, g);
  EXPECT_LT(f.y(), 0.0);  // rho_p 2600 > rho_f 2375: sinks
  // (1 - 2375/2600) m g = (225/2600) m g; 1e-14 for rounding.
  EXPECT_NEAR(f.y(), -(225.0 / 2600.0) * m * 9.81, 1e-14 * m * 9.81);
  EXPECT_EQ(f.x(), 0.0);
  // A lighter particle rises; a neutral one feels nothing.
  EXPECT_GT(dem::gravity_buoyancy_force(m, 2000.0, kMeltDensity, g).y(), 0.0);
  EXPECT_EQ(dem::gravity_buoyancy_force(m, kMeltDensity, kMeltDensity, g).norm(), 0.0);
}

TEST(PressureGradient, IsDisplacedFluidMassTimesFluidAcceleration) {
  auto fluid = melt_moving_at(Vector3d::Zero());
  fluid.material_derivative = Vector3d(1e6, -2e6, 3e5);
  const double m = particle_mass();
  const Vector3d f = dem::pressure_gradient_force(fluid, m, kParticleDensity);
  const double displaced = kMeltDensity * 4.0 / 3.0 * kPi * std::pow(kRadius, 3);
  EXPECT_NEAR((f - displaced * fluid.material_derivative).norm(), 0.0, 1e-14 * f.norm());
}

TEST(SaffmanLift, ValueDirectionAndZeroWithoutVorticity) {
  auto fluid = melt_moving_at(Vector3d(1.0, 0, 0));
  const Vector3d u = Vector3d::Zero();
  EXPECT_EQ(dem::saffman_lift_force(fluid, u, kRadius), Vector3d::Zero());
  const double omega = 4e4;
  fluid.vorticity = Vector3d(0, 0, omega);
  const Vector3d f = dem::saffman_lift_force(fluid, u, kRadius);
  // (v - u) x Omega = x_hat x (omega z_hat) = -omega y_hat; magnitude
  // 1.61 d^2 sqrt(mu rho) sqrt(omega) |v - u|.
  const double d = 2 * kRadius;
  const double magnitude = 1.61 * d * d * std::sqrt(kMeltViscosity * kMeltDensity) * std::sqrt(omega) * 1.0;
  EXPECT_NEAR(f.y(), -magnitude, 1e-12 * magnitude);
  EXPECT_NEAR(f.x(), 0.0, 1e-14 * magnitude);
  EXPECT_NEAR(f.z(), 0.0, 1e-14 * magnitude);
}

TEST(Magnus, TorqueAndLiftAsWrittenInPhysicsMd) {
  auto fluid = melt_moving_at(Vector3d(0.5, 0, 0));
  fluid.vorticity = Vector3d(0, 0, 2e4);
  const Vector3d w(0, 0, 1e5);
  // T = 8 pi mu R^3 (w/2 - Omega) = 8 pi 1e-3 1.25e-16 (5e4 - 2e4) z_hat
  //   = 3e4 pi 1e-18 z_hat = 9.42477796e-14 N m.
  const Vector3d t = dem::magnus_torque(fluid, w, kRadius);
  EXPECT_NEAR(t.z(), 9.42477796e-14, 1e-8 * 9.42477796e-14);
  EXPECT_EQ(t.x(), 0.0);
  EXPECT_EQ(t.y(), 0.0);
  // F = -(3/4)(rho_f/rho_p) m (w/2 - Omega) x (v - u) = -pi R^3 rho_f (w/2 - Omega) x (v - u);
  // with (w/2 - Omega) = 3e4 z_hat and v - u = 0.5 x_hat: z_hat x x_hat = y_hat, so
  // F = -pi R^3 rho_f 1.5e4 y_hat.
  const Vector3d f = dem::magnus_lift_force(fluid, Vector3d::Zero(), w, particle_mass(), kParticleDensity);
  const double expected = -kPi * std::pow(kRadius, 3) * kMeltDensity * 1.5e4;
  EXPECT_NEAR(f.y(), expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(f.x(), 0.0, 1e-14 * std::abs(expected));
  EXPECT_NEAR(f.z(), 0.0, 1e-14 * std::abs(expected));
}

TEST(Magnus, ClassicalFormsOpposeRelativeSpinAndLiftLikeABall) {
  // Rotational drag: T = 8 pi mu R^3 (Omega/2 - w); a spinning particle in
  // fluid at rest is slowed: T . w < 0, and T = -8 pi mu R^3 w exactly.
  auto fluid = melt_moving_at(Vector3d::Zero());
  const Vector3d w(0, 0, 1e5);
  const Vector3d t = dem::rotational_drag_torque(fluid, w, kRadius);
  EXPECT_LT(t.dot(w), 0.0);
  EXPECT_NEAR(t.z(), -8 * kPi * kMeltViscosity * std::pow(kRadius, 3) * 1e5, 1e-12 * std::abs(t.z()));
  // Co-rotating with the fluid (w = Omega/2): no torque.
  fluid.vorticity = 2.0 * w;
  EXPECT_EQ(dem::rotational_drag_torque(fluid, w, kRadius), Vector3d::Zero());
  // Rubinow-Keller: moving along +x with spin +z through fluid at rest
  // (the top surface moves backwards, with the relative flow): lift +y,
  // |F| = pi R^3 rho_f |w| |u|.
  fluid.vorticity = Vector3d::Zero();
  const Vector3d u(0.5, 0, 0);
  const Vector3d f = dem::rubinow_keller_lift_force(fluid, u, w, kRadius);
  const double expected = kPi * std::pow(kRadius, 3) * kMeltDensity * 1e5 * 0.5;
  EXPECT_NEAR(f.y(), expected, 1e-12 * expected);
  EXPECT_NEAR(f.x(), 0.0, 1e-14 * expected);
  EXPECT_NEAR(f.z(), 0.0, 1e-14 * expected);
}

}  // namespace
}  // namespace sonodem
