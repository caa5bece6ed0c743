// The stability limit of the acoustic solver, derived rather than tabulated.
//
// Semi-discrete system (space discretised, time continuous): a Fourier mode
// exp(i (k_r r + k_z z)) of the staggered operators oscillates at
//
//   w_h = c sqrt( (kappa(k_r dr) / dr)^2 + (kappa(k_z dz) / dz)^2 )
//
// (kappa: the stencil's modified wavenumber, staggered_stencil.hpp), so the
// eigenvalues are +-i w_h, on the imaginary axis, and the largest is
//
//   w_max = c kappa_max sqrt(1/dr^2 + 1/dz^2)   (1-D: c kappa_max / dz).
//
// A time scheme is stable while w_max dt <= y*, its stability limit on the
// imaginary axis, found from its amplification factor G(y), y = w_h dt:
//   - staggered leapfrog: G^2 - (2 - y^2) G + 1 = 0, whose roots have
//     |G| = 1 exactly while y <= 2 and one root |G| > 1 beyond: y* = 2;
//   - classical RK4: G = 1 + z + z^2/2 + z^3/6 + z^4/24 at z = i y, so
//     |G|^2 = 1 - y^6/72 + y^8/576 <= 1 while y <= 2 sqrt 2: y* = 2 sqrt 2.
// Hence the Courant limit c dt / h <= C = y* / (kappa_max sqrt(dims)) for
// dr = dz = h:
//
//   scheme     order   kappa_max   C (1-D)   C (2-D)
//   leapfrog   2       2           1         0.7071
//   leapfrog   4       7/3         0.8571    0.6061
//   leapfrog   6       2.48333     0.8054    0.5695   (docs/physics.md: 0.805, 0.570)
//   rk4        2       2           1.4142    1
//   rk4        4       7/3         1.2122    0.8571
//   rk4        6       2.48333     1.1390    0.8054
//
// Per operator evaluation leapfrog goes 0.81 / 1 and RK4 1.14 / 4 cells per
// evaluation (order 6, 1-D), so leapfrog is about 2.8x cheaper per unit time.
//
// Boundaries and the axis: the mirrors make every line a restriction of a
// periodic (Cartesian) line, whose spectrum is a subset of the Fourier one,
// and in r the weighted operator (1/r) d(r .)/dr is self-adjoint and
// negative in the energy inner product (acoustic_solver.hpp); its spectral
// radius stays below kappa_max^2 / dr^2 (checked with dense eigenvalues for
// 5 to 40 cells, with the axis and with an inner rigid wall at r_s). The
// tests run 1e4 steps at 0.99 of the limit on the crucible with the
// sonotrode body (bounded) and show the blow-up at 1.01.
#pragma once

#include "acoustic/acoustic_settings.hpp"

namespace sonodem::acoustic {

// kappa(theta) of the order's stencil; std::invalid_argument for an order
// other than 2, 4, 6.
double modified_wavenumber(int order, double theta);
// Largest kappa over theta in [0, pi] (scanned; kappa(pi) for these stencils).
double max_modified_wavenumber(int order);

// Largest |G| of the scheme for a mode with w_h dt = y (from the scheme's
// own update formula, not from the table above).
double amplification_factor(TimeScheme scheme, double y);
// Largest y with amplification_factor <= 1 (bisection on the formula):
// 2 for leapfrog, 2 sqrt 2 for RK4.
double imaginary_axis_limit(TimeScheme scheme);

// Largest c dt / h for dr = dz = h in `dimensions` (1 or 2) dimensions.
double stability_limit_courant(int order, TimeScheme scheme, int dimensions);

// Largest stable dt for a grid: y* / (c kappa_max sqrt(1/dr^2 + 1/dz^2));
// planar_z ignores dr. std::invalid_argument for non-positive c, dr, dz.
double max_stable_time_step_s(int order, TimeScheme scheme, double sound_speed_m_s, double dr_m,
                              double dz_m, Geometry geometry = Geometry::axisymmetric);
// The same for a settings' grid (dr = a / N_r, dz = H / N_z).
double max_stable_time_step_s(const AcousticSettings& settings);

}  // namespace sonodem::acoustic
