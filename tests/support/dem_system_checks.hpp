// What tests measure on a DemSystem they step by hand: the total momentum
// and the scale its rounding is judged against (sum of m |v|), whether every
// particle's state is finite; and the body force that adds nothing.
#pragma once

#include <Eigen/Core>

#include <cstddef>

#include "dem/dem_system.hpp"

namespace sonodem::test_support {

inline constexpr auto no_body_force = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&,
                                         const Eigen::Vector3d&, double, Eigen::Vector3d&, Eigen::Vector3d&) {};

inline Eigen::Vector3d momentum(const dem::DemSystem& sys) {
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) total += p.mass_kg[k] * p.velocity_m_s[k];
  return total;
}
inline double momentum_scale(const dem::DemSystem& sys) {
  double total = 0;
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) total += p.mass_kg[k] * p.velocity_m_s[k].norm();
  return total;
}
inline bool all_finite(const dem::DemSystem& sys) {
  const auto& p = sys.particles();
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!p.position_m[k].allFinite() || !p.velocity_m_s[k].allFinite() || !p.angular_velocity_rad_s[k].allFinite() ||
        !p.force_n[k].allFinite()) {
      return false;
    }
  }
  return true;
}

}  // namespace sonodem::test_support
