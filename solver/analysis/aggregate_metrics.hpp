// What is measured on a cluster (docs/physics.md section 6): the dispersion
// D_agg of paper eq. 12 and the sub-clusters (connected components of the
// contact graph).
#pragma once

#include <Eigen/Core>

#include <span>
#include <utility>
#include <vector>

namespace sonodem::analysis {

// D_agg = (1 / (R_p N)) sum_i |x_i - (1/N) sum_j x_j|   (paper eq. 12):
// the mean distance of the particles from their centroid, in particle
// radii. Two touching particles (distance 2 R_p) give 1; a regular
// tetrahedron of edge 2 R_p gives sqrt(3/2). Invariant under translation
// and rotation. Throws std::invalid_argument on no positions or a radius
// that is not finite and positive.
double aggregate_dispersion(std::span<const Eigen::Vector3d> positions, double particle_radius_m);

struct Subclusters {
  int count = 0;            // number of connected components
  std::vector<int> labels;  // per particle, 0..count-1, numbered in order of each component's smallest member index
  std::vector<int> sizes;   // component sizes, sorted descending
  int largest = 0;          // sizes[0] (0 when there are no particles)
};

// Connected components of the graph on particle_count particles whose edges
// are bonded_pairs (union-find with path compression and union by size).
// Isolated particles are sub-clusters of size 1; repeated pairs and self
// pairs are harmless. Throws std::invalid_argument on a negative count or a
// pair index outside [0, particle_count).
Subclusters find_subclusters(int particle_count, std::span<const std::pair<int, int>> bonded_pairs);

}  // namespace sonodem::analysis
