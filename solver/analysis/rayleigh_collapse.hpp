// Rayleigh's collapse of an empty spherical cavity in an inviscid,
// incompressible liquid of density rho under the ambient pressure p0, from
// rest at R_max: R reaches 0 at
//   t_c = xi R_max sqrt(rho / p0),  xi = sqrt(3 pi / 2) Gamma(5/6) / Gamma(1/3) = 0.9146813...
// A bubble with no surface tension or viscosity started at rest at 10 R0
// follows it until its gas (a few Pa at 10 R0) matters in the last
// instants. Written once here because the bubble tests and the accuracy
// study both measure the first minimum of R against it.
#pragma once

namespace sonodem::analysis {

double rayleigh_collapse_time_s(double initial_radius_m, double density_kg_m3, double ambient_pressure_pa);

}  // namespace sonodem::analysis
