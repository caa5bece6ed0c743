// The physical constants of one gas bubble in the melt, gathered from the
// scene once so that the bubble kernels (bubble_models.hpp) take one small
// struct instead of reaching into the scene on every step.
#pragma once

#include "scene/scene.hpp"

namespace sonodem {

// SI units throughout; names follow docs/physics.md section 3.
struct BubbleParameters {
  double density;               // rho [kg/m3]
  double sound_speed;           // c [m/s] (Keller-Miksis and the Mach check)
  double viscosity;             // mu [Pa s], dynamic
  double surface_tension;       // sigma [N/m]
  double vapour_pressure;       // p_v [Pa]
  double ambient_pressure;      // p_0 [Pa]
  double equilibrium_radius;    // R0 [m]
  double polytropic_exponent;   // kappa [1]
  double gas_pressure_at_rest;  // p_g0 [Pa] = p_0 + 2 sigma / R0 - p_v
};

// p_g0 is chosen so that R = R0, dR/dt = 0 is at rest when neither a drive
// nor a static extra pressure acts (docs/physics.md's equilibrium convention).
BubbleParameters make_bubble_parameters(const Melt& melt, const Bubbles& bubbles);

// Undamped linear natural frequency with surface tension [rad/s]:
// w0^2 = (3 kappa p_g0 - 2 sigma / R0) / (rho R0^2); Minnaert when sigma = 0.
// NaN when w0^2 <= 0 (no stable equilibrium), which validation rules out.
double natural_angular_frequency(const BubbleParameters& bubble);

// Viscous damping rate of small oscillations, b = 2 mu / (rho R0^2) [1/s]:
// linearised RP reads x'' + 2 b x' + w0^2 x = -p / (rho R0^2).
double viscous_damping_rate(const BubbleParameters& bubble);

}  // namespace sonodem
