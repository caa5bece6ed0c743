#include "analysis/rayleigh_collapse.hpp"

#include <cmath>
#include <numbers>

namespace sonodem::analysis {

double rayleigh_collapse_time_s(double r_max, double rho, double p0) {
  const double xi = std::sqrt(1.5 * std::numbers::pi) * std::tgamma(5.0 / 6.0) / std::tgamma(1.0 / 3.0);
  return xi * r_max * std::sqrt(rho / p0);
}

}  // namespace sonodem::analysis
