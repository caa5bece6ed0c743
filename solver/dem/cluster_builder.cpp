#include "dem/cluster_builder.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace sonodem::dem {
namespace {

void require_count(int count, const char* what) {
  if (count < 1) {
    throw std::invalid_argument(std::string(what) + ": count must be at least 1, got " +
                                std::to_string(count));
  }
}

void require_positive(double value, const char* what, const char* name) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    throw std::invalid_argument(std::string(what) + ": " + name + " must be finite and positive");
  }
}

// ---------------------------------------------------------------------------
// FCC lattice in integer coordinates: the points (i, j, k) with i + j + k
// even, at (d / sqrt2) (i, j, k); |p|^2 = 2 n (in those units) is the n-th
// shell, at distance d sqrt(n). Nearest neighbours differ by |dp|^2 = 2.
using Lattice = std::array<std::int64_t, 3>;

std::int64_t norm2(const Lattice& p) { return p[0] * p[0] + p[1] * p[1] + p[2] * p[2]; }

std::int64_t distance2(const Lattice& a, const Lattice& b) {
  const std::int64_t dx = a[0] - b[0];
  const std::int64_t dy = a[1] - b[1];
  const std::int64_t dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// All lattice points in the cube [-half, half]^3, sorted by (|p|^2, i, j, k).
std::vector<Lattice> sorted_lattice_points(std::int64_t half) {
  std::vector<Lattice> points;
  for (std::int64_t i = -half; i <= half; ++i) {
    for (std::int64_t j = -half; j <= half; ++j) {
      for (std::int64_t k = -half; k <= half; ++k) {
        if (((i + j + k) % 2 + 2) % 2 == 0) points.push_back({i, j, k});
      }
    }
  }
  std::sort(points.begin(), points.end(), [](const Lattice& a, const Lattice& b) {
    const std::int64_t na = norm2(a);
    const std::int64_t nb = norm2(b);
    if (na != nb) return na < nb;
    return a < b;
  });
  return points;
}

// ---------------------------------------------------------------------------
// Random numbers with a portable mapping to [0, 1).
class PortableUniform {
 public:
  explicit PortableUniform(std::uint64_t seed) : engine_(seed) {}
  // The top 53 bits of one 64-bit output, scaled by 2^-53: exactly
  // representable, in [0, 1), the same with every standard library.
  double next() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // An index in [0, size).
  std::size_t index(std::size_t size) {
    const auto k = static_cast<std::size_t>(next() * static_cast<double>(size));
    return std::min(k, size - 1);
  }
  Eigen::Vector3d unit_vector() {
    const double z = 2.0 * next() - 1.0;
    const double phi = 2.0 * std::numbers::pi * next();
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
  }

 private:
  std::mt19937_64 engine_;
};

// Any unit vector perpendicular to the unit vector n.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& n) {
  const Eigen::Vector3d trial =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(trial).normalized();
}

void recentre(std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  for (auto& p : points) p -= mean;
}

// The growth state of random_dense_cluster.
class DenseGrowth {
 public:
  DenseGrowth(double contact_distance, std::uint64_t seed)
      : d_(contact_distance),
        free_distance_(contact_distance * (1.0 - 1e-13)),
        duplicate_distance_(contact_distance * 1e-9),
        random_(seed) {}

  void grow(int count, const StopRequested& stop_requested) {
    particles_.reserve(static_cast<std::size_t>(count));
    while (static_cast<int>(particles_.size()) < count) {
      // Every 32 particles: well under a millisecond apart at any size
      // the validation admits.
      if (stop_requested && particles_.size() % 32 == 0 && stop_requested()) throw RunStopped();
      add(next_site());
    }
  }

  std::vector<Eigen::Vector3d> take() { return std::move(particles_); }

