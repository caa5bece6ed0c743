// Runge-Kutta-Merson with step control for several independent systems at
// once, one per lane of a simd::Lanes vector: the bubble field's cells,
// eight at a time with AVX-512.
//
// Each lane is its own MersonIntegrator::advance (rk_merson.hpp) over
// tau in [0, duration]: its own tau, step, counts and last-rejected flag;
// one iteration makes a trial step in every lane and accepts, rejects and
// resizes each lane's step by the integrator's rules (merson_rules), with
// branches turned into selects. A lane's arithmetic is the scalar
// integrator's, operation for operation, except the powers (core/
// simd_math.hpp: libmvec's vector pow, within 1 ulp of the scalar one).
//
// Lanes finish at different iterations (a collapsing bubble takes
// thousands of sub-steps where its neighbours take one); the caller takes a
// finished lane's result and loads the next system into that lane
// (bubble_field.cpp), so the vector stays full however uneven the work.
// A lane's result depends only on its own system: nothing is shared
// between lanes.
#pragma once

#include <array>
#include <cstddef>
#include <limits>

#include "bubble/rk_merson.hpp"
#include "core/simd_math.hpp"

namespace sonodem {

template <std::size_t N>
struct MersonLanes {
  std::array<simd::Lanes, N> y;  // each lane's last accepted state
  simd::Lanes tau = 0.0;         // local time reached
  simd::Lanes step = 0.0;        // the next trial step (MersonIntegrator's h)
  simd::Lanes accepted = 0.0;    // counts this advance (exact as doubles below 2^53)
  simd::Lanes rejected = 0.0;
  simd::Mask last_rejected{false};
};

struct MersonLaneControl {
  double relative_tolerance;
  double min_step_s;
  double max_step_s;
  double max_step_count;  // accepted + rejected per lane and advance
  double duration;        // every lane integrates tau in [0, duration]
};

// What one iteration did, per lane.
struct MersonLaneIteration {
  simd::Mask accepted;        // took an accepted step (its on_accepted is due)
  simd::Mask finished;        // reached tau = duration with it
  simd::Mask count_exceeded;  // refused: accepted + rejected had reached max_step_count
  simd::Mask below_floor;     // rejected with the step already at min_step_s
  simd::Lanes trial_step;     // the step tried (for the messages of failures)
  simd::Lanes error;          // its error norm (infinite where not usable)
  simd::Mask usable;          // its trial was finite and admissible
};

// One controller iteration for the lanes in `active` (the others are left
// as they are). System: derivative(Lanes tau, const std::array<Lanes, N>&)
// -> std::array<Lanes, N>, admissible(const std::array<Lanes, N>&) -> Mask.
// A lane that exceeded its count or fell below the floor is the caller's to
// report; its state is then what MersonIntegrator's would be when it throws.
template <std::size_t N, class System>
MersonLaneIteration merson_lanes_iterate(const System& system, MersonLanes<N>& s,
                                         const simd::Mask& active, const MersonLaneControl& c,
                                         const OdeState<N>& scale) {
  using simd::Lanes;
  using simd::Mask;
  using simd::select;
  using Ops = LaneOps<Lanes>;
  MersonLaneIteration out;

  const Lanes remaining = c.duration - s.tau;
  const Mask lands_on_end = remaining <= s.step * (1.0 + merson_rules::kLandingSlack);
  const Lanes step = select(lands_on_end, remaining, s.step);
  out.trial_step = step;
  out.count_exceeded = active && (s.accepted + s.rejected >= c.max_step_count);
  const Mask live = active && !out.count_exceeded;

  auto derivative = [&system](const Lanes& tau, const std::array<Lanes, N>& y) {
    return system.derivative(tau, y);
  };
  const MersonTrial<N, Lanes> trial = merson_step<N>(derivative, s.tau, s.y, step);

  Lanes error = merson_rules::error_norm(s.y, trial, c.relative_tolerance, scale);
  Mask usable = Ops::isfinite(error) && system.admissible(trial.state);
  for (std::size_t i = 0; i < N; ++i) usable = usable && Ops::isfinite(trial.state[i]);
  error = select(usable, error, Lanes(std::numeric_limits<double>::infinity()));
  out.error = error;
  out.usable = usable;

  const Mask accept = live && (error <= 1.0);
  const Mask reject = live && !(error <= 1.0);
  const Lanes root = merson_rules::inverse_fifth_root(error);

  // Accepted: take the trial, grow the step (not right after a rejection;
  // a step cut to land on the end keeps the earlier proposal if larger).
  for (std::size_t i = 0; i < N; ++i) s.y[i] = select(accept, trial.state[i], s.y[i]);
  const Lanes reached = select(lands_on_end, Lanes(c.duration), s.tau + step);
  s.tau = select(accept, reached, s.tau);
  Lanes grown = step * merson_rules::growth_factor(error, root);
  grown = select(s.last_rejected, Ops::min(grown, step), grown);
  grown = select(lands_on_end, Ops::max(grown, s.step), grown);
  const Lanes step_after_accept =
      Ops::min(Ops::max(grown, Lanes(c.min_step_s)), Lanes(c.max_step_s));  // std::clamp

  // Rejected: shrink (hard after an unusable trial), unless at the floor.
  out.below_floor = reject && (step <= c.min_step_s);
  const Lanes factor =
      select(usable, merson_rules::shrink_factor(root), Lanes(merson_rules::kUnusableShrink));
  const Lanes step_after_reject = Ops::max(step * factor, Lanes(c.min_step_s));

  s.step = select(accept, step_after_accept,
                  select(reject && !out.below_floor, step_after_reject, s.step));
  s.accepted = select(accept, s.accepted + 1.0, s.accepted);
  s.rejected = select(reject, s.rejected + 1.0, s.rejected);
  s.last_rejected = (s.last_rejected && !accept) || reject;

  out.accepted = accept;
  out.finished = accept && !(s.tau < c.duration);
  return out;
}

}  // namespace sonodem
