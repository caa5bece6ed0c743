// A set of points (particle centres, a cluster's shape) and its pairs
// closer than a distance, by brute force over every pair: the reference the
// cluster tests count bonds and contacts with.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <utility>
#include <vector>

namespace sonodem::test_support {

using Points = std::vector<Eigen::Vector3d>;

// Pairs closer than `limit` (brute force over the returned points).
inline std::vector<std::pair<int, int>> pairs_within(const Points& p, double limit) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if ((p[i] - p[j]).norm() <= limit) out.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  return out;
}

}  // namespace sonodem::test_support