 private:
  Eigen::Vector3d centroid() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : particles_) c += p;
    return c / static_cast<double>(particles_.size());
  }

  bool is_free(const Eigen::Vector3d& x) const {
    for (const auto& p : particles_) {
      if ((x - p).norm() < free_distance_) return false;
    }
    return true;
  }

  Eigen::Vector3d next_site() {
    const std::size_t n = particles_.size();
    if (n == 0) return Eigen::Vector3d::Zero();
    if (n == 1) return particles_[0] + d_ * random_.unit_vector();
    if (n == 2) {
      // On the circle of points at d from both, at a random angle.
      const Eigen::Vector3d axis = particles_[1] - particles_[0];
      const double half = 0.5 * axis.norm();
      const Eigen::Vector3d n_axis = axis / (2.0 * half);
      const Eigen::Vector3d e1 = perpendicular(n_axis);
      const Eigen::Vector3d e2 = n_axis.cross(e1);
      const double rho = std::sqrt(std::max(0.0, d_ * d_ - half * half));
      const double phi = 2.0 * std::numbers::pi * random_.next();
      return particles_[0] + half * n_axis + rho * (std::cos(phi) * e1 + std::sin(phi) * e2);
    }
    const Eigen::Vector3d c = centroid();
    if (!pockets_.empty()) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& s : pockets_) nearest = std::min(nearest, (s - c).norm());
      const double window = nearest + 0.25 * d_;
      std::vector<std::size_t> eligible;
      for (std::size_t k = 0; k < pockets_.size(); ++k) {
        if ((pockets_[k] - c).norm() <= window) eligible.push_back(k);
      }
      return pockets_[eligible[random_.index(eligible.size())]];
    }
    // No three-contact pocket: touch the particle farthest from the
    // centroid, straight outwards. Every other particle q has
    // |q - c| <= |p - c|, so |s - q| >= |s - c| - |q - c| >= d: free.
    std::size_t far = 0;
    for (std::size_t k = 1; k < n; ++k) {
      if ((particles_[k] - c).norm() > (particles_[far] - c).norm()) far = k;
    }
    Eigen::Vector3d out = particles_[far] - c;
    out = out.norm() > 0.0 ? Eigen::Vector3d(out.normalized()) : random_.unit_vector();
    return particles_[far] + d_ * out;
  }

  void add(const Eigen::Vector3d& x) {
    particles_.push_back(x);
    const std::size_t k = particles_.size() - 1;
    // Drop the pockets the new particle blocks (its own among them).
    std::erase_if(pockets_, [&](const Eigen::Vector3d& s) { return (s - x).norm() < free_distance_; });
    // New pockets: triples (i, j, k) whose members are pairwise within 2d.
    std::vector<std::size_t> near;
    for (std::size_t i = 0; i < k; ++i) {
      if ((particles_[i] - x).norm() <= 2.0 * d_) near.push_back(i);
    }
    for (std::size_t a = 0; a < near.size(); ++a) {
      for (std::size_t b = a + 1; b < near.size(); ++b) {
        const Eigen::Vector3d& pa = particles_[near[a]];
        const Eigen::Vector3d& pb = particles_[near[b]];
        if ((pa - pb).norm() > 2.0 * d_) continue;
        add_triple_pockets(x, pa, pb);
      }
    }
  }

  // The (up to two) points at distance d from p1, p2 and p3.
  void add_triple_pockets(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                          const Eigen::Vector3d& p3) {
    const Eigen::Vector3d a12 = p2 - p1;
    const double dist12 = a12.norm();
    if (!(dist12 > 0.0)) return;
    const Eigen::Vector3d ex = a12 / dist12;
    const Eigen::Vector3d a13 = p3 - p1;
    const double i = ex.dot(a13);
    const Eigen::Vector3d ey_raw = a13 - i * ex;
    const double j = ey_raw.norm();
    if (j < 1e-9 * d_) return;  // collinear: no isolated pocket
    const Eigen::Vector3d ey = ey_raw / j;
    const Eigen::Vector3d ez = ex.cross(ey);
    const double x = 0.5 * dist12;
    const double y = (i * i + j * j) / (2.0 * j) - (i / j) * x;
    const double z2 = d_ * d_ - x * x - y * y;
    if (z2 < 0.0) return;
    const double z = std::sqrt(z2);
    const Eigen::Vector3d base = p1 + x * ex + y * ey;
    add_pocket(base + z * ez);
    if (z > 0.0) add_pocket(base - z * ez);
  }

  void add_pocket(const Eigen::Vector3d& s) {
    if (!is_free(s)) return;
    for (const auto& q : pockets_) {
      if ((q - s).norm() < duplicate_distance_) return;
    }
    pockets_.push_back(s);
  }

  double d_;
  double free_distance_;
  double duplicate_distance_;
  PortableUniform random_;
  std::vector<Eigen::Vector3d> particles_;
  std::vector<Eigen::Vector3d> pockets_;
};

}  // namespace

