// The closed crucible's acoustic eigenmodes: a cylinder of radius a and
// depth H with a rigid side wall and bottom and p = 0 at the free surface
// (z = 0 in the acoustic solver's z, which grows towards the bottom), no
// sonotrode. Its modes are
//   p = J0(j'_{0,m} r / a) sin((2n+1) pi z / (2H)) cos(w t),
//   f = (c / 2 pi) sqrt((j'_{0,m}/a)^2 + ((2n+1) pi / 2H)^2),
// with j'_{0,m} the m-th zero of J0' = -J1 (j'_{0,0} = 0). Written once
// here because the acoustic tests and the accuracy study both measure the
// solver's frequencies against them.
#pragma once

namespace sonodem::analysis {

struct CrucibleMode {
  double radial_wavenumber_per_m = 0;  // j'_{0,m} / a
  double axial_wavenumber_per_m = 0;   // (2n+1) pi / 2H

  double frequency_hz(double sound_speed_m_s) const;
  // J0(kr r) sin(kz z): the pressure at t = 0, amplitude 1.
  double shape(double r_m, double z_m) const;
};

// j'_{0,m}, the m-th zero of J1 counted from j'_{0,0} = 0; m = 0, 1, 2.
double j0_derivative_zero(int m);

CrucibleMode crucible_mode(int m, int n, double radius_m, double height_m);

}  // namespace sonodem::analysis
