// Hard cases of the DEM (docs/physics.md section 4), issue 6: stiff contacts
// at high speed, strong adhesion, many simultaneous contacts, and clusters
// where the acoustic grid is special (the axis, the walls). Each test
// asserts something that can fail: Hertz's maximum overlap, no energy
// gained, momentum to rounding, one piece, finite traces, or a refusal
// naming the field.
//
// References are written out here (Johnson's Hertz maximum overlap), not
// taken from the solver. Every tolerance is stated next to its check with
// its reason.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "analysis/hertz_impact.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/contact/contact_laws.hpp"
#include "dem/contact/pair_properties.hpp"
#include "dem/dem_system.hpp"
#include "plan/validation.hpp"
#include "scene/scene.hpp"
#include "support/dem_paper_material.hpp"
#include "support/dem_system_checks.hpp"
#include "support/describe_violations.hpp"
#include "support/scene_run.hpp"
#include "support/wall_clock.hpp"

namespace sonodem {
namespace {

namespace d = dem;
using test_support::all_finite;
using test_support::Clock;
using test_support::describe;
using test_support::kR;
using test_support::material;
using test_support::momentum;
using test_support::momentum_scale;
using test_support::no_body_force;
using test_support::rayleigh_time;
using test_support::run_scene;
using test_support::seconds_since;
using test_support::sphere_mass;

// E* of two equal paper particles: 1/E* = 2 (1 - nu^2) / E.
double e_star() { return 450e9 / (2 * (1 - 0.185 * 0.185)); }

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

}  // namespace
}  // namespace sonodem
