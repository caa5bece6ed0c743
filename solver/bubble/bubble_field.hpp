// The bubble field: one representative bubble per acoustic cell
// (docs/physics.md section 3), the bubbly-liquid half of the wave-bubble coupling.
//
// Each cell c holds a bubble population of number density n0[c] (0 = no
// bubbles) and equilibrium radius R0 (the scene's, one for all cells). Its
// representative bubble has the state (R, dR/dt) and the void fraction
//   phi = 4/3 pi n0 R^3.
// advance() integrates every bubble cell over one acoustic step [t, t + dt]
// with the wall equation of the chosen model (bubble_models.hpp), driven by
// the cell's acoustic pressure interpolated linearly in time between its
// values at the start and at the end of the step (docs/physics.md's "two time
// scales": many bubble sub-steps inside one acoustic step), and returns the
// change of phi over the step, which the wave solver turns into its source.
//
// Drive convention: the cell pressure p is the acoustic pressure of the wave
// solver and enters p_s = p_b + p_v - 2 sigma / R - 4 mu R' / R - p_0 -
// p_inf - p exactly like the prescribed p(t) of a single-bubble scene; p_inf
// (the static extra pressure) is 0 in the field. At R = R0, R' = 0, p = 0 a
// bubble is at rest.
//
// Numerics: adaptive Runge-Kutta-Merson (rk_merson.hpp) per cell, in a LOCAL
// time tau in [0, dt] that restarts every acoustic step, so that sub-steps
// of 1e-18 s near a collapse survive while t ~ 1e-4 s. Each cell keeps its
// step size from one acoustic step to the next (warm start). The model is
// chosen once per call (a template), never per cell or per sub-step.
//
// Vectors and threads: the cells are integrated simd::kWidth at a time
// (eight with AVX-512), one per lane, each lane with its own adaptive step
// (bubble/merson_lanes.hpp); a finished lane takes the next cell. Threads
// (at most one per 64 bubble cells: fewer are not worth a thread) each
// take their own contiguous share of the cells first and then what is
// left of the others' (bubble_field.cpp says why). A cell's result depends only on its own
// state and pressures, not on its lane, neighbours or thread, so results
// are bit-identical for any thread count. The gas law's power is libmvec's
// vector pow (core/simd_math.hpp), within 1 ulp of std::pow: the field's
// results differ from a scalar integration of the same equations by
// round-off, which a violent collapse amplifies as it does any rounding.
//
// Failure: when a cell's step would have to fall below min_step_s, a cell
// needs more than max_substeps_per_cell_step sub-steps (accepted + rejected)
// in one acoustic step, or a bubble cell's pressure is not finite, advance()
// throws SolverError naming the cell (the lowest-index failing cell, for
// any thread count), R, dR/dt and the simulated time. The field's state is
// then left as it was at t (every cell's R, dR/dt, step, phi, and the
// sub-step count), so the caller may retry with a smaller acoustic step or
// other settings; only dphi's contents are unspecified. One exception: the
// validity record (max_wall_mach, first time out of validity) of the
// reported cell includes what its failed attempt saw, since a failing
// collapse has usually just left the model's range, and a result must say
// so. No state of the field is ever NaN.
//
// Validity: RP is trustworthy only while |R'|/c < 0.1, KM to about 0.3
// (validity_mach_limit). Per cell the largest |R'|/c over every accepted
// sub-step is kept, and whether and when (first time) it passed the limit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "bubble/bubble_models.hpp"
#include "bubble/bubble_parameters.hpp"
#include "core/thread_pool.hpp"

namespace sonodem {

struct BubbleFieldSettings {
  BubbleModel model;
  BubbleParameters bubble;                  // R0, melt constants, p_g0 (make_bubble_parameters)
  double relative_tolerance;                // Merson, per component: |E| <= rtol (|y| + scale)
  double min_step_s;                        // step floor: below it the cell fails
  double max_step_s;                        // step ceiling
  std::int64_t max_substeps_per_cell_step;  // accepted + rejected, per cell and acoustic step
  // rho c^2 of the melt when the field feeds a wave solver (0: none). The
  // cell's own pressure answer to its bubbles' volume change,
  // rho c^2 (phi(R) - phi(R at the step start)), is added to the drive
  // inside the sub-steps: the same source the solver applies at the end of
  // the step, but felt by the bubble as it happens. Applied only after the
  // step (explicit splitting), a collapsing bubble's huge dphi overshoots
  // the cell pressure by orders of magnitude and the coupled field blows up
  // at MPa drives; integrated with the bubble, the local coupling is as
  // stable as the bubble ODE itself.
  double local_feedback_stiffness_pa = 0.0;
};

class BubbleField {
 public:
  // number_density_per_m3: n0 per cell [1/m3], finite and >= 0 (0 = no
  // bubbles in that cell; such a cell costs nothing). Every bubble starts at
  // rest at R0. Throws std::invalid_argument for settings that cannot work
  // (rtol <= 0, not 0 < min_step_s <= max_step_s, max_substeps < 1, a bubble
  // without stable equilibrium) or a negative / non-finite n0.
  BubbleField(const BubbleFieldSettings& settings, std::vector<double> number_density_per_m3);

