// Properties of one contact pair, computed once per pair (not per step):
// the effective radius, moduli and mass of docs/physics.md section 4, and the
// derived adhesion scales the normal laws need.
//
// Convention for gamma (one, tested): gamma is the surface energy of EACH
// surface, the work of adhesion is w = 2 gamma, and every formula uses the
// pair's effective R*, E*, G*. So the JKR pull-off force is 3 pi gamma R*
// and the DMT one 4 pi gamma R*.
#pragma once

namespace sonodem::dem {

struct Material {
  double youngs_modulus_pa = 450e9;
  double poisson_ratio = 0.185;
  double density_kg_m3 = 2600.0;
  double surface_energy_j_m2 = 0.2;  // gamma of each surface
  double friction_coefficient = 0.3;  // eta
};

struct PairProperties {
  double effective_radius_m = 0;          // R* = Ri Rj / (Ri + Rj)
  double effective_modulus_pa = 0;        // E*: 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j
  double effective_shear_modulus_pa = 0;  // G*: 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j
  double effective_mass_kg = 0;           // m* = mi mj / (mi + mj)
  double surface_energy_j_m2 = 0;         // gamma (pair value: the geometric mean of the two)
  double friction_coefficient = 0;        // eta (pair value: the smaller of the two)
  // JKR scales (zero when gamma = 0):
  double jkr_pull_off_force_n = 0;        // P_c = 3 pi gamma R*
  double jkr_zero_load_radius_m = 0;      // a0 = (9 pi gamma R*^2 / E*)^(1/3)
  double jkr_zero_load_overlap_m = 0;     // delta0 = a0^2 / (3 R*): the equilibrium overlap
  double jkr_break_overlap_m = 0;         // delta_f = -a0^2 / (2 6^(1/3) R*) (negative)
  double dmt_pull_off_force_n = 0;        // 4 pi gamma R*
};

PairProperties make_pair_properties(double radius_i_m, double radius_j_m, double mass_i_kg,
                                    double mass_j_kg, const Material& material_i,
                                    const Material& material_j);

// The Tabor (Muller) parameter of paper eq. 9,
// mu = (32 / 3 pi) [2 R gamma^2 / (pi E^2 z0^3)]^(1/3), with R = R*, E = E*:
// above 1 JKR applies, below 1 DMT.
double tabor_parameter(const PairProperties& pair, double equilibrium_separation_m = 0.3e-9);

}  // namespace sonodem::dem
