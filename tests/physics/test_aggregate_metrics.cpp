// Physics tests of the aggregate metrics (analysis/aggregate_metrics.hpp):
// the dispersion D_agg (paper eq. 12) and the sub-clusters of a bond graph.
//
// References are computed here independently of the code under test: D_agg
// of configurations whose centroid distances are known in closed form, and
// the contact graph of the FCC cluster by brute force. Each tolerance is
// stated next to its check with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "analysis/aggregate_metrics.hpp"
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

}  // namespace
}  // namespace sonodem
