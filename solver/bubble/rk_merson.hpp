// Runge-Kutta-Merson: the explicit 4th-order, 5-stage method with an
// embedded error estimate that the published model uses for its bubbles,
// and an adaptive step controller around it.
//
//   k1 = h f(t,        y)
//   k2 = h f(t + h/3,  y + k1/3)
//   k3 = h f(t + h/3,  y + k1/6 + k2/6)
//   k4 = h f(t + h/2,  y + k1/8 + 3 k3/8)
//   k5 = h f(t + h,    y + k1/2 - 3 k3/2 + 2 k4)
//   y+ = y + k1/6 + 2 k4/3 + k5/6                  (4th order)
//   E  = (2 k1 - 9 k3 + 8 k4 - k5) / 30            (local error estimate)
//
// Step control is error per step: component i is accepted when
// |E_i| <= rtol (|y_i| + scale_i), with one tolerance knob and a natural
// scale per component (for a bubble: R0 and R0 w0). Merson's estimate is
// O(h^5) for linear problems, so the step is adapted with the exponent 1/5;
// the global error then falls about as rtol^(4/5).
//
// Time is LOCAL: advance() integrates from tau = 0 to tau = duration, and
// the caller adds its own time origin when it evaluates a drive. Near a
// bubble collapse the step falls to ~1e-18 s while the simulated time is
// ~1e-4 s; a global time t + h would lose the step in rounding (docs/physics.md
// section 3), a local time restarted every output interval keeps it.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/lane_ops.hpp"
#include "core/solver_error.hpp"

namespace sonodem {

template <std::size_t N>
using OdeState = std::array<double, N>;

// An ODE system y' = f(tau, y) for the adaptive integrator. admissible()
// says whether a state is physically meaningful (a bubble radius must be
// positive); a trial step that leaves the admissible set is rejected.
template <class System, std::size_t N>
concept MersonSystem = requires(const System& s, double tau, const OdeState<N>& y) {
  { s.derivative(tau, y) } -> std::same_as<OdeState<N>>;
  { s.admissible(y) } -> std::convertible_to<bool>;
};

template <std::size_t N, class T = double>
struct MersonTrial {
  std::array<T, N> state;           // y+ (4th order)
  std::array<T, N> error_estimate;  // E
};

// One fixed Merson step of size h from (tau, y). derivative(tau, y) returns
// dy/dtau. T is double, or simd::Lanes for several independent systems at
// once (the bubble field): the same operations either way. Exposed for
// tests of the method's order.
template <std::size_t N, class Derivative, class T>
MersonTrial<N, T> merson_step(const Derivative& derivative, T tau, const std::array<T, N>& y, T h) {
  using State = std::array<T, N>;
  auto scaled = [h](const State& dy) {
    State k;
    for (std::size_t i = 0; i < N; ++i) k[i] = h * dy[i];
    return k;
  };
  State stage;
  const State k1 = scaled(derivative(tau, y));
  for (std::size_t i = 0; i < N; ++i) stage[i] = y[i] + k1[i] / 3.0;
  const State k2 = scaled(derivative(tau + h / 3.0, stage));
  for (std::size_t i = 0; i < N; ++i) stage[i] = y[i] + (k1[i] + k2[i]) / 6.0;
  const State k3 = scaled(derivative(tau + h / 3.0, stage));
  for (std::size_t i = 0; i < N; ++i) stage[i] = y[i] + 0.125 * k1[i] + 0.375 * k3[i];
  const State k4 = scaled(derivative(tau + 0.5 * h, stage));
  for (std::size_t i = 0; i < N; ++i) stage[i] = y[i] + 0.5 * k1[i] - 1.5 * k3[i] + 2.0 * k4[i];
  const State k5 = scaled(derivative(tau + h, stage));

  MersonTrial<N, T> trial;
  for (std::size_t i = 0; i < N; ++i) {
    trial.state[i] = y[i] + k1[i] / 6.0 + 2.0 * k4[i] / 3.0 + k5[i] / 6.0;
    trial.error_estimate[i] = (2.0 * k1[i] - 9.0 * k3[i] + 8.0 * k4[i] - k5[i]) / 30.0;
  }
  return trial;
}

// The step controller's rules, shared by MersonIntegrator (one system) and
// the bubble field's lanes (bubble/bubble_field.cpp), so both accept,
// reject and resize a step by the same arithmetic.
namespace merson_rules {

inline constexpr double kSafety = 0.9;
inline constexpr double kMaxGrowth = 5.0;
inline constexpr double kMaxShrink = 0.2;
// A last step within this fraction of h of the end is cut to land on it.
inline constexpr double kLandingSlack = 1e-6;
// Shrink factor after a non-finite or inadmissible trial.
inline constexpr double kUnusableShrink = 0.25;

// max_i |E_i| / (rtol (max(|y_i|, |y+_i|) + scale_i)); NaN where any E_i is
// not finite (a max would drop it).
template <std::size_t N, class T>
T error_norm(const std::array<T, N>& y, const MersonTrial<N, T>& trial, double relative_tolerance,
             const OdeState<N>& scale) {
  using Ops = LaneOps<T>;
  T worst = 0.0;
  for (std::size_t i = 0; i < N; ++i) {
    const T magnitude = Ops::max(Ops::abs(y[i]), Ops::abs(trial.state[i]));
    const T allowed = relative_tolerance * (magnitude + scale[i]);
    worst = Ops::max(worst, Ops::abs(trial.error_estimate[i]) / allowed);
  }
  for (std::size_t i = 0; i < N; ++i) {
    worst = Ops::select(Ops::isfinite(trial.error_estimate[i]), worst,
                        T(std::numeric_limits<double>::quiet_NaN()));
  }
  return worst;
}

// error^(-1/5), the one power both factors below need.
template <class T>
T inverse_fifth_root(T error) {
  return LaneOps<T>::pow(error, -0.2);
}
// After an accepted step: min(5, 0.9 error^(-1/5)), 5 for a zero error.
template <class T>
T growth_factor(T error, T inverse_fifth_root_of_error) {
  using Ops = LaneOps<T>;
  return Ops::select(error <= 0.0, T(kMaxGrowth),
                     Ops::min(T(kMaxGrowth), kSafety * inverse_fifth_root_of_error));
}
// After a rejected (usable) step: max(0.2, 0.9 error^(-1/5)).
template <class T>
T shrink_factor(T inverse_fifth_root_of_error) {
  return LaneOps<T>::max(T(kMaxShrink), kSafety * inverse_fifth_root_of_error);
}

}  // namespace merson_rules

// How a component is named in error messages, e.g. {"R", "m"}.
struct ComponentLabel {
  const char* name;
  const char* unit;
};

// "R = 1.000000e-05 m, dR/dt = 0.000000e+00 m/s": a state in error messages.
template <std::size_t N>
std::string describe_state(const OdeState<N>& y, const std::array<ComponentLabel, N>& labels) {
  std::string text;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) text += ", ";
    text += fmt::format("{} = {:.6e} {}", labels[i].name, y[i], labels[i].unit);
  }
  return text;
}

