// The acoustic wave solver of the crucible (docs/physics.md section 2):
//
//   dp/dt + rho c^2 div(v) = S      (S: bubble source rho c^2 dphi/dt, see SourceHook)
//   dv/dt + grad(p) / rho  = 0
//   div(v) = (1/r) d(r v_r)/dr + dv_z/dz
//
// plus, as the effect "nonlinear", the convective terms -v.grad(p) and
// -(v.grad)v on the right-hand sides.
//
// Grid (axisymmetric): N_r x N_z cells of dr = a / N_r, dz = H / N_z; the
// origin is on the axis at the free surface and z is negative downwards:
//   p    at cell centres  (r_i = (i + 1/2) dr, z_k = -H + (k + 1/2) dz),
//   v_r  on r-faces        (r = f dr,          z_k),   f = 0 .. N_r,
//   v_z  on z-faces        (r_i,  z = -H + kf dz),     kf = 0 .. N_z,
// so k = 0 is the bottom row and the free surface is the face kf = N_z.
// planar_z is the same with one column and no r-derivatives (a 1-D column
// of unit cross-section).
//
// Space: the staggered first-derivative stencils of order 2, 4, 6
// (staggered_stencil.hpp) in r and in z; the convective terms, a small
// correction, use 2nd-order centred differences and averages.
//
// Time: `time_scheme` "leapfrog" (default) or "rk4", both with a derived
// stability limit (stability.hpp). Why leapfrog is the default: the grid
// that resolves the geometry (a 2 cm tip, a 17.5 cm melt) puts hundreds of
// cells in a 26 cm wavelength at 17.7 kHz, so the Courant limit, not
// accuracy, sets dt and w dt ~ 1e-2 or less; leapfrog's 2nd-order phase
// error (w dt)^2 / 24 is then ~ 1e-6 per radian, it is exactly
// non-dissipative (energy bounded, not drifting), and it costs one operator
// evaluation per step against RK4's four for a limit only 1.41x larger.
// Measured (order 6, the paper's crucible at 0.5 mm, 120 x 350 cells, one
// core, -O3): leapfrog 3.2 ns per cell and step (315 M cell-steps/s), RK4
// 15.5 ns (64 M), so leapfrog covers ~3.5x more simulated time per second.
// RK4 is 4th order in time, for cases where time accuracy matters more than
// cost (and for the convergence test, where time error must not mask the
// spatial order). The paper's 4-point temporal stencil (Djambazov, Lai &
// Pericleous 2000) is not implemented.
// Leapfrog keeps p at t_n and v at t_n - dt/2; every public accessor shows
// velocities synchronised to time_s() (v^n = v^{n-1/2} - dt/(2 rho) grad p^n,
// computed on demand and cached).
//
// Boundaries (each a mirror, applied line by line: the r-derivatives along
// each row, the z-derivatives along each column):
//   - axis r = 0: v_r = 0; p even; q = r v_r odd in the mirror. q odd (not
//     the smooth even continuation) is what makes the discrete divergence
//     the exact negative adjoint of the discrete gradient in the
//     r-weighted energy inner product, so the semi-discrete energy below is
//     conserved exactly (no axis instability for leapfrog, whose stability
//     needs a purely imaginary spectrum). The price is accuracy: the first
//     cells next to the axis are only 1st-2nd order: for v_r ~ r the
//     divergence of cell 0 comes out 9% low (order 6), which shows as a
//     relative eigenfrequency error of ~ 3e-5 (N_r = 80) to 5e-4 (N_r = 20)
//     for the J0 modes and as v_r on the first face ~9% high; p on the
//     axis stays within 0.3% (a spherical pulse at 8 cells per sigma). The
//     even continuation would be ~ 5x more accurate but not conservative
//     (an energy-conserving high-order axis closure, SBP-style, would need
//     modified gradient weights there too).
//   - rigid side wall r = a and bottom z = -H: normal velocity 0, p even,
//     normal velocity (q in r) odd.
//   - free surface z = 0: p = 0 (p odd), v_z even.
//   - the sonotrode: a rigid body r < r_s, -d < z < 0 (its cells are not
//     fluid). Its side wall r = r_s (rows above the tip) is rigid: v_r = 0,
//     p even, q odd about r_s. Its tip z = -d, r < r_s, moves with
//     v_z = V(t) (acoustic_settings.hpp): v_z odd about V (ghost = 2V - v),
//     p even about the tip (the rigid-wall mirror; it neglects the
//     -rho dV/dt pressure gradient the moving face imposes, a local error
//     next to the tip).
//   - the corner (r_s, -d): because the body is a rectangle attached to the
//     axis and to the surface, every grid row and every grid column meets
//     the fluid in one interval with a boundary of known type at each end,
//     so the line-by-line mirror is well defined everywhere, also in the
//     corner: the body cells of the corner block hold the z-mirror (about
//     the tip) during the z-derivatives and the r-mirror (about r_s, in a
//     row buffer) during the r-derivatives. No stencil is lowered in
//     order. What limits accuracy there is the re-entrant corner itself
//     (p ~ rho^(2/3) near a 270-degree corner), not the stencil; the
//     mirrors keep the scheme exactly energy-conserving (with V = 0), so
//     the corner cannot go unstable.
//
// Energy (acoustic_energy_j): the discrete form of
//   E = sum over fluid cells [p^2 / (2 rho c^2) + rho |v|^2 / 2] dV,
//   dV = 2 pi r_i dr dz (planar_z: dz, energy per m^2),
// with |v|^2 of a cell = (r_f v_r(f)^2 + r_{f+1} v_r(f+1)^2) / (2 r_i)
// + (v_z(k)^2 + v_z(k+1)^2) / 2 (each cell owns half of each of its faces;
// the prescribed tip faces are boundary data and left out),
// which the semi-discrete system conserves exactly with lossless
// boundaries; leapfrog's E oscillates within O((w dt)^2) about a constant,
// RK4's decays by ~ (w dt)^6 / 72 per step.
//
// Bubble source protocol (SourceHook): step(hook) does
//   1. p_start = p (cell pressures at t_n, after the previous step's source);
//   2. the wave update alone, source-free, to t_n + dt: p holds p_end;
//   3. hook->add_source(s) with s.pressure_start_pa = p_start and
//      s.pressure_end_pa = p_end gathered over the fluid cells (compact, in
//      fluid_cells() order); the hook integrates each cell's bubble over
//      [t_n, t_n + dt] driven by p(t_n + tau) = p_start + (p_end - p_start)
//      tau / dt (tau local in [0, dt]) and writes
//      s.void_fraction_change[c] = phi_new - phi_old (zero on entry);
//   4. the solver adds p[fluid_cells[c]] += rho c^2 void_fraction_change[c]
//      and advances the time.
// This is BubbleField::advance(t, dt, p_start, p_end, dphi, threads) one to
// one. If the hook throws, step() restores the state of t_n (p and v) and
// rethrows, so the caller may retry (e.g. after set_time_step_s). The
// source enters by splitting (wave, then source): the time integral of
// rho c^2 dphi/dt over the step is exact, its placement is 1st order in dt.
// Callers may also change pressure() between steps (any other source).
//
// Layout: pressure(), velocity_r(), velocity_z() are contiguous arrays of
// one padded shape, (N_r + 1) columns x (N_z + 1 + 2 kMaxHalfWidth) rows
// (the rows include ghost rows); index them with cell(i, k),
// r_face(f, k), z_face(i, kf). Entries that are not fluid cells or faces
// (ghosts, the body, the unused column N_r of p) hold scratch values;
// fluid_mask() marks the fluid cells of pressure() and fluid_cells() lists
// them. The update is one tight, vectorisable loop per grid row, templated
// on the order (no virtual call, no branch per cell).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "acoustic/acoustic_settings.hpp"
#include "acoustic/stability.hpp"
#include "acoustic/staggered_stencil.hpp"

