#include "analysis/adhesive_impact.hpp"

#include <cmath>
#include <limits>

namespace sonodem::analysis {

double adhesive_capture_speed_m_s(double loop_energy_j, double m_star) { return std::sqrt(2 * loop_energy_j / m_star); }

double adhesive_restitution(double v, double v_capture) {
  if (v < v_capture) return std::numeric_limits<double>::quiet_NaN();
  const double ratio = v_capture / v;
  return std::sqrt(1 - ratio * ratio);
}

}  // namespace sonodem::analysis
