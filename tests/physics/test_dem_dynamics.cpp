// The DEM as a whole (integrator, neighbour list, contact laws together)
// against analytic results: Hertz impact, the JKR energy balance of an
// adhesive impact (Thornton & Ning 1998), equilibrium of the paper's
// cluster, conservation laws, thread independence, hard cases and the
// gamma 0.2 / 2.0 contrast under a pulse.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/adhesive_impact.hpp"
#include "analysis/hertz_impact.hpp"
#include "analysis/jkr_loop_energy.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/dem_system.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem::dem {
namespace {

constexpr double kPi = std::numbers::pi;

Material paper_material(double gamma) {
  Material m;  // paper: E 450 GPa, nu 0.185, rho 2600, eta 0.3
  m.surface_energy_j_m2 = gamma;
  return m;
}

double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * kPi * r * r * r; }

// The paper's Rayleigh time for R = 5 um, computed here from docs/physics.md.
double rayleigh_time(double r = 5e-6) {
  const double g = 450e9 / (2 * (1 + 0.185));
  return kPi * r * std::sqrt(2600 / g) / (0.1631 * 0.185 + 0.8766);
}

auto no_body_force = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                        double, Eigen::Vector3d&, Eigen::Vector3d&) {};

// Two equal spheres on the x axis approaching at relative speed v.
DemSystem head_on(double v_relative, double gap, const Material& m, double dt, double range_extra) {
  const double r = 5e-6;
  ParticleArrays p;
  p.add({-(r + gap / 2), 0, 0}, {v_relative / 2, 0, 0}, Eigen::Vector3d::Zero(), r, m.density_kg_m3, 0);
  p.add({r + gap / 2, 0, 0}, {-v_relative / 2, 0, 0}, Eigen::Vector3d::Zero(), r, m.density_kg_m3, 0);
  DemSettings s;
  s.time_step_s = dt;
  s.skin_m = 0.5 * r;
  return DemSystem(p, m, s, range_extra);
}

double separation_speed(const DemSystem& sys) {
  const auto& p = sys.particles();
  return (p.velocity_m_s[1] - p.velocity_m_s[0]).x();
}

TEST(DemDynamics, HertzImpactIsElasticWithHertzContactTime) {
  const Material m = paper_material(0.0);
  const double r = 5e-6, v = 2.0;
  // Hertz theory (Johnson, Contact Mechanics, 11.1): t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
  const double e_star = 450e9 / (2 * (1 - 0.185 * 0.185));
  const double m_star = sphere_mass(r, 2600) / 2;
  const double t_contact = analysis::hertz_contact_time_s(r / 2, e_star, m_star, v);
  const double dt = 0.005 * rayleigh_time();
  DemSystem sys = head_on(v, 0.02e-6, m, dt, 0.0);
  double first = -1, last = -1;
  for (int k = 0; k < 400000 && (last < 0 || sys.time_s() < last + 5 * dt); ++k) {
    sys.step<HertzNormal, NoTangential>(no_body_force);
    const double gap = (sys.particles().position_m[1] - sys.particles().position_m[0]).norm() - 2 * r;
    if (gap < 0 && first < 0) first = sys.time_s();
    if (gap >= 0 && first >= 0 && last < 0) last = sys.time_s();
  }
  ASSERT_GT(first, 0);
  ASSERT_GT(last, 0);
  EXPECT_NEAR((last - first) / t_contact, 1.0, 0.01);  // within 1% of Hertz theory
  EXPECT_NEAR(separation_speed(sys) / v, 1.0, 1e-6);   // restitution 1 without damping
}


TEST(DemDynamics, AdhesiveImpactFollowsTheJkrEnergyBalance) {
  const double gamma = 0.2, r = 5e-6;
  const Material m = paper_material(gamma);
  const double e_star = 450e9 / (2 * (1 - 0.185 * 0.185));
  const double m_star = sphere_mass(r, 2600) / 2;
  const double loss = analysis::jkr_loop_energy_j(gamma, r / 2, e_star);
  // Capture velocity: all relative kinetic energy (1/2) m* V^2 goes into the loop.
  const double v_capture = analysis::adhesive_capture_speed_m_s(loss, m_star);
  const PairProperties pair = make_pair_properties(r, r, sphere_mass(r, 2600), sphere_mass(r, 2600), m, m);
  const double dt = 0.002 * rayleigh_time();
  for (double factor : {0.8, 1.25, 2.0, 4.0}) {
    const double v = factor * v_capture;
    DemSystem sys = head_on(v, 1e-9, m, dt, -2 * pair.jkr_break_overlap_m);
    // Long enough to bounce off and clear delta_f, or to settle if captured.
    const double t_end = 40 * analysis::hertz_contact_time_s(r / 2, e_star, m_star, v);
    while (sys.time_s() < t_end) sys.step<JkrNormal, NoTangential>(no_body_force);
    const bool bonded = !sys.bonded_pairs().empty();
    if (factor < 1) {
      EXPECT_TRUE(bonded) << "below the capture velocity the pair sticks";
    } else {
      ASSERT_FALSE(bonded) << "above the capture velocity the pair separates (factor " << factor << ")";
      const double e = separation_speed(sys) / v;
      const double expected = analysis::adhesive_restitution(v, v_capture);
      EXPECT_NEAR(e, expected, 0.02) << "restitution at " << factor << " V_c";
    }
  }
}

