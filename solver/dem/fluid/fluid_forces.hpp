// The fluid forces on one particle (paper Table III; docs/physics.md section 4,
// "Fluid forces"), as stateless inline kernels, one per effect, so the DEM
// body-force callable adds exactly the effects the scene switched on
// (effects.fluid_forces: drag, buoyancy, pressure_gradient, saffman,
// magnus, added_mass) and nothing costs anything when off.
//
// Notation (docs/physics.md): u particle velocity, v fluid velocity at the
// particle, w particle angular velocity, Omega = curl v the fluid vorticity,
// R_p particle radius, d = 2 R_p, m particle mass, rho_p particle density,
// rho_f, mu fluid density and dynamic viscosity, eps void fraction (fluid
// volume fraction, 1 for an isolated particle). SI units. Every force is
// the force ON the particle. Preconditions (not checked per call, this is
// the inner loop): rho_f, mu, R_p, m, rho_p and eps finite and positive.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace sonodem::dem {

// The fluid forces a run applies, as bits (effects.fluid_forces resolved
// by the effect plan): the per-particle force routine tests one bit per
// force, never a string.
enum class FluidForce : unsigned {
  kDrag = 1u << 0,
  kBuoyancy = 1u << 1,
  kPressureGradient = 1u << 2,
  kSaffman = 1u << 3,
  kMagnus = 1u << 4,
  // Not a force of its own: the acoustic velocity at the cluster's centre,
  // added to the fluid that drag and the pressure-gradient force see.
  kAcousticFlow = 1u << 5,
  // Added mass (not in the paper): an explicit force C_A rho_f V Dv/Dt
  // plus an effective translational mass m + C_A rho_f V (see
  // added_mass_kg below).
  kAddedMass = 1u << 6,
};

class FluidForceSet {
 public:
  constexpr FluidForceSet() = default;
  constexpr void add(FluidForce f) { bits_ |= static_cast<unsigned>(f); }
  constexpr bool has(FluidForce f) const { return (bits_ & static_cast<unsigned>(f)) != 0; }
  constexpr bool empty() const { return bits_ == 0; }
  constexpr bool operator==(const FluidForceSet&) const = default;

 private:
  unsigned bits_ = 0;
};

// The fluid at a particle centre.
struct FluidSample {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();             // v [m/s]
  Eigen::Vector3d material_derivative = Eigen::Vector3d::Zero();  // Dv/Dt = dv/dt + (v.grad)v [m/s2]
  Eigen::Vector3d vorticity = Eigen::Vector3d::Zero();            // Omega = curl v [1/s]
  double density = 0.0;    // rho_f [kg/m3]
  double viscosity = 0.0;  // mu [Pa s]
};

// ---------------------------------------------------------------------------
// Drag (Di Felice 1994, as in docs/physics.md / paper Table III):
//
//   F    = (1/2) rho_f |v-u| (v-u) C_d pi R_p^2 eps^(-beta)
//   Re   = rho_f eps 2 R_p |v-u| / mu
//   C_d  = (0.63 + 4.8 / sqrt(Re))^2
//   beta = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)
//
// Evaluated without dividing by Re: with k = rho_f eps 2 R_p / mu (so
// Re = k |v-u|), |v-u| C_d = (0.63 sqrt|v-u| + 4.8 / sqrt k)^2, finite as
// |v-u| -> 0. Stokes limit (Re -> 0): C_d -> 23.04 / Re, beta -> 3.7, so
//
//   F -> 0.96 * 3 pi mu d (v-u) eps^(-(1 + 3.7))
//
// i.e. 0.96 times Stokes drag for an isolated particle (4.8^2 / 24 = 0.96);
// the first correction is the factor (1 + (0.63 / 4.8) sqrt Re)^2. At
// Re = 0 exactly the force is zero, C_d is reported as +infinity and beta
// as its limit 3.7.
struct DragResult {
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  double reynolds_number = 0.0;
  double drag_coefficient = 0.0;  // C_d (+inf at Re = 0)
  double beta = 3.7;              // the void-fraction exponent
};

inline double di_felice_beta(double reynolds_number) {
  if (!(reynolds_number > 0.0)) return 3.7;  // limit Re -> 0 (log10 Re -> -inf)
  const double s = 1.5 - std::log10(reynolds_number);
  return 3.7 - 0.65 * std::exp(-0.5 * s * s);
}

