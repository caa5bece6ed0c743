// Physics tests of the cluster builders (dem/cluster_builder.hpp,
// docs/physics.md sections 1 and 4): the FCC cluster, the random dense
// cluster and the paper's grid of cluster centres.
//
// References are computed here independently of the code under test: FCC
// shells and bonds from integer lattice coordinates, the JKR equilibrium
// spacing from the docs/physics.md formulas (tests/support/
// paper_particle_constants.hpp), contacts and connectedness by brute force.
// Each tolerance is stated next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dem/cluster_builder.hpp"
#include "support/paper_particle_constants.hpp"
#include "support/point_pairs.hpp"

namespace sonodem {
namespace {

using Eigen::Vector3d;
using test_support::contact_distance;
using test_support::kRadius;
using test_support::pairs_within;
using test_support::Points;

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

// A stop request is honoured while a cluster grows (building thousands of
// particles takes seconds): the builder asks every 32 particles and throws
// RunStopped; a predicate that never says stop changes nothing.
TEST(RandomDenseCluster, AStopRequestEndsTheGrowthAndANeverStopChangesNothing) {
  const double d = 2 * kRadius;
  int asked = 0;
  EXPECT_THROW(dem::random_dense_cluster(2000, kRadius, d, 7,
                                         [&] { return ++asked > 3; }),
               RunStopped);
  EXPECT_EQ(asked, 4);  // stopped at the fourth check, after 96 particles, not after 2000
  int never_asked = 0;
  const Points with_predicate = dem::random_dense_cluster(55, kRadius, d, 7, [&] {
    ++never_asked;
    return false;
  });
  EXPECT_EQ(never_asked, 2);  // at 0 and 32 particles
  EXPECT_EQ(with_predicate, dem::random_dense_cluster(55, kRadius, d, 7));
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

}  // namespace
}  // namespace sonodem
