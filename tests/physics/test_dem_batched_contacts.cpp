// The batched JKR + Thornton-Yin path (dem/contact/bonded_jkr_batch.hpp)
// against the scalar laws it replaces, bit for bit: the same system run
// twice, DemSettings::batched_contacts on and off, must give identical
// positions, velocities, spins and contact state after every step, through
// ringing, peeling, sliding and breakup. And the batch must do the work
// (most evaluations batched), or the speed it exists for is gone.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem/cluster_builder.hpp"
#include "dem/dem_system.hpp"

namespace sonodem::dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Case {
  double jiggle_m_s;    // random initial speeds (seeded)
  double spin_rad_s;    // random initial spins
  double pull_m_s2;     // a radial body acceleration from the centre (a crude pulse)
  double surface_energy_j_m2;
};

DemSystem make_system(const Case& c, bool batched) {
  Material m;
  m.surface_energy_j_m2 = c.surface_energy_j_m2;
  const double r = 5e-6;
  const double mass = m.density_kg_m3 * 4.0 / 3.0 * kPi * r * r * r;
  const PairProperties pair = make_pair_properties(r, r, mass, mass, m, m);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ParticleArrays p;
  for (const auto& x : fcc_cluster(55, 2 * r - pair.jkr_zero_load_overlap_m)) {
    const Eigen::Vector3d v = c.jiggle_m_s * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d w = c.spin_rad_s * Eigen::Vector3d(u(rng), u(rng), u(rng));
    p.add(x, v, w, r, m.density_kg_m3, 0);
  }
  DemSettings s;
  const double g = m.youngs_modulus_pa / (2 * (1 + m.poisson_ratio));
  s.time_step_s = 0.1 * kPi * r * std::sqrt(m.density_kg_m3 / g) / (0.1631 * m.poisson_ratio + 0.8766);
  s.skin_m = 0.2 * r;
  s.batched_contacts = batched;
  return DemSystem(p, m, s, -2 * pair.jkr_break_overlap_m);
}

// Runs both paths side by side and compares their whole state each step;
// returns the bonded pairs at the end.
std::size_t expect_identical(const Case& c, int steps, double min_batched_fraction, double max_batched_fraction) {
  DemSystem batched = make_system(c, true);
  DemSystem scalar = make_system(c, false);
  auto pull = [&](std::size_t, const Eigen::Vector3d& x, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                  Eigen::Vector3d& force, Eigen::Vector3d&) {
    const double n = x.norm();
    if (n > 0) force += (c.pull_m_s2 * 6.8e-13 / n) * x;  // ~ the particle's mass times pull
  };
  batched.initialise<JkrNormal, ThorntonYinTangential>(pull);
  scalar.initialise<JkrNormal, ThorntonYinTangential>(pull);
  for (int k = 0; k < steps; ++k) {
    batched.step<JkrNormal, ThorntonYinTangential>(pull);
    scalar.step<JkrNormal, ThorntonYinTangential>(pull);
    const auto& a = batched.particles();
    const auto& b = scalar.particles();
    for (std::size_t q = 0; q < a.size(); ++q) {
      if (a.position_m[q] != b.position_m[q] || a.velocity_m_s[q] != b.velocity_m_s[q] ||
          a.angular_velocity_rad_s[q] != b.angular_velocity_rad_s[q]) {
        ADD_FAILURE() << "particle " << q << " differs after step " << k << ": x " << a.position_m[q].transpose()
                      << " vs " << b.position_m[q].transpose();
        return 0;
      }
    }
  }
  const auto& pa = batched.neighbours().pairs();
  const auto& pb = scalar.neighbours().pairs();
  EXPECT_EQ(pa.size(), pb.size());
  if (pa.size() != pb.size()) return 0;
  for (std::size_t q = 0; q < pa.size(); ++q) {
    EXPECT_EQ(pa[q].history.bonded, pb[q].history.bonded);
    EXPECT_EQ(pa[q].history.peeling_done, pb[q].history.peeling_done);
    EXPECT_EQ(pa[q].history.tangential_mode, pb[q].history.tangential_mode);
    EXPECT_EQ(pa[q].history.tangential_force_n, pb[q].history.tangential_force_n);
    EXPECT_EQ(pa[q].history.normal_force_n, pb[q].history.normal_force_n);
    EXPECT_EQ(pa[q].history.contact_radius_m, pb[q].history.contact_radius_m);
  }
  const auto& da = batched.diagnostics();
  const auto& db = scalar.diagnostics();
  EXPECT_EQ(da.contact_evaluations, db.contact_evaluations);
  EXPECT_EQ(da.max_overlap_ratio, db.max_overlap_ratio);
  EXPECT_EQ(db.batched_contact_evaluations, 0);
  EXPECT_GT(da.contact_evaluations, 0);
  if (da.contact_evaluations == 0) return 0;
  const double fraction =
      static_cast<double>(da.batched_contact_evaluations) / static_cast<double>(da.contact_evaluations);
  EXPECT_GE(fraction, min_batched_fraction);
  EXPECT_GT(da.batched_contact_evaluations, 0);     // the batch ran
  EXPECT_LE(fraction, max_batched_fraction);        // and, where asked, so did the scalar path
  return scalar.bonded_pairs().size();
}

TEST(DemBatchedContacts, RingingClusterIsBitForBitTheScalarLawsAndMostlyBatched) {
  // Gently rung, the cluster holds and its contacts stay in peeling: all
  // but a few evaluations batched (measured 0.9997 and 0.9998).
  expect_identical({0.01, 0.0, 0.0, 0.2}, 4000, 0.95, 1.0);
  expect_identical({0.05, 0.0, 0.0, 2.0}, 4000, 0.95, 1.0);
}

TEST(DemBatchedContacts, HarderRungClusterWhoseContactsFinishPeelingIsBitForBitTheScalarLaws) {
  // Rung harder, most contacts finish peeling (Mindlin-Deresiewicz with its
  // loading, unloading and reloading branches, the peeled block): still
  // nearly all batched (measured 0.988 and 0.986), a few sliding or
  // forming in the scalar laws.
  expect_identical({0.05, 0.0, 0.0, 0.2}, 4000, 0.9, 0.9999);
  expect_identical({0.2, 0.0, 0.0, 2.0}, 4000, 0.9, 0.9999);
}

TEST(DemBatchedContacts, SpinningClusterThatSlidesAndPeelsIsBitForBitTheScalarLaws) {
  // Fast spins drive tangential loads to the sliding limit and past T_c.
  // Measured: half the evaluations batched, half sliding in the scalar laws.
  expect_identical({0.2, 4e5, 0.0, 0.2}, 3000, 0.1, 0.9);
}

TEST(DemBatchedContacts, ClusterPulledApartIsBitForBitTheScalarLaws) {
  // A strong radial pull breaks bonds: contacts end, pieces fly, the
  // neighbour list is rebuilt, and broken pairs may touch again.
  const std::size_t bonds = expect_identical({0.1, 1e4, 2e7, 0.2}, 6000, 0.1, 0.99);
  EXPECT_LT(bonds, 216u / 2);  // it did come apart (216 bonds at the start)
}

}  // namespace
}  // namespace sonodem::dem
