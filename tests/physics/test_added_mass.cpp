// The added-mass force (effects.fluid_forces "added_mass", C_A = 1/2;
// dem/fluid/fluid_forces.hpp, docs/physics.md section 4) against the
// classical acceleration of a sphere at rest in a fluid that accelerates
// uniformly at a_f (Maxey-Riley without drag and history):
//
//   (rho_p + C_A rho_f) du/dt = rho_f a_f (pressure gradient) + C_A rho_f a_f (added mass)
//   du/dt = rho_f (1 + C_A) / (rho_p + C_A rho_f) a_f    (both; a bubble, rho_p -> 0: 3 a_f)
//   du/dt = C_A rho_f / (rho_p + C_A rho_f) a_f          (added mass alone)
//
// The expected numbers are written out here from that formula, not taken
// from the solver. The fluid is the pulse model's core (r < 5 R_b), where
// Dv/Dt = dU/dt r_hat: a pulse table U(t) = a t gives a uniform, constant
// fluid acceleration a along r_hat at a particle on the x axis. With a
// constant force velocity Verlet is exact, so the tolerances are rounding
// (1e-9 relative, far below the 3% or more between the cases).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/hertz_impact.hpp"
#include "coupling/fluid_coupling.hpp"
#include "dem/dem_system.hpp"
#include "dem_stage/system_loop.hpp"
#include "plan/effect_plan.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kCa = 0.5;              // C_A of a sphere
constexpr double kFluidAccel = 1e6;      // a_f [m/s2]
constexpr double kEnd = 1e-7;            // [s]: the particle moves 5 nm, well inside the 50 um core
constexpr double kStart = 20e-6;         // |x| of each particle, in the pulse core (5 R_b = 50 um)

// Two particles at +-kStart on the x axis (their centroid is the pulse
// centre, so each sees a_f pointing away from it), at rest, in a pulse
// whose core speed grows as U = a_f t; only the given forces act.
Scene accelerating_fluid(std::vector<std::string> forces, double particle_density) {
  Scene s;
  s.end_time_s = kEnd;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "hertz";
  s.effects.tangential_contact = "none";
  s.effects.fluid_forces = std::move(forces);
  s.particles.density_kg_m3 = particle_density;
  ExplicitParticle a, b;
  a.position_m = {kStart, 0, 0};
  b.position_m = {-kStart, 0, 0};
  s.particles.explicit_particles = {a, b};
  s.pulse.signal = Pulse::Signal::kTable;
  s.pulse.table_time_s = {0.0, 2 * kEnd};
  s.pulse.table_velocity_m_s = {0.0, kFluidAccel * 2 * kEnd};
  s.pulse.bubble_radius_m = 10e-6;
  s.outputs.snapshot_times_s = {kEnd};
  return s;
}

// The x acceleration of the particle at +kStart, from its velocity at the
// last snapshot (it starts at rest under a constant force).
double measured_acceleration(Scene s) {
  const FieldViolations problems = prepare_scene(s);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? "" : problems[0].field + ": " + problems[0].description);
  test_support::MemorySink sink;
  RunControl control;
  run_simulation(s, sink, control);
  const auto& v = sink.frames("particles/velocity");
  EXPECT_EQ(v.frame_count(), 1u);
  if (v.frame_count() == 0) return NAN;
  const auto last = v.frame(v.frame_count() - 1);
  const double t = v.times.back();
  EXPECT_NEAR(t, kEnd, 1e-3 * kEnd);
  EXPECT_DOUBLE_EQ(last[1], 0.0);                // nothing off the axis
  EXPECT_NEAR(last[3], -last[0], 1e-12 * std::abs(last[0]));  // the other one mirrors it
  return last[0] / t;
}

TEST(AddedMass, WithThePressureGradientASphereAcceleratesAtTheClassicalRate) {
  const double rho_f = Scene{}.melt.density_kg_m3, rho_p = Scene{}.particles.density_kg_m3;
  const double expected = rho_f * (1 + kCa) / (rho_p + kCa * rho_f) * kFluidAccel;
  const double a = measured_acceleration(accelerating_fluid({"pressure_gradient", "added_mass"}, rho_p));
  EXPECT_NEAR(a / expected, 1.0, 1e-9) << a;
  // Without added mass the same fluid pushes it at rho_f / rho_p a_f: for
  // the paper's particles (rho_p = 1.09 rho_f, nearly neutrally buoyant,
  // so both are close to a_f) the two differ by 3%, 3e7 times the
  // tolerance.
  const double plain = measured_acceleration(accelerating_fluid({"pressure_gradient"}, rho_p));
  EXPECT_NEAR(plain / (rho_f / rho_p * kFluidAccel), 1.0, 1e-9) << plain;
  EXPECT_GT(std::abs(a / plain - 1), 0.02);
}

