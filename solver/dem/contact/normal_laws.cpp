// The JKR relations between overlap, contact radius and force, for tests
// and cluster building (the per-step kernels are inline, in
// normal_laws_inl.hpp).
#include <cmath>
#include <numbers>

#include "dem/contact/contact_laws.hpp"

namespace sonodem::dem {

double jkr_contact_radius(const PairProperties& pair, double overlap_m) {
  if (!(pair.jkr_pull_off_force_n > 0.0))
    return overlap_m > 0.0 ? std::sqrt(pair.effective_radius_m * overlap_m) : 0.0;
  if (overlap_m < pair.jkr_break_overlap_m) return 0.0;  // no stable contact below delta_f
  const double s = jkr_detail::jkr_solve_s(jkr_detail::jkr_dimensionless_overlap(pair, overlap_m), 0.0);
  return pair.jkr_zero_load_radius_m * s * s;
}

double jkr_force_from_radius(const PairProperties& pair, double contact_radius_m) {
  const double a = contact_radius_m;
  const double e = pair.effective_modulus_pa;
  return 4.0 * e * a * a * a / (3.0 * pair.effective_radius_m) -
         4.0 * std::sqrt(std::numbers::pi * pair.surface_energy_j_m2 * e * a * a * a);
}

double jkr_overlap_from_radius(const PairProperties& pair, double contact_radius_m) {
  const double a = contact_radius_m;
  return a * a / pair.effective_radius_m -
         std::sqrt(4.0 * std::numbers::pi * pair.surface_energy_j_m2 * a / pair.effective_modulus_pa);
}

}  // namespace sonodem::dem
