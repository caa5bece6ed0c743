#include "analysis/jkr_loop_energy.hpp"

#include <cmath>
#include <numbers>

namespace sonodem::analysis {

double jkr_loop_energy_j(double gamma, double r_star, double e_star) {
  constexpr double kPi = std::numbers::pi;
  auto force = [&](double a) {
    return 4 * e_star * a * a * a / (3 * r_star) - 4 * std::sqrt(kPi * gamma * e_star * a * a * a);
  };
  const double a0 = std::cbrt(9 * kPi * gamma * r_star * r_star / e_star);
  const double a_f = a0 / std::pow(6.0, 2.0 / 3.0);
  const double a_zero = std::cbrt(4 * kPi * gamma * r_star * r_star / e_star);
  // W = integral_{a_f}^{a_zero} -P(a) delta'(a) da.
  const int n = 20000;
  const double h = (a_zero - a_f) / n;
  auto integrand = [&](double a) {
    const double d_delta = 2 * a / r_star - 0.5 * std::sqrt(4 * kPi * gamma / (e_star * a));
    return -force(a) * d_delta;
  };
  double sum = integrand(a_f) + integrand(a_zero);
  for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * integrand(a_f + k * h);
  return sum * h / 3;
}

}  // namespace sonodem::analysis
