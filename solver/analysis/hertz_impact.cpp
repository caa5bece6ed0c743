#include "analysis/hertz_impact.hpp"

#include <cmath>

namespace sonodem::analysis {

double hertz_max_overlap_m(double r_star, double e_star, double m_star, double v) {
  return std::pow(15 * m_star * v * v / (16 * e_star * std::sqrt(r_star)), 0.4);
}

double hertz_contact_time_s(double r_star, double e_star, double m_star, double v) {
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  return 2 * integral * hertz_max_overlap_m(r_star, e_star, m_star, v) / v;
}

}  // namespace sonodem::analysis