namespace sonodem::acoustic {

// What a SourceHook sees during one step (see the protocol above). Spans
// are valid only inside add_source; all have fluid_cells().size() entries.
struct StepSource {
  double start_time_s = 0;   // t_n
  double time_step_s = 0;    // dt
  double stiffness_pa = 0;   // rho c^2
  std::span<const double> pressure_start_pa;  // p at t_n, per fluid cell
  std::span<const double> pressure_end_pa;    // p at t_n + dt from the wave update alone
  std::span<double> void_fraction_change;     // out: phi(t_n + dt) - phi(t_n), zero on entry
};

class SourceHook {
 public:
  virtual ~SourceHook() = default;
  virtual void add_source(const StepSource& step) = 0;
};

struct ProbeValue {
  double pressure_pa = 0;
  double velocity_r_m_s = 0;
  double velocity_z_m_s = 0;
};

class AcousticSolver {
 public:
  // A field of (r, z) for set_state; an empty function means 0.
  using Field = std::function<double(double r_m, double z_m)>;

  // Validates the settings (std::invalid_argument naming the field, its
  // value and the valid range), including time_step_s against
  // max_stable_time_step_s (the message states the largest allowed step).
  // The fields start at rest (p = 0, v = 0) at t = 0.
  explicit AcousticSolver(const AcousticSettings& settings);

