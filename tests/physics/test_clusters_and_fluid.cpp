// Physics tests of the cluster geometry, the aggregate metrics, the fluid
// force kernels and the pulse field (docs/physics.md sections 1, 4, 5, 6).
//
// References are computed here independently of the code under test: FCC
// shells and bonds from integer lattice coordinates, the JKR equilibrium
// overlap from the docs/physics.md formulas, D_agg of configurations whose
// centroid distances are known in closed form, the drag law written out
// from the Di Felice formula, and the pulse field's material derivative by
// finite differences along a fluid-particle path. Each tolerance is stated
// next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <queue>
#include <stdexcept>
#include <utility>
#include <vector>

#include "analysis/aggregate_metrics.hpp"
#include "coupling/pulse_field.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/fluid/fluid_forces.hpp"

namespace sonodem {
namespace {

constexpr double kPi = std::numbers::pi;
using Eigen::Vector3d;
using Points = std::vector<Vector3d>;

// ---------------------------------------------------------------------------
// The paper's particles (docs/physics.md section 1) and melt.
constexpr double kRadius = 5e-6;
constexpr double kYoungs = 450e9;
constexpr double kPoisson = 0.185;
constexpr double kGamma = 0.2;
constexpr double kParticleDensity = 2600.0;
constexpr double kMeltDensity = 2375.0;
constexpr double kMeltViscosity = 1.0e-3;

// Zero-load JKR overlap of two equal particles, from docs/physics.md section 4:
// R* = R/2, 1/E* = 2 (1 - nu^2) / E, a0 = (9 pi gamma R*^2 / E*)^(1/3),
// delta0 = a0^2 / (3 R*).
double jkr_zero_load_overlap() {
  const double r_star = kRadius / 2.0;
  const double e_star = kYoungs / (2.0 * (1.0 - kPoisson * kPoisson));
  const double a0 = std::cbrt(9.0 * kPi * kGamma * r_star * r_star / e_star);
  return a0 * a0 / (3.0 * r_star);
}

double contact_distance() { return 2.0 * kRadius - jkr_zero_load_overlap(); }

Vector3d mean_of(const Points& p) {
  Vector3d m = Vector3d::Zero();
  for (const auto& x : p) m += x;
  return m / static_cast<double>(p.size());
}

double radius_of_gyration(const Points& p) {
  const Vector3d c = mean_of(p);
  double s = 0.0;
  for (const auto& x : p) s += (x - c).squaredNorm();
  return std::sqrt(s / static_cast<double>(p.size()));
}

double min_pair_distance(const Points& p) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) m = std::min(m, (p[i] - p[j]).norm());
  }
  return m;
}

// Pairs closer than `limit` (brute force over the returned points).
std::vector<std::pair<int, int>> pairs_within(const Points& p, double limit) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if ((p[i] - p[j]).norm() <= limit) out.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  return out;
}

// Connectedness by breadth-first search (independent of find_subclusters).
bool connected(int n, const std::vector<std::pair<int, int>>& edges) {
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
  for (const auto& [i, j] : edges) {
    adj[static_cast<std::size_t>(i)].push_back(j);
    adj[static_cast<std::size_t>(j)].push_back(i);
  }
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  std::queue<int> q;
  q.push(0);
  seen[0] = true;
  int reached = 1;
  while (!q.empty()) {
    const int k = q.front();
    q.pop();
    for (int m : adj[static_cast<std::size_t>(k)]) {
      if (!seen[static_cast<std::size_t>(m)]) {
        seen[static_cast<std::size_t>(m)] = true;
        ++reached;
        q.push(m);
      }
    }
  }
  return reached == n;
}

// ---------------------------------------------------------------------------
// FCC cluster

TEST(FccCluster, FiftyFiveIsCentreAndFourWholeShells) {
  const double d = contact_distance();
  const Points p = dem::fcc_cluster(55, d);
  ASSERT_EQ(p.size(), 55u);
  // Shell radii of FCC about a lattice point: 0, d, d sqrt2, d sqrt3, 2d.
  // Tolerance 1e-12 relative: the points are exact lattice multiples up to
  // rounding (~1e-16); no other shell lies within 10% of these.
  const std::vector<double> shell = {0.0, d, d * std::sqrt(2.0), d * std::sqrt(3.0), 2.0 * d};
  const std::vector<int> expected = {1, 12, 6, 24, 12};
  std::vector<int> counts(shell.size(), 0);
  for (const auto& x : p) {
    const double r = x.norm();
    int hit = -1;
    for (std::size_t s = 0; s < shell.size(); ++s) {
      if (std::abs(r - shell[s]) <= 1e-12 * d) hit = static_cast<int>(s);
    }
    ASSERT_GE(hit, 0) << "point at r / d = " << r / d << " is on none of the first four shells";
    ++counts[static_cast<std::size_t>(hit)];
  }
  EXPECT_EQ(counts, expected);
}