TEST(AddedMass, AloneItGivesTheAddedMassShareOfTheFluidAcceleration) {
  const double rho_f = Scene{}.melt.density_kg_m3, rho_p = Scene{}.particles.density_kg_m3;
  const double expected = kCa * rho_f / (rho_p + kCa * rho_f) * kFluidAccel;
  const double a = measured_acceleration(accelerating_fluid({"added_mass"}, rho_p));
  EXPECT_NEAR(a / expected, 1.0, 1e-9) << a;
}

TEST(AddedMass, ALightSphereIsStableAndApproachesThreeTimesTheFluidAcceleration) {
  // rho_p = 100 kg/m3 (the lowest validation accepts): C_A rho_f / rho_p =
  // 11.9, where an explicit added-mass force (du/dt of the previous step)
  // would grow by that factor every step; the effective mass keeps it exact.
  const double rho_f = Scene{}.melt.density_kg_m3, rho_p = 100.0;
  const double expected = rho_f * (1 + kCa) / (rho_p + kCa * rho_f) * kFluidAccel;
  const double a = measured_acceleration(accelerating_fluid({"pressure_gradient", "added_mass"}, rho_p));
  EXPECT_NEAR(a / expected, 1.0, 1e-9) << a;
  EXPECT_GT(a, 2.7 * kFluidAccel);  // 2.77 a_f here, 3 a_f as rho_p -> 0
}

