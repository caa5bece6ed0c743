#include "analysis/standing_wave.hpp"

#include <cmath>
#include <numbers>

namespace sonodem::analysis {

ColumnStandingWave column_standing_wave(double height_m, double c) {
  constexpr double kPi = std::numbers::pi;
  ColumnStandingWave w;
  w.wavenumber_per_m = 5 * kPi / (2 * height_m);
  w.angular_frequency_rad_s = c * w.wavenumber_per_m;
  w.comparison_time_s = 2.25 * 2 * kPi / w.angular_frequency_rad_s;
  return w;
}

double ColumnStandingWave::pressure(double z, double t) const {
  return std::sin(wavenumber_per_m * z) * std::cos(angular_frequency_rad_s * t);
}

}  // namespace sonodem::analysis