TEST(FccCluster, NearestNeighbourBondsMatchLatticeCount) {
  const double d = contact_distance();
  const Points p = dem::fcc_cluster(55, d);
  // Brute force over the returned points: pairs at d (1e-9 relative: the
  // next-nearest distance is d sqrt2, far away; rounding is ~1e-16).
  const auto bonds = pairs_within(p, d * (1.0 + 1e-9));
  for (const auto& [i, j] : bonds) {
    EXPECT_NEAR((p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(j)]).norm(), d, 1e-12 * d);
  }
  // Independent count from integer FCC coordinates: the points (i, j, k),
  // i + j + k even, with i^2 + j^2 + k^2 <= 8 (centre and four shells);
  // nearest neighbours differ by a vector of squared length 2.
  std::vector<std::array<int, 3>> lattice;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      for (int k = -2; k <= 2; ++k) {
        if ((i + j + k) % 2 == 0 && i * i + j * j + k * k <= 8) lattice.push_back({i, j, k});
      }
    }
  }
  ASSERT_EQ(lattice.size(), 55u);
  std::size_t lattice_bonds = 0;
  for (std::size_t a = 0; a < lattice.size(); ++a) {
    for (std::size_t b = a + 1; b < lattice.size(); ++b) {
      int q = 0;
      for (int c = 0; c < 3; ++c) q += (lattice[a][c] - lattice[b][c]) * (lattice[a][c] - lattice[b][c]);
      if (q == 2) ++lattice_bonds;
    }
  }
  EXPECT_EQ(bonds.size(), lattice_bonds);
  EXPECT_EQ(lattice_bonds, 216u);  // the value of the count above, kept as a guard
  // Nothing closer than d: equilibrium contacts only (1e-12 relative).
  EXPECT_GE(min_pair_distance(p), d * (1.0 - 1e-12));
}

TEST(FccCluster, CentroidAtOriginAndCountsHonoured) {
  const double d = contact_distance();
  for (int count : {1, 2, 13, 14, 20, 55, 80, 200}) {
    const Points p = dem::fcc_cluster(count, d);
    ASSERT_EQ(p.size(), static_cast<std::size_t>(count));
    // 1e-12 d: the centroid is removed exactly in lattice units, so only
    // the summation rounding (~1e-16 d per point) remains.
    EXPECT_LE(mean_of(p).norm(), 1e-12 * d) << "count " << count;
    EXPECT_GE(min_pair_distance(p) + (count == 1 ? d : 0.0), d * (1.0 - 1e-12)) << "count " << count;
    EXPECT_TRUE(connected(count, pairs_within(p, d * (1.0 + 1e-9)))) << "count " << count;
  }
  // Deterministic: the same call gives identical points.
  EXPECT_EQ(dem::fcc_cluster(20, d), dem::fcc_cluster(20, d));
}

// Bonds of the 19-point core (centre, shells 1 and 2) plus `extra` points
// of the third shell ((2,1,1)-type), maximised over every choice of them by
// brute force in lattice coordinates: the best a partial shell can do.
std::size_t best_bonds_with_third_shell_points(int extra) {
  std::vector<std::array<int, 3>> core, shell3;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      for (int k = -2; k <= 2; ++k) {
        if ((i + j + k) % 2 != 0) continue;
        const int q = i * i + j * j + k * k;
        if (q <= 4) core.push_back({i, j, k});
        if (q == 6) shell3.push_back({i, j, k});
      }
    }
  }
  auto bond = [](const std::array<int, 3>& a, const std::array<int, 3>& b) {
    int q = 0;
    for (int c = 0; c < 3; ++c) q += (a[c] - b[c]) * (a[c] - b[c]);
    return q == 2 ? 1u : 0u;
  };
  std::size_t core_bonds = 0;
  for (std::size_t a = 0; a < core.size(); ++a) {
    for (std::size_t b = a + 1; b < core.size(); ++b) core_bonds += bond(core[a], core[b]);
  }
  std::vector<std::size_t> to_core(shell3.size(), 0);
  for (std::size_t s = 0; s < shell3.size(); ++s) {
    for (const auto& c : core) to_core[s] += bond(shell3[s], c);
  }
  std::size_t best = 0;
  const std::size_t n = shell3.size();
  for (std::size_t a = 0; a < n; ++a) {
    if (extra == 1) { best = std::max(best, to_core[a]); continue; }
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t ab = to_core[a] + to_core[b] + bond(shell3[a], shell3[b]);
      if (extra == 2) { best = std::max(best, ab); continue; }
      for (std::size_t c = b + 1; c < n; ++c) {
        best = std::max(best, ab + to_core[c] + bond(shell3[a], shell3[c]) + bond(shell3[b], shell3[c]));
      }
    }
  }
  return core_bonds + best;
}

