// A head-on impact of two elastic spheres at relative speed v under
// Hertz's law (Johnson, Contact Mechanics, 11.1), in the pair's effective
// radius R*, modulus E* and mass m*:
//   delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5),
//   t_c = 2 I delta_max / v,  I = integral_0^1 (1 - x^(5/2))^(-1/2) dx
//       = (2/5) B(2/5, 1/2) = 1.4716...,
// i.e. t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5). It uses nothing of the DEM's
// contact kernels, so the DEM tests and the accuracy study can check the
// integrator and the Hertz kernel against it.
#pragma once

namespace sonodem::analysis {

double hertz_max_overlap_m(double effective_radius_m, double effective_modulus_pa, double effective_mass_kg,
                           double relative_speed_m_s);

double hertz_contact_time_s(double effective_radius_m, double effective_modulus_pa, double effective_mass_kg,
                            double relative_speed_m_s);

}  // namespace sonodem::analysis
