// FluidCoupling::add_all (the batched fluid forces, coupling/
// fluid_coupling_batch_inl.hpp) against add() per particle, bit for bit:
// random particles inside the pulse's core, beyond it and exactly at a
// centre, in several clusters with their own signals and acoustic flow,
// every force on and subsets of them, and a particle count that leaves a
// short last group.
#include <gtest/gtest.h>

#include <random>

#include "coupling/fluid_coupling.hpp"

namespace sonodem::dem {
namespace {

struct Setup {
  Scene scene;
  std::vector<Eigen::Vector3d> centres;
  std::vector<PulseSignal> signals;
  std::vector<AcousticFlowTrace> flows;
};

Setup make_setup(bool with_flow) {
  Setup s;
  s.scene.pulse.bubble_radius_m = 1e-5;  // core 50 um
  s.scene.particles.density_kg_m3 = 2600;
  s.centres = {{0, 0, 0}, {1e-2, -3e-2, 0}, {-2e-3, 5e-3, 1e-4}};
  for (int c = 0; c < 3; ++c) {
    std::vector<double> t, u, a;
    for (int k = 0; k < 50; ++k) {
      t.push_back(k * 1e-8);
      u.push_back((c + 1) * std::sin(0.7 * k + c));
      a.push_back((c + 1) * 3e7 * std::cos(0.7 * k + c));
    }
    s.signals.push_back(PulseSignal::table(t, u, a));
    if (with_flow) {
      std::vector<double> vx, vy;
      for (int k = 0; k < 50; ++k) {
        vx.push_back(0.1 * std::cos(0.3 * k + c));
        vy.push_back(-0.2 * std::sin(0.4 * k));
      }
      s.flows.emplace_back(t, vx, vy);
    }
  }
  return s;
}

void expect_batch_matches(const std::vector<FluidForce>& list, bool with_flow, double void_fraction = 1.0) {
  Setup s = make_setup(with_flow);
  s.scene.numerics.dem.void_fraction = void_fraction;
  FluidForceSet forces;
  for (FluidForce f : list) forces.add(f);
  const FluidCoupling fluid(s.scene, forces, s.centres, s.signals, s.flows);

  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ParticleArrays p;
  const int n = 37;  // not a multiple of any vector width
  for (int k = 0; k < n; ++k) {
    const int cluster = k % 3;
    // Within the core, beyond it, and (particle 0) exactly at its centre.
    const double reach = k % 2 == 0 ? 3e-5 : 2e-4;
    const Eigen::Vector3d x = k == 0 ? s.centres[0] : s.centres[cluster] + reach * Eigen::Vector3d(u(rng), u(rng), u(rng));
    p.add(x, Eigen::Vector3d(u(rng), u(rng), u(rng)), 1e4 * Eigen::Vector3d(u(rng), u(rng), u(rng)),
          k % 5 == 0 ? 7e-6 : 5e-6, 2600.0, cluster);
  }
  const std::vector<int> local_cluster = {0, 1, 2};

  for (double t : {0.0, 1.23e-7, 4.9e-7, 1e-6}) {
    FluidCoupling::SignalsAt now;
    fluid.signals_at(t, now);
    ParticleArrays batched = p;
    for (std::size_t k = 0; k < batched.size(); ++k) {
      batched.force_n[k] = Eigen::Vector3d::Constant(99.0);  // add_all sets, never adds
      batched.torque_n_m[k] = Eigen::Vector3d::Constant(99.0);
    }
    fluid.add_all(now, local_cluster, batched);
    for (std::size_t k = 0; k < p.size(); ++k) {
      Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
      FluidCoupling::RadiusTerms terms;
      fluid.radius_terms(p.radius_m[k], terms);
      fluid.add(now, terms, p.cluster[k], p.position_m[k], p.velocity_m_s[k], p.angular_velocity_rad_s[k],
                p.mass_kg[k], force, torque);
      EXPECT_EQ(batched.force_n[k], force) << "particle " << k << " t " << t;
      EXPECT_EQ(batched.torque_n_m[k], torque) << "particle " << k << " t " << t;
      if (list.size() > 1) EXPECT_NE(force, Eigen::Vector3d::Zero()) << "particle " << k;  // the test sees forces
    }
  }
}

TEST(FluidCouplingBatch, EveryForceIsBitForBitThePerParticleForces) {
  expect_batch_matches({FluidForce::kDrag, FluidForce::kBuoyancy, FluidForce::kPressureGradient, FluidForce::kSaffman,
                        FluidForce::kMagnus, FluidForce::kAddedMass},
                       false);
}

TEST(FluidCouplingBatch, WithTheAcousticFlowIsBitForBitThePerParticleForces) {
  expect_batch_matches({FluidForce::kDrag, FluidForce::kBuoyancy, FluidForce::kPressureGradient, FluidForce::kSaffman,
                        FluidForce::kMagnus, FluidForce::kAcousticFlow},
                       true);
}

TEST(FluidCouplingBatch, SubsetsAndADenseSuspensionAreBitForBitThePerParticleForces) {
  expect_batch_matches({FluidForce::kDrag}, false);
  expect_batch_matches({FluidForce::kBuoyancy}, false);
  expect_batch_matches({FluidForce::kPressureGradient, FluidForce::kMagnus}, true);
  // eps < 1: drag's porosity is a per-particle pow; add_all falls back to add().
  expect_batch_matches({FluidForce::kDrag, FluidForce::kBuoyancy}, false, 0.8);
}

}  // namespace
}  // namespace sonodem::dem