inline double di_felice_drag_coefficient(double reynolds_number) {
  const double c = 0.63 + 4.8 / std::sqrt(reynolds_number);  // +inf at Re = 0
  return c * c;
}

// The parts of the drag that depend on the particle's radius only (and the
// fluid and void fraction, fixed in a run): 4.8 / sqrt(k) and pi R^2. The
// DEM computes them once per radius, not per particle-step.
struct DiFeliceRadiusTerms {
  double root_offset = 0.0;  // 4.8 / sqrt(k), k = rho eps 2R / mu
  double area = 0.0;         // pi R^2
};

inline DiFeliceRadiusTerms di_felice_radius_terms(double fluid_density, double fluid_viscosity,
                                                  double particle_radius_m, double void_fraction) {
  const double k = fluid_density * void_fraction * 2.0 * particle_radius_m / fluid_viscosity;
  return {4.8 / std::sqrt(k), std::numbers::pi * particle_radius_m * particle_radius_m};
}

// F = (1/2) rho |v-u| (v-u) C_d pi R^2 eps^-beta, written with
// |v-u| C_d = (0.63 sqrt|v-u| + 4.8 / sqrt(k))^2, k = rho eps 2R / mu, so it
// stays finite as |v-u| -> 0.
inline Eigen::Vector3d di_felice_drag_force(const FluidSample& fluid, const Eigen::Vector3d& relative,
                                            double speed, const DiFeliceRadiusTerms& terms, double void_fraction,
                                            double beta) {
  const double root = 0.63 * std::sqrt(speed) + terms.root_offset;
  const double speed_times_cd = root * root;  // |v-u| C_d, finite at |v-u| = 0
  const double porosity = void_fraction == 1.0 ? 1.0 : std::pow(void_fraction, -beta);
  return (0.5 * fluid.density * speed_times_cd * terms.area * porosity) * relative;
}

inline Eigen::Vector3d di_felice_drag_force(const FluidSample& fluid, const Eigen::Vector3d& relative,
                                            double speed, double particle_radius_m, double void_fraction,
                                            double beta) {
  return di_felice_drag_force(
      fluid, relative, speed,
      di_felice_radius_terms(fluid.density, fluid.viscosity, particle_radius_m, void_fraction), void_fraction, beta);
}

inline DragResult di_felice_drag(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                 double particle_radius_m, double void_fraction = 1.0) {
  DragResult out;
  const Eigen::Vector3d relative = fluid.velocity - particle_velocity;  // v - u
  const double speed = relative.norm();
  const double k = fluid.density * void_fraction * 2.0 * particle_radius_m / fluid.viscosity;
  out.reynolds_number = k * speed;
  out.beta = di_felice_beta(out.reynolds_number);
  out.drag_coefficient = di_felice_drag_coefficient(out.reynolds_number);
  out.force_n = di_felice_drag_force(fluid, relative, speed, particle_radius_m, void_fraction, out.beta);
  return out;
}

// The force alone, for the DEM's per-particle loop: with eps = 1 (a dilute
// suspension, the default) eps^-beta is 1, so beta's log10 and exp and the
// pow are skipped; they were most of a particle step's cost.
inline Eigen::Vector3d di_felice_drag_force(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                            const DiFeliceRadiusTerms& terms, double particle_radius_m,
                                            double void_fraction) {
  const Eigen::Vector3d relative = fluid.velocity - particle_velocity;
  const double speed = relative.norm();
  const double beta = void_fraction == 1.0
                          ? 0.0
                          : di_felice_beta(fluid.density * void_fraction * 2.0 * particle_radius_m / fluid.viscosity * speed);
  return di_felice_drag_force(fluid, relative, speed, terms, void_fraction, beta);
}

inline Eigen::Vector3d di_felice_drag_force(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                            double particle_radius_m, double void_fraction) {
  return di_felice_drag_force(fluid, particle_velocity,
                              di_felice_radius_terms(fluid.density, fluid.viscosity, particle_radius_m, void_fraction),
                              particle_radius_m, void_fraction);
}

// ---------------------------------------------------------------------------
// Gravity with buoyancy: (1 - rho_f / rho_p) m g. gravity_m_s2 is the
// vector g (the paper's frame: (0, -9.81, 0), y up, negative downwards).
// A particle denser than the melt gets a force along g (it sinks).
inline Eigen::Vector3d gravity_buoyancy_force(double particle_mass_kg, double particle_density_kg_m3,
                                              double fluid_density_kg_m3,
                                              const Eigen::Vector3d& gravity_m_s2) {
  return (1.0 - fluid_density_kg_m3 / particle_density_kg_m3) * particle_mass_kg * gravity_m_s2;
}

