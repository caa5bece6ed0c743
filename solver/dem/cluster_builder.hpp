// Cluster geometry for the DEM scenes (docs/physics.md section 1: clusters of 55
// densely packed particles in a 6 x 9 grid).
//
// fcc_cluster and random_dense_cluster return particle centres in a local
// frame, re-centred on their centroid; the caller adds the cluster centre.
// Pass neighbour_distance = 2 R - delta0 (delta0 the zero-load JKR overlap
// of the pair, PairProperties::jkr_zero_load_overlap_m) so that nearest
// neighbours touch in equilibrium at rest; with no adhesion, 2 R.
//
// All three functions throw std::invalid_argument on a count below 1 or a
// distance/spacing that is not finite and positive (the grid spacings may
// be zero or negative: they are only offsets).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "core/run_stopped.hpp"

namespace sonodem::dem {

// The `count` points of a face-centred cubic lattice nearest to a lattice
// point placed at the centre, nearest-neighbour spacing neighbour_distance_m.
// Lattice points are taken shell by shell (distances d, d sqrt2, d sqrt3,
// 2d, d sqrt5, ...), whole shells first, in lexicographic order of their
// integer lattice coordinates inside a shell; 55 = 1 + 12 + 6 + 24 + 12 is
// the centre and the first four shells exactly. When `count` ends inside a
// shell, the points of that last shell are added greedily, each time the
// one with the most nearest-neighbour contacts with the points already
// chosen; ties go to the point nearest the current centroid, then to
// lexicographic order (exact integer arithmetic, so deterministic).
// The result is shifted so that its centroid is the origin.
std::vector<Eigen::Vector3d> fcc_cluster(int count, double neighbour_distance_m);

// A seeded random dense packing of `count` particles of radius radius_m,
// grown from one particle at the origin. Each new particle is placed at a
// "pocket" touching three existing particles at exactly
// neighbour_distance_m (the two points at that distance from all three of
// a triple), never closer than neighbour_distance_m (to 1e-13 relative) to
// any particle. Among the free pockets, those whose distance to the
// current centroid is within 0.25 neighbour_distance of the nearest one
// are eligible and one of them is drawn uniformly at random; the second
// particle (one contact) and the third (two contacts) are placed at random
// orientations. If no free three-contact pocket exists, the particle is
// placed touching the particle farthest from the centroid, straight
// outwards (always free). Connected by construction; the result is
// re-centred on its centroid.
//
// Randomness: std::mt19937_64 seeded with `seed`, its 64-bit outputs turned
// into doubles in [0, 1) by the top 53 bits (not std::uniform_real_
// distribution, whose output is implementation-defined), so a seed gives
// the same cluster with any standard library.
//
// radius_m is the particle radius; it must be positive and is used only to
// check that neighbour_distance_m lies in (0, 2 radius_m] (a contact
// distance beyond touching would not be a packing).
//
// The growth is quadratic in count (seconds at several thousand
// particles), so it asks stop_requested every few dozen particles and
// throws RunStopped when it says yes: a cancel is honoured while a cluster
// is being built.
std::vector<Eigen::Vector3d> random_dense_cluster(int count, double radius_m,
                                                  double neighbour_distance_m, std::uint64_t seed,
                                                  const StopRequested& stop_requested = {});

// Cluster centres of a rows x columns grid in the (x, y) plane, z = 0,
// numbered row-major from cluster 1 (element k - 1 is cluster k): column c
// at x = first_x + c column_spacing, row r at y = first_y - r row_spacing
// (y negative downwards, as in the paper). The paper's grid (docs/physics.md
// section 1): grid_centres(6, 9, 0.0, -0.03, 0.005, 0.01), so cluster 23
// is at (0.02, -0.05).
std::vector<Eigen::Vector3d> grid_centres(int rows, int columns, double first_x_m, double first_y_m,
                                          double column_spacing_m, double row_spacing_m);

}  // namespace sonodem::dem