TEST(AddedMass, ABubbleLikeSphereGetsThreeTimesTheFluidAcceleration) {
  // Below validation's particle density, so through the coupling and the
  // stage's system loop directly: rho_p = 1e-4 rho_f, du/dt -> 3 a_f.
  Scene s = accelerating_fluid({"pressure_gradient", "added_mass"}, 1e-4 * Scene{}.melt.density_kg_m3);
  const FieldViolations refused = prepare_scene(s);
  ASSERT_FALSE(refused.empty());
  EXPECT_EQ(refused[0].field, "particles.density_kg_m3");
  dem::ParticleArrays p;
  p.add({kStart, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 5e-6, s.particles.density_kg_m3, 0);
  dem::DemSettings settings;
  settings.time_step_s = 1e-10;
  settings.skin_m = 1e-6;
  dem::DemSystem system(p, dem_material(s), settings, 0.0);
  dem::FluidForceSet forces;
  forces.add(dem::FluidForce::kPressureGradient);
  forces.add(dem::FluidForce::kAddedMass);
  const dem::FluidCoupling fluid(s, forces, {Eigen::Vector3d::Zero()});
  const std::vector<int> local_cluster = {0};
  dem::SystemLoop loop{system, fluid, local_cluster, [&] { return system.step_count() >= 1000; },
                       [] { return false; }};
  dem::run_system_loop<dem::HertzNormal, dem::NoTangential>(loop);
  const double a = system.particles().velocity_m_s[0].x() / system.time_s();
  const double rho_f = s.melt.density_kg_m3, rho_p = s.particles.density_kg_m3;
  EXPECT_NEAR(a / (rho_f * (1 + kCa) / (rho_p + kCa * rho_f) * kFluidAccel), 1.0, 1e-9);
  EXPECT_NEAR(a / (3 * kFluidAccel), 1.0, 1e-3);
}

TEST(AddedMass, OffChangesNoParticleMass) {
  const Scene s = accelerating_fluid({"pressure_gradient"}, 2600.0);
  dem::ParticleArrays p;
  p.add({kStart, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 5e-6, 2600.0, 0);
  const dem::ParticleArrays before = p;
  dem::FluidForceSet forces;
  forces.add(dem::FluidForce::kPressureGradient);
  dem::FluidCoupling(s, forces, {Eigen::Vector3d::Zero()}).apply_effective_mass(p);
  EXPECT_EQ(p.inverse_mass, before.inverse_mass);  // bit for bit
  // On: 1 / (m + C_A rho_f V), and the rotation keeps the particle's own inertia.
  forces.add(dem::FluidForce::kAddedMass);
  dem::FluidCoupling(s, forces, {Eigen::Vector3d::Zero()}).apply_effective_mass(p);
  const double volume = 4.0 / 3.0 * kPi * std::pow(5e-6, 3);
  EXPECT_NEAR(p.inverse_mass[0] * (2600.0 * volume + kCa * s.melt.density_kg_m3 * volume), 1.0, 1e-12);
  EXPECT_EQ(p.inverse_inertia, before.inverse_inertia);
}

TEST(AddedMass, ContactsAccelerateTheParticleWithItsAddedMass) {
  // A head-on Hertz impact in a fluid at rest: the fluid moves with the
  // particles whatever pushes them, so the contact sees the effective
  // masses m + C_A rho_f V, and the largest overlap is Hertz's
  // (15 m* v^2 / (16 E* sqrt R*))^(2/5) with m* = (m + C_A rho_f V) / 2
  // (16% above the bare particles' for rho_p = 1.09 rho_f).
  const double r = 5e-6, v = 2.0;
  auto impact = [&](std::vector<std::string> forces) {
    Scene s;
    s.end_time_s = 3e-8;
    s.effects.bubbles = "off";
    s.effects.dem = "on";
    s.effects.normal_contact = "hertz";
    s.effects.tangential_contact = "none";
    s.effects.fluid_forces = std::move(forces);
    ExplicitParticle a, b;
    a.position_m = {-(r + 0.01e-6), 0, 0};
    a.velocity_m_s = {v / 2, 0, 0};
    b.position_m = {r + 0.01e-6, 0, 0};
    b.velocity_m_s = {-v / 2, 0, 0};
    s.particles.explicit_particles = {a, b};
    s.pulse.signal = Pulse::Signal::kConstant;  // a fluid at rest
    s.pulse.constant_velocity_m_s = 0;
    s.numerics.dem.time_step_fraction = 0.02;
    EXPECT_TRUE(prepare_scene(s).empty());
    test_support::MemorySink sink;
    RunControl control;
    return run_simulation(s, sink, control).summary.at("dem.max_overlap_ratio") * r;
  };
  const Scene d;
  const double volume = 4.0 / 3.0 * kPi * r * r * r;
  const double m = d.particles.density_kg_m3 * volume;
  const double e_star = d.particles.youngs_modulus_pa / (2 * (1 - d.particles.poisson_ratio * d.particles.poisson_ratio));
  const double with = impact({"added_mass"});
  const double without = impact({"buoyancy"});  // a fluid force that leaves the mass alone
  // Within 1%: the step is about 1/300 of the contact time, and gravity's pull
  // over 30 ns (3e-7 m/s) is nothing beside 2 m/s.
  EXPECT_NEAR(with / analysis::hertz_max_overlap_m(r / 2, e_star, (m + kCa * d.melt.density_kg_m3 * volume) / 2, v),
              1.0, 0.01);
  EXPECT_NEAR(without / analysis::hertz_max_overlap_m(r / 2, e_star, m / 2, v), 1.0, 0.01);
}

TEST(AddedMass, IsItsOwnKeywordOffUnlessListedAndRecordedInTheEffects) {
  Scene s = accelerating_fluid({"pressure_gradient", "added_mass"}, 2600.0);
  ASSERT_TRUE(prepare_scene(s).empty());
  EffectPlan plan = plan_effects(s);
  EXPECT_TRUE(plan.fluid_forces.has(dem::FluidForce::kAddedMass));
  EXPECT_NE(std::find(plan.effects.begin(), plan.effects.end(), "fluid_force=added_mass"), plan.effects.end());
  s.effects.fluid_forces = {"pressure_gradient"};
  plan = plan_effects(s);
  EXPECT_FALSE(plan.fluid_forces.has(dem::FluidForce::kAddedMass));
  // Like every fluid force it reads a pulse: without one it is refused.
  Scene bare = accelerating_fluid({"added_mass"}, 2600.0);
  bare.pulse.signal = Pulse::Signal::kNone;
  const FieldViolations problems = prepare_scene(bare);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "pulse");
}

}  // namespace
}  // namespace sonodem