TEST(FccCluster, PartialShellIsFilledCompactly) {
  // 20, 21, 22 = the 19-point core plus 1, 2, 3 points of the third shell:
  // the greedy fill reaches the brute-force maximum of bonds.
  for (int extra : {1, 2, 3}) {
    EXPECT_EQ(pairs_within(dem::fcc_cluster(19 + extra, 1.0), 1.0 + 1e-9).size(),
              best_bonds_with_third_shell_points(extra))
        << "count " << 19 + extra;
  }
  const double d = 1.0;
  // 13 = centre + first shell (cuboctahedron): 36 bonds (12 centre-shell,
  // 24 within the shell). The 14th point comes from the second shell
  // (+-2, 0, 0)-type sites, each touching 4 first-shell points: 40 bonds.
  EXPECT_EQ(pairs_within(dem::fcc_cluster(13, d), 1.0 + 1e-9).size(), 36u);
  EXPECT_EQ(pairs_within(dem::fcc_cluster(14, d), 1.0 + 1e-9).size(), 40u);
  // 56: the 55 plus one point of the fifth shell (distance d sqrt5, the
  // (3,1,0)-type sites). The cubic symmetries map the 55 onto itself and
  // act transitively on those 24 sites, so every choice gains the same
  // number of bonds: that of (3,1,0), counted here in lattice units as its
  // neighbours (squared distance 2) among the points of norm <= 8.
  const auto bonds55 = pairs_within(dem::fcc_cluster(55, d), 1.0 + 1e-9).size();
  const auto bonds56 = pairs_within(dem::fcc_cluster(56, d), 1.0 + 1e-9).size();
  int best_gain = 0;
  const int site[3] = {3, 1, 0};
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      for (int k = -2; k <= 2; ++k) {
        if ((i + j + k) % 2 != 0 || i * i + j * j + k * k > 8) continue;
        const int q = (site[0] - i) * (site[0] - i) + (site[1] - j) * (site[1] - j) + (site[2] - k) * (site[2] - k);
        if (q == 2) ++best_gain;
      }
    }
  }
  EXPECT_EQ(bonds56, bonds55 + static_cast<std::size_t>(best_gain));
}

// ---------------------------------------------------------------------------
// Random dense cluster

TEST(RandomDenseCluster, DeterministicPerSeedAndDifferentAcrossSeeds) {
  const double d = contact_distance();
  const Points a = dem::random_dense_cluster(55, kRadius, d, 7);
  const Points b = dem::random_dense_cluster(55, kRadius, d, 7);
  const Points c = dem::random_dense_cluster(55, kRadius, d, 8);
  ASSERT_EQ(a.size(), 55u);
  EXPECT_EQ(a, b);  // bitwise identical
  double max_shift = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) max_shift = std::max(max_shift, (a[i] - c[i]).norm());
  EXPECT_GT(max_shift, 0.1 * d);  // another seed: another cluster, not a rounding change
  // ... and another shape, not the same one turned: the sorted distances
  // from the centroid (rotation invariant) differ by more than 1e-3 d
  // somewhere (a growth whose only randomness is its orientation fails).
  auto profile = [](const Points& p) {
    std::vector<double> r;
    for (const auto& x : p) r.push_back(x.norm());
    std::sort(r.begin(), r.end());
    return r;
  };
  const auto ra = profile(a);
  const auto rc = profile(c);
  double max_profile_gap = 0.0;
  for (std::size_t i = 0; i < ra.size(); ++i) max_profile_gap = std::max(max_profile_gap, std::abs(ra[i] - rc[i]));
  EXPECT_GT(max_profile_gap, 1e-3 * d);
}