  // ---- time stepping ----------------------------------------------------
  // One step of time_step_s() (protocol above; hook may be null).
  void step(SourceHook* hook = nullptr);
  // `steps` source-free steps: the unit a benchmark times.
  void advance(std::int64_t steps);
  double time_s() const { return time_s_; }
  std::int64_t step_count() const { return step_count_; }
  double time_step_s() const { return dt_; }
  // Changes dt from now on (re-staggers leapfrog's velocity); the same
  // check as the constructor.
  void set_time_step_s(double dt_s);
  double max_stable_time_step_s() const { return max_stable_dt_; }
  const AcousticSettings& settings() const { return settings_; }

  // ---- grid ---------------------------------------------------------------
  int radial_cells() const { return nr_; }
  int axial_cells() const { return nz_; }
  double dr_m() const { return dr_; }
  double dz_m() const { return dz_; }
  double cell_r_m(int i) const { return planar_ ? 0.0 : (i + 0.5) * dr_; }
  double cell_z_m(int k) const { return -height_ + (k + 0.5) * dz_; }
  double face_r_m(int f) const { return f * dr_; }
  double face_z_m(int kf) const { return -height_ + kf * dz_; }
  // Volume of cell column i [m3] (planar_z: dz, per m^2).
  double cell_volume_m3(int i) const { return cell_volume_[i]; }
  // The sonotrode on the grid: N_s = r_s / dr columns, N_d = d / dz rows
  // (0, 0 when off), and the effective radius and depth.
  int sonotrode_columns() const { return ns_; }
  int sonotrode_rows() const { return nz_ - tip_; }
  double sonotrode_radius_m() const { return ns_ * dr_; }
  double sonotrode_depth_m() const { return (nz_ - tip_) * dz_; }
  // Tip velocity V(t) [m/s] (0 without a sonotrode).
  double tip_velocity_m_s(double t_s) const;

  std::size_t cell(int i, int k) const { return index(i, k); }      // 0 <= i < N_r, 0 <= k < N_z
  std::size_t r_face(int f, int k) const { return index(f, k); }    // 0 <= f <= N_r, 0 <= k < N_z
  std::size_t z_face(int i, int kf) const { return index(i, kf); }  // 0 <= i < N_r, 0 <= kf <= N_z
  std::pair<int, int> cell_ik(std::size_t cell_index) const;         // inverse of cell()
  bool is_fluid(int i, int k) const;
  std::span<const std::uint8_t> fluid_mask() const { return fluid_mask_; }  // per pressure() entry
  std::span<const int> fluid_cells() const { return fluid_cells_; }         // increasing indices
  // (r, z) inside the fluid (the body's surface counts as fluid)?
  bool contains(double r_m, double z_m) const;

  // ---- fields (all at time_s()) -----------------------------------------
  // Threads: the leapfrog velocities at time_s() are computed on first use
  // after a step and cached (velocity_r/z, probe, acoustic_energy_j), so
  // those const calls write the cache once. To read from several threads,
  // call synchronise_velocities() first on one thread; later const calls
  // until the next step or pressure() write are then pure reads.
  std::span<const double> pressure() const { return p_; }
  std::span<double> pressure();  // writable: sources between steps
  std::span<const double> velocity_r() const;
  std::span<const double> velocity_z() const;

  // Sets p, v_r, v_z at the cell centres / faces from the functions, at
  // the current time (the walls keep v_n = 0, the tip V(t)); leapfrog's
  // half-step velocity is derived from them.
  void set_state(const Field& p, const Field& v_r = {}, const Field& v_z = {});

  void synchronise_velocities() const { ensure_synchronised(); }

  double acoustic_energy_j() const;
  // Every fluid cell's p and every fluid face's v finite? (A stage checks
  // this every so often and stops with a clear error instead of writing NaN.)
  bool all_finite() const;
  // Bilinear interpolation of p, v_r, v_z at (r, z) with the boundary
  // mirrors (p = 0 at the free surface, v_n = 0 at walls); (r, z) must be
  // inside the fluid (std::invalid_argument otherwise). planar_z ignores r.
  ProbeValue probe(double r_m, double z_m) const;