  std::size_t size() const;

  // Integrates every bubble cell from t_s to t_s + dt_s with the driving
  // pressure p(t_s + tau) = p_start[c] + (p_end[c] - p_start[c]) tau / dt_s,
  // tau in [0, dt_s] local (the cell's acoustic pressure at the start and end
  // of the acoustic step, before the bubble source). Writes
  // dphi[c] = phi(t_s + dt_s) - phi(t_s) (exactly 0 for cells without
  // bubbles). Spans must have size() elements (std::invalid_argument
  // otherwise, also for dt_s < 0 or non-finite); dt_s = 0 is a no-op with
  // dphi = 0. threads < 1 counts as 1; at most one thread per bubble cell
  // is used. Throws SolverError as described above.
  void advance(double t_s, double dt_s, std::span<const double> p_start,
               std::span<const double> p_end, std::span<double> dphi, int threads);
  // The same on a run's pool (its size is the thread count): no thread is
  // started per call. The int form starts its threads for the one call.
  void advance(double t_s, double dt_s, std::span<const double> p_start,
               std::span<const double> p_end, std::span<double> dphi, ThreadPool& pool);

  std::span<const double> radius() const;          // R [m] per cell (R0 where n0 = 0)
  std::span<const double> wall_velocity() const;   // dR/dt [m/s] per cell
  // Per cell, the mean of d2R/dt2 over the last acoustic step that advance()
  // took (dt > 0; 0 before the first and where n0 = 0) [m/s2]:
  //   (1/dt) integral_t^{t+dt} R'' dtau = (R'(t + dt) - R'(t)) / dt,
  // from the integrator's own start and end states of the step. Why the
  // state difference and not a separate sum of the sub-steps' R'': Merson's
  // update of the R' component, R'+ = R' + h (f1/6 + 2 f4/3 + f5/6), IS the
  // quadrature of the R'' it evaluated on that sub-step, so the sum over
  // the accepted sub-steps and the state difference are the same number in
  // exact arithmetic; summed separately they would drift apart by rounding
  // over the ~1e6 sub-steps of a collapse, and the state difference is the
  // one that agrees with wall_velocity() (what the trace records):
  // wall_velocity before + mean * dt = wall_velocity after, to rounding.
  // Why the step mean and not d2R/dt2 at the step's end: a collapse's R''
  // spike lasts a few ns inside a 60 ns acoustic step, so a point value
  // aliases it (huge or tiny by the chance of where the step ends), while
  // the mean carries exactly the velocity change, i.e. the impulse that the
  // pressure-gradient force on a particle integrates over the step.
  std::span<const double> step_mean_wall_acceleration() const;
  std::span<const double> void_fraction() const;   // phi = 4/3 pi n0 R^3 per cell
  double bubble_pressure(std::size_t cell) const;  // gas pressure p_b [Pa] of the cell's bubble

  // Validity: per cell the largest |dR/dt|/c over every accepted sub-step
  // so far (0 where n0 = 0); the number of cells where it exceeded the
  // model's limit (0.1 RP, 0.3 KM); the earliest simulated time at which any
  // cell first did (NaN while none has). After a SolverError the reported
  // cell's record includes its failed attempt (see above).
  std::span<const double> max_wall_mach() const;
  std::size_t cells_out_of_validity() const;
  double first_out_of_validity_time_s() const;

  std::int64_t substeps() const;  // total accepted sub-steps over all cells and calls (cost)

 private:
  template <BubbleModel Model>
  void advance_model(double t_s, double dt_s, std::span<const double> p_start,
                     std::span<const double> p_end, std::span<double> dphi, int threads, ThreadPool* pool);
  void advance_checked(double t_s, double dt_s, std::span<const double> p_start,
                       std::span<const double> p_end, std::span<double> dphi, int threads, ThreadPool* pool);

  // One cell's per-cell quantities, double-buffered: advance() writes the
  // "next" set and swaps it in only when every cell succeeded.
  struct CellArrays {
    std::vector<double> radius;
    std::vector<double> wall_velocity;
    std::vector<double> step_mean_wall_acceleration;  // over the last acoustic step
    std::vector<double> step_s;  // the controller's next step (warm start)
    std::vector<double> void_fraction;
    std::vector<double> max_wall_mach;
    std::vector<double> first_invalid_time_s;  // NaN while valid
  };

  BubbleFieldSettings settings_;
  std::vector<double> number_density_;
  std::vector<std::size_t> bubble_cells_;  // indices with n0 > 0, increasing
  CellArrays state_;
  CellArrays next_;
  double natural_angular_frequency_ = 0.0;
  std::int64_t substeps_ = 0;
  std::size_t cells_out_of_validity_ = 0;
  double first_out_of_validity_time_s_;  // NaN while every cell is valid
};

}  // namespace sonodem