TEST(DemDynamics, PaperClusterAtRestStaysAtRest) {
  const double gamma = 0.2, r = 5e-6;
  const Material m = paper_material(gamma);
  const double mass = sphere_mass(r, 2600);
  const PairProperties pair = make_pair_properties(r, r, mass, mass, m, m);
  const auto positions = fcc_cluster(55, 2 * r - pair.jkr_zero_load_overlap_m);
  ParticleArrays p;
  for (const auto& x : positions) p.add(x, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), r, 2600, 0);
  DemSettings s;
  s.time_step_s = 0.1 * rayleigh_time();
  s.skin_m = 0.2 * r;
  DemSystem sys(p, m, s, -2 * pair.jkr_break_overlap_m);
  for (int k = 0; k < 20000; ++k) sys.step<JkrNormal, ThorntonYinTangential>(no_body_force);
  double max_shift = 0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    max_shift = std::max(max_shift, (sys.particles().position_m[k] - positions[k]).norm());
  }
  // Equilibrium: nothing moves by more than a millionth of delta0.
  EXPECT_LT(max_shift, 1e-6 * pair.jkr_zero_load_overlap_m);
  // Every nearest-neighbour contact of the FCC cluster is bonded.
  EXPECT_EQ(sys.bonded_pairs().size(), 216u);  // bonds of 55-particle FCC (centre+4 shells)
}

TEST(DemDynamics, MomentumIsConservedAndUndampedHertzKeepsItsEnergy) {
  const double r = 5e-6;
  const Material m = paper_material(0.0);
  const auto positions = fcc_cluster(55, 2 * r * 0.999);  // slightly compressed: all contacts active
  std::mt19937_64 rng(7);
  ParticleArrays p;
  for (const auto& x : positions) {
    const Eigen::Vector3d v(static_cast<double>(rng() % 2001) / 1000.0 - 1.0,
                            static_cast<double>(rng() % 2001) / 1000.0 - 1.0,
                            static_cast<double>(rng() % 2001) / 1000.0 - 1.0);
    p.add(x, 0.05 * v, Eigen::Vector3d::Zero(), r, 2600, 0);
  }
  DemSettings s;
  s.time_step_s = 0.05 * rayleigh_time();
  s.skin_m = 0.2 * r;
  DemSystem sys(p, m, s, 0.0);
  auto momentum = [&] {
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < sys.particles().size(); ++k) total += sys.particles().mass_kg[k] * sys.particles().velocity_m_s[k];
    return total;
  };
  // Hertz elastic energy (8/15) E* sqrt(R*) delta^(5/2) per contact (Johnson 4.4).
  auto energy = [&] {
    double e = sys.kinetic_energy_j();
    const auto& q = sys.particles();
    for (const auto& pair : sys.neighbours().pairs()) {
      const double delta = q.radius_m[pair.i] + q.radius_m[pair.j] - (q.position_m[pair.i] - q.position_m[pair.j]).norm();
      if (delta > 0) {
        e += 8.0 / 15.0 * pair.properties.effective_modulus_pa * std::sqrt(pair.properties.effective_radius_m) *
             std::pow(delta, 2.5);
      }
    }
    return e;
  };
  sys.step<HertzNormal, NoTangential>(no_body_force);
  const Eigen::Vector3d p0 = momentum();
  const double e0 = energy();
  double momentum_scale = 0;
  for (std::size_t k = 0; k < sys.particles().size(); ++k) momentum_scale += sys.particles().mass_kg[k] * sys.particles().velocity_m_s[k].norm();
  double worst_energy = 0;
  for (int k = 0; k < 100000; ++k) {
    sys.step<HertzNormal, NoTangential>(no_body_force);
    if (k % 1000 == 0) worst_energy = std::max(worst_energy, std::abs(energy() / e0 - 1));
  }
  EXPECT_LT((momentum() - p0).norm(), 1e-12 * momentum_scale);
  // Velocity Verlet is symplectic: the energy error stays bounded, here
  // below 1e-3 of the total over 1e5 steps at 0.05 T_R.
  EXPECT_LT(worst_energy, 1e-3);
}