 private:
  static constexpr int kGhost = kMaxHalfWidth;

  std::size_t index(int i, int k) const { return std::size_t(k + kGhost) * stride_ + i; }
  int first_cell(int k) const { return k >= tip_ ? ns_ : 0; }   // first fluid cell (and wall face) of row k

  void validate_and_build();
  void check_time_step(double dt_s) const;
  void ensure_synchronised() const;
  void stagger_velocity_from_synchronised();  // leapfrog: v^{n-1/2} from v^n

  template <int Order> void step_leapfrog();
  template <int Order> void step_rk4();
  template <int Order> void step_order();
  template <int Order> void kick_velocity(const double* p, double* vr, double* vz, double scale) const;

  // Kernels (acoustic_solver.cpp): the rate -grad(p)/rho of every fluid
  // face (scale = -1/(rho dr), -1/(rho dz)) or -rho c^2 div(v) of every
  // fluid cell (scale = -rho c^2/dr, -rho c^2/dz), handed to an output
  // policy out(index, rate) that updates the state in place (leapfrog) or
  // accumulates the Runge-Kutta stages, so no rate array is stored.
  template <int Order, bool Radial, class OutR, class OutZ>
  void gradient_kernel(const double* p, double scale_r, double scale_z, const OutR& out_r, const OutZ& out_z) const;
  template <int Order, bool Radial, class Out>
  void divergence_kernel(const double* vr, const double* vz, double scale_r, double scale_z, const Out& out) const;
  template <bool Radial>
  void convective_kernel(const double* p, const double* vr, const double* vz, double* out_p, double* out_vr,
                         double* out_vz, bool velocity_terms, bool pressure_terms) const;
  void fill_pressure_ghosts(double* p) const;
  void fill_velocity_z_ghosts(double* vz, double tip_velocity) const;
  void fill_velocity_r_ghosts(double* vr) const;  // z-mirrors of v_r (convective terms only)
  void add_scaled_fluid_faces(double* v_r, double* v_z, const double* a_r, const double* a_z, double s) const;
  void add_scaled_fluid_cells(double* p, const double* a, double s) const;

  double mirrored_pressure(int i, int k) const;
  double mirrored_velocity_r(const std::vector<double>& vr, int f, int k) const;
  double mirrored_velocity_z(const std::vector<double>& vz, int i, int kf) const;

  AcousticSettings settings_;
  bool planar_ = false;
  int order_ = 6;
  int nr_ = 0, nz_ = 0;
  int ns_ = 0;    // sonotrode columns: cells i < ns_ of rows k >= tip_ are the body
  int tip_ = 0;   // the tip face kf (N_z - N_d); N_z without a sonotrode
  int stride_ = 0;
  int rows_ = 0;
  double dr_ = 0, dz_ = 0, height_ = 0, radius_ = 0;
  double rho_ = 0, stiffness_ = 0;
  double dt_ = 0, max_stable_dt_ = 0;
  double time_s_ = 0;
  std::int64_t step_count_ = 0;

  std::vector<double> r_face_;      // f dr, f = 0 .. N_r
  std::vector<double> inv_r_cell_;  // 1 / r_i
  std::vector<double> cell_volume_;
  std::vector<std::uint8_t> fluid_mask_;
  std::vector<int> fluid_cells_;

  // State: p at t_n; v at t_n (rk4) or t_n - dt/2 (leapfrog).
  std::vector<double> p_, vr_, vz_;
  // Leapfrog: velocities synchronised to t_n, computed on demand.
  mutable std::vector<double> sync_vr_, sync_vz_, sync_p_scratch_;
  mutable std::int64_t sync_step_ = -1;
  // RK4 work arrays: two stage states (ping-pong) and the accumulator.
  std::vector<double> s_p_, s_vr_, s_vz_, t_p_, t_vr_, t_vz_, a_p_, a_vr_, a_vz_;
  // Convective-term scratch.
  mutable std::vector<double> n_p_, n_vr_, n_vz_;
  // Source protocol and rollback.
  std::vector<double> save_p_, save_vr_, save_vz_, gather_start_, gather_end_, dphi_;
  // One row with kMaxHalfWidth ghosts each side, for the r-direction mirrors.
  mutable std::vector<double> row_a_, row_b_, row_c_;
};

}  // namespace sonodem::acoustic
