// The 1-D standing wave of a column (the acoustic solver's planar_z
// geometry) of height H, p = 0 at the surface and a rigid bottom:
//   p = sin(k z) cos(w t),  v = -(1 / (rho c)) cos(k z) sin(w t),
// with k = 5 pi / (2H) (n = 2) and w = c k. The solver's mirrors are exact
// for this mode, so its error is the interior stencil's and the time
// scheme's. It is compared at t = 2.25 periods, where p's error is first
// order in the phase error (at whole periods it would be second order and
// the slope would double). Written once here because the acoustic tests
// and the accuracy study both measure the stencil's order on it.
#pragma once

namespace sonodem::analysis {

struct ColumnStandingWave {
  double wavenumber_per_m = 0;           // k
  double angular_frequency_rad_s = 0;    // w = c k
  double comparison_time_s = 0;          // 2.25 periods

  double pressure(double z_m, double t_s) const;  // amplitude 1
};

ColumnStandingWave column_standing_wave(double height_m, double sound_speed_m_s);

}  // namespace sonodem::analysis