// The message of a step that would have to fall below the floor.
inline std::string step_floor_message(double min_step_s, double time_s, const std::string& state,
                                      double trial_step_s, bool usable, double error) {
  return fmt::format(
      "Runge-Kutta-Merson: the step would have to fall below "
      "min_step_s = {:.3e} s at t = {:.9e} s ({}; last trial step {:.3e} s, "
      "{}); the solution changes too fast for this step floor (or "
      "min_step_s is set too high)",
      min_step_s, time_s, state, trial_step_s,
      usable ? fmt::format("error {:.3g} x tolerance", error)
             : std::string("trial state non-finite or inadmissible"));
}

struct MersonSettings {
  double relative_tolerance = 1e-8;
  double initial_step_s = 1e-10;
  double min_step_s = 1e-22;  // the controller may not go below this
  double max_step_s = 1e-7;
  std::int64_t max_step_count = 2'000'000'000;  // accepted + rejected, whole run
};

struct MersonStatistics {
  std::int64_t accepted = 0;
  std::int64_t rejected = 0;
  double smallest_accepted_step_s = std::numeric_limits<double>::infinity();
};

enum class AdvanceOutcome { kCompleted, kStopped };

template <std::size_t N>
class MersonIntegrator {
 public:
  // scale: the natural magnitude of each component (never zero), so that a
  // component passing through zero keeps a meaningful absolute tolerance.
  MersonIntegrator(const MersonSettings& settings, const OdeState<N>& scale,
                   const std::array<ComponentLabel, N>& labels)
      : settings_(settings), scale_(scale), labels_(labels) {
    if (!(settings.relative_tolerance > 0.0) || !(settings.min_step_s > 0.0) ||
        !(settings.max_step_s >= settings.min_step_s) || !(settings.initial_step_s > 0.0)) {
      throw std::invalid_argument(
          "Runge-Kutta-Merson: need relative_tolerance > 0, initial_step_s > 0 and "
          "0 < min_step_s <= max_step_s");
    }
    for (double s : scale) {
      if (!(s > 0.0) || !std::isfinite(s)) {
        throw std::invalid_argument("Runge-Kutta-Merson: every component scale must be > 0");
      }
    }
    next_step_ = std::clamp(settings.initial_step_s, settings.min_step_s, settings.max_step_s);
  }

