// The pulse model of docs/physics.md section 5: a velocity pulse spreading
// spherically from a cluster's initial centre c. Its radial fluid velocity
// is U(t) = dR/dt (of the cell holding c) within 5 R_b of the centre and
// decays as 1/r^2 beyond (constant volume flow rate):
//
//   v(x, t) = U(t) r_hat                  for 0 < r <= a = 5 R_b
//   v(x, t) = U(t) (a / r)^2 r_hat        for r > a
//   v(c, t) = 0                           (r = 0: no direction; see below)
//
// with r = |x - c|, r_hat = (x - c) / r. The material derivative is exact:
//
//   Dv/Dt = dv/dt + (v.grad)v
//         = U'(t) r_hat                                     (core: (v.grad)v = 0,
//                                                            |v| is uniform along r)
//         = [U'(t) (a/r)^2 - 2 U(t)^2 a^4 / r^5] r_hat      (beyond the core)
//
// and the vorticity is zero (a radial field v(r) r_hat is irrotational).
// Beyond the core the field is divergence-free; the core is a uniform
// source (div v = 2 U / r), the model's stand-in for the bubbles.
// At r = 0 exactly, velocity and Dv/Dt are returned as zero (the radial
// direction is undefined there; the field is bounded, |v| = |U|, but not
// continuous at the centre). v is continuous at r = a.
//
// R_b is the (fixed) mean bubble radius that sets the core; a time-varying
// R_b would add a term to dv/dt that this model does not have.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <vector>

#include "dem/fluid/fluid_forces.hpp"

namespace sonodem::dem {

// U(t) of the pulse: a constant, or a table of (time_s, velocity_m_s)
// interpolated linearly and held at its first and last value outside it
// (dU/dt = 0 there). Between table points i and i + 1 (t_i <= t < t_i+1):
//   U(t)    = U_i + (U_i+1 - U_i) (t - t_i) / (t_i+1 - t_i),
//   dU/dt   = a_i               when the table has an acceleration column,
//           = (U_i+1 - U_i) / (t_i+1 - t_i)   without one (the slope of the
//             interpolant: what differencing the series gives).
// a_i is the MEAN dU/dt over [t_i, t_i+1) (the bubble integrator's step
// mean, ClusterTraces::wall_acceleration_m_s2); the last point's is never
// used. With a_i from a trace of the same sampling both rates agree to
// rounding; the column matters when it comes from the bubble model while
// the velocities were resampled, or from a closed form. Constructors throw
// std::invalid_argument on non-finite values, an empty table, lengths that
// differ or times not strictly increasing.
class PulseSignal {
 public:
  struct Value {
    double velocity_m_s = 0.0;  // U
    double rate_m_s2 = 0.0;     // dU/dt
  };

  static PulseSignal constant(double velocity_m_s);
  // acceleration_m_s2: empty (dU/dt from the interpolant) or one per point.
  static PulseSignal table(std::vector<double> time_s, std::vector<double> velocity_m_s,
                           std::vector<double> acceleration_m_s2 = {});

  Value at(double time_s) const;
  double velocity(double time_s) const { return at(time_s).velocity_m_s; }

 private:
  PulseSignal() = default;
  std::vector<double> time_s_;      // empty: constant
  std::vector<double> velocity_m_s_;  // one value when constant
  std::vector<double> acceleration_m_s2_;  // empty: the interpolant's slope
};

class PulseField {
 public:
  // bubble_radius_m: R_b (the core is 5 R_b). fluid_density/viscosity are
  // copied into every FluidSample. Throws std::invalid_argument on a centre
  // or a parameter that is not finite, or R_b, rho_f, mu not positive.
  PulseField(const Eigen::Vector3d& centre_m, double bubble_radius_m, PulseSignal signal,
             double fluid_density_kg_m3, double fluid_viscosity_pa_s);

  const Eigen::Vector3d& centre_m() const { return centre_m_; }
  double core_radius_m() const { return core_radius_m_; }
  const PulseSignal& signal() const { return signal_; }

  Eigen::Vector3d velocity(const Eigen::Vector3d& x_m, double time_s) const;
  // velocity, Dv/Dt (analytic, above), vorticity (zero), density, viscosity.
  FluidSample sample(const Eigen::Vector3d& x_m, double time_s) const { return sample(x_m, signal_.at(time_s)); }
  // The same with U(t) and dU/dt already looked up (signal().at(t)): the
  // DEM looks the signal up once per cluster per step, not per particle.
  FluidSample sample(const Eigen::Vector3d& x_m, const PulseSignal::Value& U) const;

 private:
  Eigen::Vector3d centre_m_;
  double core_radius_m_;
  PulseSignal signal_;
  double density_kg_m3_;
  double viscosity_pa_s_;
};

// Inline: the DEM samples the field once per particle per step.
inline FluidSample PulseField::sample(const Eigen::Vector3d& x_m, const PulseSignal::Value& U) const {
  FluidSample s;
  s.density = density_kg_m3_;
  s.viscosity = viscosity_pa_s_;
  const Eigen::Vector3d offset = x_m - centre_m_;
  const double r = offset.norm();
  if (!(r > 0.0)) return s;  // centre: v = 0, Dv/Dt = 0
  const Eigen::Vector3d r_hat = offset / r;
  if (r <= core_radius_m_) {
    s.velocity = U.velocity_m_s * r_hat;
    s.material_derivative = U.rate_m_s2 * r_hat;
    return s;
  }
  const double q = (core_radius_m_ / r) * (core_radius_m_ / r);  // (a / r)^2
  const double v_r = U.velocity_m_s * q;
  // dv_r/dt = U' q; (v.grad)v = v_r dv_r/dr r_hat, dv_r/dr = -2 v_r / r.
  s.velocity = v_r * r_hat;
  s.material_derivative = (U.rate_m_s2 * q - 2.0 * v_r * v_r / r) * r_hat;
  return s;
}

}  // namespace sonodem::dem