std::vector<Eigen::Vector3d> fcc_cluster(int count, double neighbour_distance_m) {
  require_count(count, "fcc_cluster");
  require_positive(neighbour_distance_m, "fcc_cluster", "neighbour_distance_m");
  const auto n = static_cast<std::size_t>(count);

  // Grow the cube until it holds every point of the shell the count ends in.
  std::vector<Lattice> points;
  std::int64_t last_norm = 0;
  for (std::int64_t half = 2;; half *= 2) {
    points = sorted_lattice_points(half);
    if (points.size() < n) continue;
    last_norm = norm2(points[n - 1]);
    // A point with |p|^2 <= last_norm has |coordinates| < half + 1.
    if (last_norm < (half + 1) * (half + 1)) break;
  }

  std::vector<Lattice> chosen;
  chosen.reserve(n);
  std::vector<Lattice> last_shell;
  for (const auto& p : points) {
    const std::int64_t q = norm2(p);
    if (q < last_norm) chosen.push_back(p);
    else if (q == last_norm) last_shell.push_back(p);
    else break;
  }
  if (chosen.size() + last_shell.size() == n) {
    chosen.insert(chosen.end(), last_shell.begin(), last_shell.end());
  } else {
    // Partial shell: greedily the most contacts, then nearest the current
    // centroid (|m p - S|^2, m chosen points with coordinate sum S), then
    // lexicographic order (last_shell is sorted, so the first best wins).
    std::vector<bool> taken(last_shell.size(), false);
    while (chosen.size() < n) {
      Lattice sum{0, 0, 0};
      for (const auto& p : chosen) {
        for (int c = 0; c < 3; ++c) sum[c] += p[c];
      }
      const auto m = static_cast<std::int64_t>(chosen.size());
      std::size_t best = last_shell.size();
      int best_contacts = -1;
      std::int64_t best_spread = 0;
      for (std::size_t s = 0; s < last_shell.size(); ++s) {
        if (taken[s]) continue;
        int contacts = 0;
        for (const auto& p : chosen) contacts += distance2(p, last_shell[s]) == 2 ? 1 : 0;
        const Lattice scaled{m * last_shell[s][0], m * last_shell[s][1], m * last_shell[s][2]};
        const std::int64_t spread = distance2(scaled, sum);
        if (contacts > best_contacts || (contacts == best_contacts && spread < best_spread)) {
          best = s;
          best_contacts = contacts;
          best_spread = spread;
        }
      }
      taken[best] = true;
      chosen.push_back(last_shell[best]);
    }
  }

  // Re-centre exactly in lattice units, then scale.
  Lattice sum{0, 0, 0};
  for (const auto& p : chosen) {
    for (int c = 0; c < 3; ++c) sum[c] += p[c];
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  const Eigen::Vector3d mean(static_cast<double>(sum[0]) * inv_n, static_cast<double>(sum[1]) * inv_n,
                             static_cast<double>(sum[2]) * inv_n);
  const double unit = neighbour_distance_m / std::numbers::sqrt2;
  std::vector<Eigen::Vector3d> result;
  result.reserve(n);
  for (const auto& p : chosen) {
    const Eigen::Vector3d lattice(static_cast<double>(p[0]), static_cast<double>(p[1]),
                                  static_cast<double>(p[2]));
    result.emplace_back(unit * (lattice - mean));
  }
  return result;
}

std::vector<Eigen::Vector3d> random_dense_cluster(int count, double radius_m,
                                                  double neighbour_distance_m, std::uint64_t seed,
                                                  const StopRequested& stop_requested) {
  require_count(count, "random_dense_cluster");
  require_positive(radius_m, "random_dense_cluster", "radius_m");
  require_positive(neighbour_distance_m, "random_dense_cluster", "neighbour_distance_m");
  if (neighbour_distance_m > 2.0 * radius_m * (1.0 + 1e-12)) {
    throw std::invalid_argument(
        "random_dense_cluster: neighbour_distance_m must not exceed the touching distance 2 radius_m");
  }
  DenseGrowth growth(neighbour_distance_m, seed);
  growth.grow(count, stop_requested);
  std::vector<Eigen::Vector3d> result = growth.take();
  recentre(result);
  return result;
}

std::vector<Eigen::Vector3d> grid_centres(int rows, int columns, double first_x_m, double first_y_m,
                                          double column_spacing_m, double row_spacing_m) {
  if (rows < 1 || columns < 1) {
    throw std::invalid_argument("grid_centres: rows and columns must be at least 1");
  }
  if (!std::isfinite(first_x_m) || !std::isfinite(first_y_m) || !std::isfinite(column_spacing_m) ||
      !std::isfinite(row_spacing_m)) {
    throw std::invalid_argument("grid_centres: positions and spacings must be finite");
  }
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      centres.emplace_back(first_x_m + c * column_spacing_m, first_y_m - r * row_spacing_m, 0.0);
    }
  }
  return centres;
}

}  // namespace sonodem::dem