TEST(RandomDenseCluster, NoOverlapConnectedAndDense) {
  const double d = contact_distance();
  const double rg_fcc = radius_of_gyration(dem::fcc_cluster(55, d));
  for (std::uint64_t seed : {1u, 2u, 3u, 42u, 12345u}) {
    const Points p = dem::random_dense_cluster(55, kRadius, d, seed);
    ASSERT_EQ(p.size(), 55u);
    // Placement is exact to rounding; 1e-12 relative is the brief's bound.
    EXPECT_GE(min_pair_distance(p), d * (1.0 - 1e-12)) << "seed " << seed;
    const auto contacts = pairs_within(p, d * (1.0 + 1e-9));
    std::vector<int> degree(p.size(), 0);
    for (const auto& [i, j] : contacts) {
      ++degree[static_cast<std::size_t>(i)];
      ++degree[static_cast<std::size_t>(j)];
    }
    EXPECT_GE(*std::min_element(degree.begin(), degree.end()), 1) << "seed " << seed;
    EXPECT_TRUE(connected(55, contacts)) << "seed " << seed;
    // Every particle after the third sits in a three-contact pocket and the
    // first three touch one another: at least 3 (N - 3) + 3 contacts.
    EXPECT_GE(contacts.size(), 3u * (55u - 3u) + 3u) << "seed " << seed;
    EXPECT_LE(mean_of(p).norm(), 1e-12 * d);
    // Dense: radius of gyration within [0.95, 1.07] of the FCC one. Seen:
    // 1.035-1.043 for seeds 1-10 (random close packing is ~13% less dense
    // than FCC, i.e. ~4% larger in radius); drawing pockets with no
    // preference for the centroid gives 1.09-1.13, which this refuses.
    const double ratio = radius_of_gyration(p) / rg_fcc;
    EXPECT_GT(ratio, 0.95) << "seed " << seed;
    EXPECT_LT(ratio, 1.07) << "seed " << seed;
  }
}