Scene pulse_scene(double gamma, double pulse_m_s, double end_time_s) {
  Scene s;
  s.end_time_s = end_time_s;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.particles.surface_energy_j_m2 = gamma;
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = pulse_m_s;
  s.pulse.bubble_radius_m = 10e-6;
  return s;
}


TEST(DemDynamics, ResultsDoNotDependOnTheThreadCount) {
  Scene s = pulse_scene(0.2, 50.0, 4e-7);
  s.clusters.grid.rows = 2;
  s.clusters.grid.columns = 2;
  ASSERT_TRUE(prepare_scene(s).empty());
  test_support::MemorySink one, two;
  RunControl c1, c2;
  c1.threads = 1;
  c2.threads = 2;
  run_simulation(s, one, c1);
  run_simulation(s, two, c2);
  for (const char* name : {"cluster_0001/d_agg", "cluster_0004/d_agg", "cluster_0003/subclusters"}) {
    EXPECT_EQ(one.values(name), two.values(name)) << name;
    EXPECT_FALSE(one.values(name).empty());
  }
}

TEST(DemDynamics, HundredMetresPerSecondImpactWithStrongAdhesionStaysFinite) {
  Scene s;
  s.end_time_s = 2e-8;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.particles.surface_energy_j_m2 = 2.0;
  ExplicitParticle a, b;
  a.position_m = {-5.02e-6, 0, 0};
  a.velocity_m_s = {100, 0, 0};
  b.position_m = {5.02e-6, 0.5e-6, 0};
  b.velocity_m_s = {-100, 0, 0};
  s.particles.explicit_particles = {a, b};
  ASSERT_TRUE(prepare_scene(s).empty());
  test_support::MemorySink sink;
  RunControl control;
  const RunReport report = run_simulation(s, sink, control);
  EXPECT_EQ(sink.non_finite_values(), 0u);
  // Bounded overlap: Johnson's Hertz estimate of the maximum overlap at
  // 200 m/s relative, delta_max = (15 m* v^2 / (16 E* sqrt R*))^(2/5)
  // (about 7% of R here; adhesion adds little at this speed, the slight
  // offset of the centres takes a little off), within 10%.
  const double e_star = 450e9 / (2 * (1 - 0.185 * 0.185));
  const double m_star = sphere_mass(5e-6, 2600) / 2;
  const double delta_max = analysis::hertz_max_overlap_m(2.5e-6, e_star, m_star, 200.0);
  EXPECT_NEAR(report.summary.at("dem.max_overlap_ratio") / (delta_max / 5e-6), 1.0, 0.1);
}

TEST(DemDynamics, TimeStepOverTheLimitIsRefusedWithTheLargestAllowed) {
  Scene s = pulse_scene(0.2, 10, 1e-6);
  s.numerics.dem.time_step_fraction = 0.45;
  const auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "numerics.dem.time_step_fraction");
  EXPECT_EQ(problems[0].valid_range, "(0, 0.4]");
  EXPECT_NE(problems[0].description.find("at most"), std::string::npos);
}

TEST(DemDynamics, WeakAdhesionBreaksUnderAPulseThatStrongAdhesionSurvives) {
  // The same 55-particle cluster and pulse; only gamma differs.
  const double pulse = 20.0, end = 2e-6;
  int pieces[2] = {0, 0};
  const double gammas[2] = {0.2, 2.0};
  for (int k = 0; k < 2; ++k) {
    Scene s = pulse_scene(gammas[k], pulse, end);
    ASSERT_TRUE(prepare_scene(s).empty());
    test_support::MemorySink sink;
    RunControl control;
    run_simulation(s, sink, control);
    pieces[k] = static_cast<int>(sink.values("cluster_0001/subclusters").back());
  }
  EXPECT_GT(pieces[0], 1) << "gamma 0.2 breaks";
  EXPECT_EQ(pieces[1], 1) << "gamma 2.0 holds";
}

}  // namespace
}  // namespace sonodem::dem
