// The bubble-wall equations of motion as stateless kernels: given the wall
// state (R, dR/dt) and the pressure far from the bubble, return d2R/dt2.
//
// They are inline free functions, not a class hierarchy: the integrator
// calls them several times per step for millions of steps, so the model is
// chosen once per run (the BubbleModel template argument of
// wall_acceleration) and the compiler sees straight-line code.
//
// Pressures, docs/physics.md section 3:
//   acoustic_pressure  p      the prescribed (or wave-solver) pressure at the
//                             bubble, positive = compression;
//   static_pressure    p_inf  an extra static pressure (hydrostatic head);
//   p_0 (ambient) is part of BubbleParameters. The drive is counted once.
#pragma once

#include <cmath>
#include <string_view>

#include "bubble/bubble_parameters.hpp"
#include "core/lane_ops.hpp"

namespace sonodem {

enum class BubbleModel { kRayleighPlesset, kKellerMiksis };

// The scene keyword (effects.bubbles) of each model.
inline constexpr std::string_view bubble_model_keyword(BubbleModel model) {
  return model == BubbleModel::kRayleighPlesset ? "rayleigh_plesset" : "keller_miksis";
}


// Wall Mach number |dR/dt| / c up to which a model is trustworthy: RP
// assumes an incompressible liquid (first order in R'/c is already
// missing), KM keeps first-order compressibility (about Mach 0.3).
inline constexpr double validity_mach_limit(BubbleModel model) {
  return model == BubbleModel::kRayleighPlesset ? 0.1 : 0.3;
}

// Every kernel below is a template over the number type T: double for one
// bubble (the single-bubble stage), simd::Lanes for several cells at once
// (the bubble field, with core/simd_math.hpp included), the same
// operations in the same order either way (core/lane_ops.hpp).

// Polytropic gas pressure inside the bubble, p_b = p_g0 (R0 / R)^(3 kappa).
template <class T>
inline T gas_pressure(const BubbleParameters& b, T radius) {
  return b.gas_pressure_at_rest *
         LaneOps<T>::pow(b.equilibrium_radius / radius, 3.0 * b.polytropic_exponent);
}

// Liquid pressure on the outside of the wall, docs/physics.md's
// p_B = p_b + p_v - 2 sigma / R - 4 mu R' / R (the normal-stress balance).
template <class T>
inline T wall_liquid_pressure(const BubbleParameters& b, T radius, T wall_velocity, T gas) {
  return gas + b.vapour_pressure - 2.0 * b.surface_tension / radius -
         4.0 * b.viscosity * wall_velocity / radius;
}

// Rayleigh-Plesset, exactly docs/physics.md:
//   R R'' + (3/2) R'^2 = p_s / rho,
//   p_s = p_b + p_v - 2 sigma / R - 4 mu R' / R - p_0 - p_inf - p.
template <class T>
inline T rayleigh_plesset_acceleration(const BubbleParameters& b, T radius, T wall_velocity,
                                       T acoustic_pressure, double static_pressure) {
  const T p_wall = wall_liquid_pressure(b, radius, wall_velocity, gas_pressure(b, radius));
  const T p_far = b.ambient_pressure + static_pressure + acoustic_pressure;
  return ((p_wall - p_far) / b.density - 1.5 * wall_velocity * wall_velocity) / radius;
}

// Keller-Miksis (compressible liquid, first order in R'/c):
//   (1 - R'/c) R R'' + (3/2)(1 - R'/(3c)) R'^2
//       = (1 + R'/c)(p_B - p_far) / rho + R / (rho c) dp_B/dt,
//   p_far = p_0 + p_inf + p(t).
// dp_B/dt = -3 kappa p_b R'/R + 2 sigma R'/R^2 + 4 mu R'^2/R^2 - 4 mu R''/R;
// its R'' term is moved to the left, so the equation stays explicit:
//   [(1 - R'/c) R + 4 mu / (rho c)] R'' = right side without that term.
// As c -> infinity every 1/c term vanishes and this is Rayleigh-Plesset.
template <class T>
inline T keller_miksis_acceleration(const BubbleParameters& b, T radius, T wall_velocity,
                                    T acoustic_pressure, double static_pressure) {
  const double c = b.sound_speed;
  const T v = wall_velocity;
  const T gas = gas_pressure(b, radius);
  const T p_wall = wall_liquid_pressure(b, radius, v, gas);
  const T p_far = b.ambient_pressure + static_pressure + acoustic_pressure;
  const T v_over_r = v / radius;
  // dp_B/dt without its -4 mu R''/R part.
  const T explicit_wall_pressure_rate = -3.0 * b.polytropic_exponent * gas * v_over_r +
                                             2.0 * b.surface_tension * v_over_r / radius +
                                             4.0 * b.viscosity * v_over_r * v_over_r;
  const T rhs = (1.0 + v / c) * (p_wall - p_far) / b.density -
                     1.5 * (1.0 - v / (3.0 * c)) * v * v +
                     radius / (b.density * c) * explicit_wall_pressure_rate;
  const T lhs_coefficient = (1.0 - v / c) * radius + 4.0 * b.viscosity / (b.density * c);
  return rhs / lhs_coefficient;
}

// The model chosen at compile time: one branch-free kernel per run.
template <BubbleModel Model, class T>
inline T wall_acceleration(const BubbleParameters& b, T radius, T wall_velocity, T acoustic_pressure,
                           double static_pressure) {
  if constexpr (Model == BubbleModel::kRayleighPlesset) {
    return rayleigh_plesset_acceleration(b, radius, wall_velocity, acoustic_pressure,
                                         static_pressure);
  } else {
    return keller_miksis_acceleration(b, radius, wall_velocity, acoustic_pressure, static_pressure);
  }
}

}  // namespace sonodem
