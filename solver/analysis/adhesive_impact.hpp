// The energy balance of a head-on adhesive (JKR) impact (Thornton & Ning
// 1998): the pair loses the JKR loop energy W (jkr_loop_energy.hpp) and
// nothing else, so it is captured below V_c = sqrt(2 W / m*), where all of
// the relative kinetic energy (1/2) m* V^2 goes into the loop, and above it
// separates with the restitution e = sqrt(1 - (V_c / V)^2). Written once
// here because the DEM tests and the accuracy study both check the JKR
// kernel's impacts against it.
#pragma once

namespace sonodem::analysis {

double adhesive_capture_speed_m_s(double loop_energy_j, double effective_mass_kg);

// Above the capture speed; NaN below it (the pair sticks).
double adhesive_restitution(double relative_speed_m_s, double capture_speed_m_s);

}  // namespace sonodem::analysis