// ---------------------------------------------------------------------------
// Pressure gradient, Maxey-Riley form: (rho_f / rho_p) m Dv/Dt = rho_f V Dv/Dt,
// with Dv/Dt the fluid's material derivative at the particle (the paper's
// table writes it with the particle velocity; docs/physics.md fixes this form).
inline Eigen::Vector3d pressure_gradient_force(const FluidSample& fluid, double particle_mass_kg,
                                               double particle_density_kg_m3) {
  return (fluid.density / particle_density_kg_m3) * particle_mass_kg * fluid.material_derivative;
}

// ---------------------------------------------------------------------------
// Added mass (not in the paper's Table III; docs/physics.md section 4,
// "Added mass"): the fluid a sphere must push aside when it accelerates
// relative to the fluid,
//
//   F = C_A rho_f V (Dv/Dt - du/dt),   C_A = 1/2 (a sphere), V = m / rho_p.
//
// F depends on the particle's own acceleration du/dt, the unknown of the
// step. Evaluated explicitly (du/dt from the previous step) it is unstable
// once C_A rho_f / rho_p approaches 1 (a bubble-like particle) and lags by
// a step otherwise; the standard treatment moves -C_A rho_f V du/dt to the
// left-hand side:
//
//   (m + C_A rho_f V) du/dt = F_other + C_A rho_f V Dv/Dt
//
// so the integrator divides every translational force (contacts included:
// the fluid around a particle is accelerated whatever pushes it) by the
// effective mass added_mass_kg + m, and the fluid coupling adds the
// explicit part added_mass_force. Rotation is unaffected (a sphere
// spinning in place displaces no fluid).
inline constexpr double kAddedMassCoefficient = 0.5;  // C_A of a sphere

// C_A rho_f V, with V = m / rho_p as in the pressure-gradient force.
inline double added_mass_kg(double particle_mass_kg, double particle_density_kg_m3, double fluid_density_kg_m3) {
  return kAddedMassCoefficient * fluid_density_kg_m3 / particle_density_kg_m3 * particle_mass_kg;
}

// The explicit part C_A rho_f V Dv/Dt.
inline Eigen::Vector3d added_mass_force(const FluidSample& fluid, double particle_mass_kg,
                                        double particle_density_kg_m3) {
  return added_mass_kg(particle_mass_kg, particle_density_kg_m3, fluid.density) * fluid.material_derivative;
}

// ---------------------------------------------------------------------------
// Saffman shear lift, in the standard form (Saffman 1965, 1968 corrigendum;
// as used in DEM-CFD codes, e.g. Crowe et al., "Multiphase flows with
// droplets and particles"):
//
//   F = 1.61 d^2 (mu rho_f)^(1/2) |Omega|^(-1/2) ((v - u) x Omega)
//
// (Saffman's 6.46 a^2 with a = R_p = d/2 is 1.615 d^2; |F| = 1.61 d^2
// (mu rho_f)^(1/2) |Omega|^(1/2) |v - u| sin(angle)). Zero when Omega = 0
// (|F| ~ |Omega|^(1/2) -> 0). The paper's Table III could not be read
// here; docs/physics.md defers to it, and this is the form it cites (Saffman).
inline Eigen::Vector3d saffman_lift_force(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                          double particle_radius_m) {
  const double omega = fluid.vorticity.norm();
  if (!(omega > 0.0)) return Eigen::Vector3d::Zero();
  const double d = 2.0 * particle_radius_m;
  const Eigen::Vector3d relative = fluid.velocity - particle_velocity;  // v - u
  return (1.61 * d * d * std::sqrt(fluid.viscosity * fluid.density) / std::sqrt(omega)) *
         relative.cross(fluid.vorticity);
}

