// Pair properties of docs/physics.md section 4, computed once per pair.
#include "dem/contact/pair_properties.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sonodem::dem {
namespace {

constexpr double kPi = std::numbers::pi;

// x y / (x + y), with an infinite partner (a wall: infinite radius or mass)
// leaving the finite one.
double harmonic_product(double x, double y) {
  if (std::isinf(x)) return y;
  if (std::isinf(y)) return x;
  return x * y / (x + y);
}

void require_positive(double value, const char* what) {
  if (!(value > 0.0)) throw std::invalid_argument(std::string("make_pair_properties: ") + what + " must be > 0");
}

}  // namespace

PairProperties make_pair_properties(double radius_i_m, double radius_j_m, double mass_i_kg,
                                    double mass_j_kg, const Material& material_i,
                                    const Material& material_j) {
  require_positive(radius_i_m, "radius_i");
  require_positive(radius_j_m, "radius_j");
  require_positive(mass_i_kg, "mass_i");
  require_positive(mass_j_kg, "mass_j");
  require_positive(material_i.youngs_modulus_pa, "Young's modulus (i)");
  require_positive(material_j.youngs_modulus_pa, "Young's modulus (j)");
  for (const Material* m : {&material_i, &material_j}) {
    if (!(m->poisson_ratio > -1.0 && m->poisson_ratio < 0.5))
      throw std::invalid_argument("make_pair_properties: Poisson ratio must lie in (-1, 0.5)");
    if (!(m->surface_energy_j_m2 >= 0.0))
      throw std::invalid_argument("make_pair_properties: surface energy must be >= 0");
    if (!(m->friction_coefficient >= 0.0))
      throw std::invalid_argument("make_pair_properties: friction coefficient must be >= 0");
  }

  PairProperties p;
  p.effective_radius_m = harmonic_product(radius_i_m, radius_j_m);
  if (std::isinf(p.effective_radius_m))
    throw std::invalid_argument("make_pair_properties: at least one radius must be finite");
  p.effective_mass_kg = harmonic_product(mass_i_kg, mass_j_kg);

  const double ei = material_i.youngs_modulus_pa, ej = material_j.youngs_modulus_pa;
  const double ni = material_i.poisson_ratio, nj = material_j.poisson_ratio;
  p.effective_modulus_pa = 1.0 / ((1.0 - ni * ni) / ei + (1.0 - nj * nj) / ej);
  p.effective_shear_modulus_pa =
      1.0 / (2.0 * (2.0 - ni) * (1.0 + ni) / ei + 2.0 * (2.0 - nj) * (1.0 + nj) / ej);

  p.surface_energy_j_m2 = std::sqrt(material_i.surface_energy_j_m2 * material_j.surface_energy_j_m2);
  p.friction_coefficient = std::min(material_i.friction_coefficient, material_j.friction_coefficient);

  const double gamma = p.surface_energy_j_m2;
  const double r = p.effective_radius_m;
  if (gamma > 0.0) {
    p.jkr_pull_off_force_n = 3.0 * kPi * gamma * r;
    p.jkr_zero_load_radius_m = std::cbrt(9.0 * kPi * gamma * r * r / p.effective_modulus_pa);
    const double a0_sq_over_r = p.jkr_zero_load_radius_m * p.jkr_zero_load_radius_m / r;
    p.jkr_zero_load_overlap_m = a0_sq_over_r / 3.0;
    p.jkr_break_overlap_m = -a0_sq_over_r / (2.0 * std::cbrt(6.0));
    p.dmt_pull_off_force_n = 4.0 * kPi * gamma * r;
  }
  return p;
}

double tabor_parameter(const PairProperties& pair, double equilibrium_separation_m) {
  const double r = pair.effective_radius_m;
  const double gamma = pair.surface_energy_j_m2;
  const double e = pair.effective_modulus_pa;
  const double z0 = equilibrium_separation_m;
  return (32.0 / (3.0 * kPi)) * std::cbrt(2.0 * r * gamma * gamma / (kPi * e * e * z0 * z0 * z0));
}

}  // namespace sonodem::dem
