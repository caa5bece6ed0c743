// The paper's particles and melt as plain numbers (docs/physics.md
// section 1), and the spacing at which two of the particles rest in JKR
// contact, written out from docs/physics.md section 4 (not taken from the
// solver).
#pragma once

#include <cmath>
#include <numbers>

namespace sonodem::test_support {

inline constexpr double kRadius = 5e-6;
inline constexpr double kYoungs = 450e9;
inline constexpr double kPoisson = 0.185;
inline constexpr double kGamma = 0.2;
inline constexpr double kParticleDensity = 2600.0;
inline constexpr double kMeltDensity = 2375.0;
inline constexpr double kMeltViscosity = 1.0e-3;

// Zero-load JKR overlap of two equal particles, from docs/physics.md section 4:
// R* = R/2, 1/E* = 2 (1 - nu^2) / E, a0 = (9 pi gamma R*^2 / E*)^(1/3),
// delta0 = a0^2 / (3 R*).
inline double jkr_zero_load_overlap() {
  const double r_star = kRadius / 2.0;
  const double e_star = kYoungs / (2.0 * (1.0 - kPoisson * kPoisson));
  const double a0 = std::cbrt(9.0 * std::numbers::pi * kGamma * r_star * r_star / e_star);
  return a0 * a0 / (3.0 * r_star);
}

inline double contact_distance() { return 2.0 * kRadius - jkr_zero_load_overlap(); }

}  // namespace sonodem::test_support
