// Plain settings of the acoustic wave solver (acoustic_solver.hpp): the
// crucible, its grid, the sonotrode, the medium and the numerics. The scene
// layer fills this from scene.crucible / scene.sonotrode /
// numerics.acoustic; the solver validates it (std::invalid_argument naming
// the field, its value and the valid range).
#pragma once

#include <string>
#include <string_view>

namespace sonodem::acoustic {

// How the semi-discrete system is advanced in time. Both are explicit and
// non-dissipative or nearly so; see stability.hpp for their limits and
// acoustic_solver.hpp for why leapfrog is the default.
enum class TimeScheme {
  leapfrog,  // staggered leapfrog (p at t_n, v at t_n - dt/2): 2nd order, exactly non-dissipative
  rk4,       // classical Runge-Kutta on the semi-discrete system: 4th order, dissipates ~ (w dt)^6 / 72 per step
};

// "leapfrog" | "rk4"; anything else throws std::invalid_argument listing both.
TimeScheme parse_time_scheme(std::string_view keyword);
std::string_view time_scheme_name(TimeScheme scheme);

enum class Geometry {
  axisymmetric,  // the (r, z) cross-section of a cylindrical crucible (docs/physics.md section 1)
  planar_z,      // 1-D along z only (a column of unit cross-section), for verification
};

struct Medium {
  double density_kg_m3 = 2375.0;    // rho
  double sound_speed_m_s = 4600.0;  // c; the stiffness is rho c^2 (docs/physics.md: not Table IV's K)
};

// An axial rigid body of radius r_s from the free surface down to z = -d;
// its tip face (z = -d, r < r_s) vibrates with
//   v_z = A w cos(w t + phase) * ramp(t),  w = 2 pi f,
// ramp = (1 - cos(pi t / T_r)) / 2 for t < T_r = ramp_periods / f, else 1.
// z points up: V > 0 moves the tip up, out of the melt, so the wave it
// sends down starts as p = -rho c V (rarefaction). phase_rad = -pi/2 gives
// V = A w sin(w t), a start without a velocity jump.
// r_s and d are rounded to the nearest cell face (the effective values are
// AcousticSolver::sonotrode_radius_m() / sonotrode_depth_m()).
// tip_radius_m = 0: no sonotrode, a closed crucible.
struct SonotrodeSettings {
  double tip_radius_m = 0.0;
  double immersion_depth_m = 0.0;
  double amplitude_m = 0.0;   // A, displacement amplitude (half of peak-to-peak)
  double frequency_hz = 17.7e3;
  double phase_rad = 0.0;
  double ramp_periods = 0.0;  // 0: full amplitude from t = 0 (an impulsive start)
};

struct AcousticSettings {
  Geometry geometry = Geometry::axisymmetric;
  double radius_m = 0.06;    // crucible radius a (ignored for planar_z)
  double height_m = 0.175;   // liquid height H: the fluid is -H <= z <= 0
  int radial_cells = 60;     // N_r, dr = a / N_r (ignored for planar_z, which has one column)
  int axial_cells = 175;     // N_z, dz = H / N_z
  int order = 6;             // spatial order: 2, 4 or 6
  TimeScheme time_scheme = TimeScheme::leapfrog;
  double time_step_s = 0.0;  // required: 0 < dt <= max_stable_time_step_s(settings)
  bool nonlinear = false;    // the convective terms v.grad(p) and (v.grad)v (effect "nonlinear")
  Medium medium;
  SonotrodeSettings sonotrode;
  // Testing only: false lets a solver be built above its stability limit,
  // so a test can show that the limit is real (the run then blows up).
  bool check_stability = true;
};

// The paper's crucible (docs/physics.md section 1: a = 6 cm, H = 17.5 cm, liquid
// Al) on a grid of about cell_size_m (N = round(length / cell_size)), with
// the 20 mm sonotrode tip immersed 2 cm at 17.7 kHz and 5 um amplitude, and
// time_step_s = courant_fraction x the scheme's limit. Meant for benchmarks
// and examples; a scene builds its own settings.
AcousticSettings paper_crucible_settings(double cell_size_m = 0.5e-3, int order = 6,
                                         TimeScheme scheme = TimeScheme::leapfrog,
                                         double courant_fraction = 0.9);

}  // namespace sonodem::acoustic