TEST(RandomDenseCluster, RefusesBadArguments) {
  EXPECT_THROW(dem::random_dense_cluster(0, kRadius, 2 * kRadius, 1), std::invalid_argument);
  EXPECT_THROW(dem::random_dense_cluster(5, kRadius, 3 * kRadius, 1), std::invalid_argument);
  EXPECT_THROW(dem::random_dense_cluster(5, kRadius, -1.0, 1), std::invalid_argument);
  EXPECT_THROW(dem::fcc_cluster(0, 1.0), std::invalid_argument);
  EXPECT_THROW(dem::fcc_cluster(5, std::nan("")), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Grid of the paper (docs/physics.md section 1)

TEST(ClusterGrid, PaperNumberingPutsClusterTwentyThreeAtTwoCmMinusFiveCm) {
  const Points c = dem::grid_centres(6, 9, 0.0, -0.03, 0.005, 0.01);
  ASSERT_EQ(c.size(), 54u);
  // 1e-15 m: a few roundings of centimetre-sized sums.
  auto expect_at = [&](int number, double x, double y) {
    const Vector3d& p = c[static_cast<std::size_t>(number - 1)];
    EXPECT_NEAR(p.x(), x, 1e-15) << "cluster " << number;
    EXPECT_NEAR(p.y(), y, 1e-15) << "cluster " << number;
    EXPECT_EQ(p.z(), 0.0) << "cluster " << number;
  };
  expect_at(1, 0.0, -0.03);
  expect_at(9, 0.04, -0.03);
  expect_at(10, 0.0, -0.04);
  expect_at(23, 0.02, -0.05);
  expect_at(54, 0.04, -0.08);
}

// ---------------------------------------------------------------------------
// D_agg (paper eq. 12)

TEST(AggregateDispersion, KnownConfigurations) {
  const double R = kRadius;
  // Two particles 2R apart: each is R from the centroid, so
  // D_agg = (R + R) / (R 2) = 1. (1e-14: two roundings.)
  const Points pair = {Vector3d(0, 0, 0), Vector3d(2 * R, 0, 0)};
  EXPECT_NEAR(analysis::aggregate_dispersion(pair, R), 1.0, 1e-14);
  // Regular tetrahedron of edge 2R: vertex-centroid distance 2R sqrt(3/8),
  // so D_agg = sqrt(3/2).
  const double s = 2 * R / std::sqrt(8.0);  // (+-s, +-s, +-s) with an even number of minus signs: edge 2R
  const Points tetra = {Vector3d(s, s, s), Vector3d(s, -s, -s), Vector3d(-s, s, -s), Vector3d(-s, -s, s)};
  EXPECT_NEAR(analysis::aggregate_dispersion(tetra, R), std::sqrt(1.5), 1e-14);
  // One particle: 0.
  EXPECT_EQ(analysis::aggregate_dispersion(Points{Vector3d(1, 2, 3)}, R), 0.0);
  // The 55-particle FCC cluster: (12 d + 6 d sqrt2 + 24 d sqrt3 + 12 * 2d) / (55 R).
  const double d = 2 * R;
  const double expected = (12 * d + 6 * d * std::sqrt(2.0) + 24 * d * std::sqrt(3.0) + 24 * d) / (55 * R);
  EXPECT_NEAR(analysis::aggregate_dispersion(dem::fcc_cluster(55, d), R), expected, 1e-12 * expected);
  EXPECT_THROW(analysis::aggregate_dispersion(Points{}, R), std::invalid_argument);
  EXPECT_THROW(analysis::aggregate_dispersion(pair, 0.0), std::invalid_argument);
}

TEST(AggregateDispersion, InvariantUnderTranslationAndRotation) {
  const double R = kRadius;
  const Points p = dem::random_dense_cluster(55, R, 2 * R, 3);
  const double base = analysis::aggregate_dispersion(p, R);
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.7, Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Vector3d shift(0.02, -0.05, 0.003);  // cluster 23's centre, plus some z
  Points moved;
  for (const auto& x : p) moved.emplace_back(rotation * x + shift);
  // 1e-9 relative: positions of 1e-5 m shifted by 5e-2 m lose ~1e-11
  // relative each in rounding.
  EXPECT_NEAR(analysis::aggregate_dispersion(moved, R), base, 1e-9 * base);
}

// ---------------------------------------------------------------------------
// Sub-clusters

TEST(Subclusters, ChainIsOneComponent) {
  const std::vector<std::pair<int, int>> chain = {{0, 1}, {1, 2}, {2, 3}, {3, 4}};
  const auto s = analysis::find_subclusters(5, chain);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(s.labels, (std::vector<int>{0, 0, 0, 0, 0}));
  EXPECT_EQ(s.sizes, (std::vector<int>{5}));
  EXPECT_EQ(s.largest, 5);
}

TEST(Subclusters, ComponentsIsolatedParticlesAndLabelOrder) {
  // {0, 2, 4}, {1}, {3}, {5, 6}; pairs given out of order, with a repeat
  // and a self pair.
  const std::vector<std::pair<int, int>> pairs = {{6, 5}, {4, 2}, {2, 0}, {0, 2}, {3, 3}};
  const auto s = analysis::find_subclusters(7, pairs);
  EXPECT_EQ(s.count, 4);
  // Labels in order of each component's smallest member: 0 -> 0, 1 -> 1,
  // 3 -> 2, 5 -> 3.
  EXPECT_EQ(s.labels, (std::vector<int>{0, 1, 0, 2, 0, 3, 3}));
  EXPECT_EQ(s.sizes, (std::vector<int>{3, 2, 1, 1}));
  EXPECT_EQ(s.largest, 3);
}

TEST(Subclusters, NoBondsAndBadIndices) {
  const auto s = analysis::find_subclusters(3, {});
  EXPECT_EQ(s.count, 3);
  EXPECT_EQ(s.labels, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(s.sizes, (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(s.largest, 1);
  const auto empty = analysis::find_subclusters(0, {});
  EXPECT_EQ(empty.count, 0);
  EXPECT_EQ(empty.largest, 0);
  const std::vector<std::pair<int, int>> bad = {{0, 3}};
  EXPECT_THROW(analysis::find_subclusters(3, bad), std::invalid_argument);
}

TEST(Subclusters, FccClusterContactGraphIsOneComponent) {
  const double d = contact_distance();
  const Points p = dem::fcc_cluster(55, d);
  const auto bonds = pairs_within(p, d * (1.0 + 1e-9));
  const auto s = analysis::find_subclusters(55, bonds);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(s.largest, 55);
}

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