  // Integrates y from tau = 0 to tau = duration (the last step is cut to land
  // exactly on duration). time_origin_s is only used to report the
  // simulated time in errors. After every accepted step it calls
  // on_accepted(tau, y); returning false stops at once (kStopped), with y the
  // last accepted state. The step size carries over to the next call.
  // Throws SolverError when the step would have to fall below min_step_s or
  // the run exceeds max_step_count.
  template <class System, class OnAccepted>
  requires MersonSystem<System, N> AdvanceOutcome advance(const System& system, OdeState<N>& y,
                                                          double duration, double time_origin_s,
                                                          OnAccepted&& on_accepted) {
    auto derivative = [&system](double tau, const OdeState<N>& state) {
      return system.derivative(tau, state);
    };
    double tau = 0.0;
    double h = next_step_;
    bool last_rejected = false;
    while (tau < duration) {
      const double remaining = duration - tau;
      // Cut the last step to land on duration; absorb a sliver (< 1e-6 h)
      // rather than leave it for a needless extra step.
      const bool lands_on_end = remaining <= h * (1.0 + merson_rules::kLandingSlack);
      const double step = lands_on_end ? remaining : h;

      if (stats_.accepted + stats_.rejected >= settings_.max_step_count) {
        throw SolverError(fmt::format("Runge-Kutta-Merson: exceeded max_step_count = {} (accepted + "
                                      "rejected) at t = {:.9e} s ({}); raise numerics.bubble.max_step_count or "
                                      "shorten the run",
                                      settings_.max_step_count, time_origin_s + tau, describe_state(y, labels_)),
                          time_origin_s + tau);
      }
      const MersonTrial<N> trial = merson_step<N>(derivative, tau, y, step);

      double error = merson_rules::error_norm(y, trial, settings_.relative_tolerance, scale_);
      const bool usable =
          std::isfinite(error) && all_finite(trial.state) && system.admissible(trial.state);
      if (!usable) error = std::numeric_limits<double>::infinity();

      if (error <= 1.0) {
        y = trial.state;
        tau = lands_on_end ? duration : tau + step;
        ++stats_.accepted;
        stats_.smallest_accepted_step_s = std::min(stats_.smallest_accepted_step_s, step);
        double grown = step * merson_rules::growth_factor(error, merson_rules::inverse_fifth_root(error));
        if (last_rejected) grown = std::min(grown, step);  // do not grow right after a failure
        // A step cut to land on the end says little about the step the
        // solution allows: keep the earlier proposal if it was larger.
        if (lands_on_end) grown = std::max(grown, h);
        h = std::clamp(grown, settings_.min_step_s, settings_.max_step_s);
        last_rejected = false;
        if (!on_accepted(tau, y)) {
          next_step_ = h;
          return AdvanceOutcome::kStopped;
        }
      } else {
        ++stats_.rejected;
        if (step <= settings_.min_step_s) {
          throw SolverError(step_floor_message(settings_.min_step_s, time_origin_s + tau,
                                               describe_state(y, labels_), step, usable, error),
                            time_origin_s + tau);
        }
        // A non-finite or inadmissible trial says nothing about the error's
        // size: shrink hard.
        const double factor = usable
                                  ? merson_rules::shrink_factor(merson_rules::inverse_fifth_root(error))
                                  : merson_rules::kUnusableShrink;
        h = std::max(step * factor, settings_.min_step_s);
        last_rejected = true;
      }
    }
    next_step_ = h;
    return AdvanceOutcome::kCompleted;
  }

  const MersonStatistics& statistics() const { return stats_; }
  double next_step_s() const { return next_step_; }

 private:
  static bool all_finite(const OdeState<N>& y) {
    for (double v : y) {
      if (!std::isfinite(v)) return false;
    }
    return true;
  }

  MersonSettings settings_;
  OdeState<N> scale_;
  std::array<ComponentLabel, N> labels_;
  MersonStatistics stats_;
  double next_step_ = 0.0;
};

}  // namespace sonodem
