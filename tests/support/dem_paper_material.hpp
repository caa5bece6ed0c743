// The paper's particles for tests that build a DemSystem by hand
// (docs/physics.md section 1): the material with a chosen surface energy,
// the radius, a sphere's mass and the Rayleigh time of the scene defaults.
#pragma once

#include <numbers>

#include "dem/contact/pair_properties.hpp"
#include "plan/validation.hpp"
#include "scene/scene.hpp"

namespace sonodem::test_support {

inline dem::Material material(double gamma) {
  dem::Material m;  // the paper's: E 450 GPa, nu 0.185, rho 2600, eta 0.3
  m.surface_energy_j_m2 = gamma;
  return m;
}

inline constexpr double kR = 5e-6;
inline double sphere_mass(double r = kR) { return 2600.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r; }
inline double rayleigh_time() { return rayleigh_time_s(Particles{}); }  // 2.03 ns for the paper's particles

}  // namespace sonodem::test_support