// ---------------------------------------------------------------------------
// Magnus (rotation) lift and torque, exactly as docs/physics.md writes them
// (paper Table III):
//
//   F = -(3/4) (rho_f / rho_p) m (w/2 - Omega) x (v - u)
//   T = 8 pi mu R_p^3 (w/2 - Omega)
//
// with w the particle angular velocity and Omega the fluid vorticity.
// Caution (not changed here, reported): the classical rotational drag on a
// sphere is T = 8 pi mu R_p^3 (Omega/2 - w), which opposes the particle's
// spin relative to the fluid; the form above has the opposite sign in w
// (for Omega = 0 it is +4 pi mu R_p^3 w, spinning a particle up: J dw/dt
// = T grows w with time constant (2/15) rho_p R_p^2 / mu ~ 9 us for the
// paper's particles), and its halving is on w instead of Omega. The
// classical forms are below (rotational_drag_torque,
// rubinow_keller_lift_force).
inline Eigen::Vector3d magnus_lift_force(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                         const Eigen::Vector3d& particle_angular_velocity,
                                         double particle_mass_kg, double particle_density_kg_m3) {
  const Eigen::Vector3d rotation = 0.5 * particle_angular_velocity - fluid.vorticity;  // w/2 - Omega
  const Eigen::Vector3d relative = fluid.velocity - particle_velocity;               // v - u
  return (-0.75 * fluid.density / particle_density_kg_m3 * particle_mass_kg) * rotation.cross(relative);
}

inline Eigen::Vector3d magnus_torque(const FluidSample& fluid, const Eigen::Vector3d& particle_angular_velocity,
                                     double particle_radius_m) {
  const double r3 = particle_radius_m * particle_radius_m * particle_radius_m;
  return (8.0 * std::numbers::pi * fluid.viscosity * r3) * (0.5 * particle_angular_velocity - fluid.vorticity);
}

// The classical forms the caution above refers to, for a caller that
// chooses them (relative spin s = Omega/2 - w, the fluid's local rotation
// rate minus the particle's):
//   rotational (Stokes) drag torque  T = 8 pi mu R_p^3 (Omega/2 - w)
//     (Happel & Brenner; opposes relative rotation, J dw/dt = T decays);
//   Rubinow-Keller lift  F = pi R_p^3 rho_f (w - Omega/2) x (u - v)
//     = (3/4)(rho_f/rho_p) m (Omega/2 - w) x (v - u)
//     (a sphere moving along +x with spin +z in fluid at rest is lifted
//     along +y).
// The coefficients of the two, per radius (the DEM computes them once).
inline double rotational_drag_coefficient(double fluid_viscosity, double particle_radius_m) {
  const double r3 = particle_radius_m * particle_radius_m * particle_radius_m;
  return 8.0 * std::numbers::pi * fluid_viscosity * r3;  // 8 pi mu R^3
}
inline double rubinow_keller_coefficient(double fluid_density, double particle_radius_m) {
  const double r3 = particle_radius_m * particle_radius_m * particle_radius_m;
  return std::numbers::pi * r3 * fluid_density;  // pi R^3 rho_f
}

inline Eigen::Vector3d rotational_drag_torque_from_coefficient(const FluidSample& fluid,
                                                               const Eigen::Vector3d& particle_angular_velocity,
                                                               double coefficient) {
  return coefficient * (0.5 * fluid.vorticity - particle_angular_velocity);
}
inline Eigen::Vector3d rotational_drag_torque(const FluidSample& fluid,
                                              const Eigen::Vector3d& particle_angular_velocity,
                                              double particle_radius_m) {
  return rotational_drag_torque_from_coefficient(fluid, particle_angular_velocity,
                                                 rotational_drag_coefficient(fluid.viscosity, particle_radius_m));
}

inline Eigen::Vector3d rubinow_keller_lift_from_coefficient(const FluidSample& fluid,
                                                            const Eigen::Vector3d& particle_velocity,
                                                            const Eigen::Vector3d& particle_angular_velocity,
                                                            double coefficient) {
  const Eigen::Vector3d spin = particle_angular_velocity - 0.5 * fluid.vorticity;  // w - Omega/2
  return coefficient * spin.cross(particle_velocity - fluid.velocity);
}
inline Eigen::Vector3d rubinow_keller_lift_force(const FluidSample& fluid, const Eigen::Vector3d& particle_velocity,
                                                 const Eigen::Vector3d& particle_angular_velocity,
                                                 double particle_radius_m) {
  return rubinow_keller_lift_from_coefficient(fluid, particle_velocity, particle_angular_velocity,
                                              rubinow_keller_coefficient(fluid.density, particle_radius_m));
}

}  // namespace sonodem::dem
