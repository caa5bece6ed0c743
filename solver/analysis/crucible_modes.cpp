#include "analysis/crucible_modes.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sonodem::analysis {

double j0_derivative_zero(int m) {
  // Zeros of J1 to double precision (Abramowitz & Stegun, table 9.5).
  static constexpr double kZeros[] = {0.0, 3.8317059702075123, 7.0155866698156188};
  if (m < 0 || m > 2) throw std::out_of_range("j0_derivative_zero: m = " + std::to_string(m) + " (0 to 2 tabulated)");
  return kZeros[m];
}

CrucibleMode crucible_mode(int m, int n, double radius_m, double height_m) {
  return {j0_derivative_zero(m) / radius_m, (2 * n + 1) * std::numbers::pi / (2 * height_m)};
}

double CrucibleMode::frequency_hz(double c) const {
  const double kr = radial_wavenumber_per_m, kz = axial_wavenumber_per_m;
  return c / (2 * std::numbers::pi) * std::sqrt(kr * kr + kz * kz);
}

double CrucibleMode::shape(double r, double z) const {
  return std::cyl_bessel_j(0.0, radial_wavenumber_per_m * r) * std::sin(axial_wavenumber_per_m * z);
}

}  // namespace sonodem::analysis
