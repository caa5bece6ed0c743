// The energy one JKR loading-unloading cycle dissipates under displacement
// control: the contact forms at delta = 0 and is lost from the stable branch
// between 0 and delta_f, so W = integral_{delta_f}^{0} (-P) d(delta).
// Integrated (Simpson) along the parametric JKR curve of docs/physics.md,
//   delta(a) = a^2/R* - sqrt(4 pi gamma a / E*),
//   P(a)     = 4 E* a^3 / (3 R*) - 4 sqrt(pi gamma E* a^3),
// from a_f = a0 / 6^(2/3) (where d(delta)/da = 0) to the a where delta = 0.
// It uses nothing of the DEM's contact kernels, so tests and the accuracy
// study can check the kernels' energy balance against it.
#pragma once

namespace sonodem::analysis {

double jkr_loop_energy_j(double surface_energy_j_m2, double effective_radius_m, double effective_modulus_pa);

}  // namespace sonodem::analysis
