#include "bubble/bubble_field.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "bubble/merson_lanes.hpp"
#include "bubble/rk_merson.hpp"
#include "core/simd_math.hpp"
#include "core/solver_error.hpp"
#include "core/thread_pool.hpp"

namespace sonodem {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kNoFailure = std::numeric_limits<std::size_t>::max();
// Fewest bubble cells worth a thread of their own: a cell costs ~0.3 us per
// acoustic step (one Merson sub-step for a typical drive), starting and
// joining a thread tens of us. Results do not depend on it.
constexpr std::size_t kMinCellsPerThread = 64;
// Positions of bubble_cells_ a thread claims at once (see integrate_block).
constexpr std::size_t kCellsPerChunk = 64;

// The wall ODE y = (R, dR/dt) of simd::kWidth cells, one per lane, in the
// local time tau of one acoustic step: p(tau) = p_start + rate tau, the
// linear interpolation between each cell's pressures at the start and end
// of the step.
template <BubbleModel Model>
struct CellWallOdeLanes {
  using Lanes = simd::Lanes;
  const BubbleParameters* bubble;
  Lanes p_start = 0.0;
  Lanes p_rate = 0.0;  // (p_end - p_start) / dt
  // The cell's own answer to its bubbles: rho c^2 4/3 pi n0 (R^3 - R_begin^3)
  // (BubbleFieldSettings::local_feedback_stiffness_pa).
  Lanes feedback_per_volume = 0.0;  // rho c^2 4/3 pi n0
  Lanes radius_cubed_at_begin = 0.0;

  std::array<Lanes, 2> derivative(const Lanes& tau, const std::array<Lanes, 2>& y) const {
    const Lanes feedback = feedback_per_volume * (y[0] * y[0] * y[0] - radius_cubed_at_begin);
    return {y[1], wall_acceleration<Model>(*bubble, y[0], y[1], p_start + p_rate * tau + feedback, 0.0)};
  }
  simd::Mask admissible(const std::array<Lanes, 2>& y) const { return y[0] > 0.0; }
};

// phi = 4/3 pi n0 R^3.
double void_fraction_of(double n0, double radius) {
  return 4.0 / 3.0 * std::numbers::pi * n0 * radius * radius * radius;
}

// phi(R1) - phi(R0) as 4/3 pi n0 (R1 - R0)(R1^2 + R1 R0 + R0^2): no
// cancellation beyond that of R1 - R0 itself, which matters for the small
// per-step changes of a linear oscillation.
double void_fraction_change(double n0, double r_old, double r_new) {
  return 4.0 / 3.0 * std::numbers::pi * n0 * (r_new - r_old) *
         (r_new * r_new + r_new * r_old + r_old * r_old);
}

// What one thread's block of cells reports back (a cache line of its own).
struct alignas(64) BlockResult {
  std::int64_t accepted = 0;
  std::size_t newly_invalid = 0;
  double earliest_new_invalid_s = std::numeric_limits<double>::infinity();
  std::size_t failed_ordinal = kNoFailure;  // position in bubble_cells_
  std::exception_ptr error;
  // The failing cell's validity record over its failed attempt.
  double failed_speed_max = 0.0;
  double failed_first_invalid_s = std::numeric_limits<double>::quiet_NaN();
};

// Lowers `target` to `value` if smaller (a fetch-min).
void lower_to(std::atomic<std::size_t>& target, std::size_t value) {
  std::size_t current = target.load(std::memory_order_relaxed);
  while (value < current &&
         !target.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
  }
}

}  // namespace

BubbleField::BubbleField(const BubbleFieldSettings& settings,
                         std::vector<double> number_density_per_m3)
    : settings_(settings),
      number_density_(std::move(number_density_per_m3)),
      first_out_of_validity_time_s_(kNaN) {
  if (!(settings_.relative_tolerance > 0.0) || !std::isfinite(settings_.relative_tolerance)) {
    throw std::invalid_argument("bubble field: relative_tolerance must be finite and > 0");
  }
  if (!(settings_.min_step_s > 0.0) || !(settings_.max_step_s >= settings_.min_step_s) ||
      !std::isfinite(settings_.max_step_s)) {
    throw std::invalid_argument("bubble field: need 0 < min_step_s <= max_step_s (finite)");
  }
  if (settings_.max_substeps_per_cell_step < 1) {
    throw std::invalid_argument("bubble field: max_substeps_per_cell_step must be >= 1");
  }
  const BubbleParameters& b = settings_.bubble;
  if (!(b.equilibrium_radius > 0.0) || !(b.density > 0.0) || !(b.sound_speed > 0.0)) {
    throw std::invalid_argument(
        "bubble field: the bubble needs R0 > 0, a density > 0 and a sound speed > 0");
  }
  natural_angular_frequency_ = natural_angular_frequency(b);
  if (!std::isfinite(natural_angular_frequency_)) {
    throw std::invalid_argument("bubble field: the bubble has no stable equilibrium");
  }

  const std::size_t n = number_density_.size();
  for (std::size_t c = 0; c < n; ++c) {
    const double n0 = number_density_[c];
    if (!std::isfinite(n0) || n0 < 0.0) {
      throw std::invalid_argument(fmt::format(
          "bubble field: number density of cell {} is {} (must be finite and >= 0)", c, n0));
    }
    if (n0 > 0.0) bubble_cells_.push_back(c);
  }

  // A first step of 1/20 of the natural period; the controller adapts it
  // within the first acoustic step and each cell keeps its own from then on.
  const double first_step = std::clamp(2.0 * std::numbers::pi / natural_angular_frequency_ / 20.0,
                                       settings_.min_step_s, settings_.max_step_s);
  const double r0 = b.equilibrium_radius;
  state_.radius.assign(n, r0);
  state_.wall_velocity.assign(n, 0.0);
  state_.step_mean_wall_acceleration.assign(n, 0.0);
  state_.step_s.assign(n, first_step);
  state_.void_fraction.resize(n);
  for (std::size_t c = 0; c < n; ++c) {
    state_.void_fraction[c] = void_fraction_of(number_density_[c], r0);
  }
  state_.max_wall_mach.assign(n, 0.0);
  state_.first_invalid_time_s.assign(n, kNaN);
  // Both buffers start equal; cells without bubbles are never written.
  next_ = state_;
}

std::size_t BubbleField::size() const { return number_density_.size(); }

std::span<const double> BubbleField::radius() const { return state_.radius; }
std::span<const double> BubbleField::wall_velocity() const { return state_.wall_velocity; }
std::span<const double> BubbleField::step_mean_wall_acceleration() const {
  return state_.step_mean_wall_acceleration;
}
std::span<const double> BubbleField::void_fraction() const { return state_.void_fraction; }
std::span<const double> BubbleField::max_wall_mach() const { return state_.max_wall_mach; }
std::size_t BubbleField::cells_out_of_validity() const { return cells_out_of_validity_; }
double BubbleField::first_out_of_validity_time_s() const { return first_out_of_validity_time_s_; }
std::int64_t BubbleField::substeps() const { return substeps_; }

double BubbleField::bubble_pressure(std::size_t cell) const {
  if (cell >= size()) {
    throw std::out_of_range(
        fmt::format("bubble field: cell {} out of range (size {})", cell, size()));
  }
  return gas_pressure(settings_.bubble, state_.radius[cell]);
}

void BubbleField::advance(double t_s, double dt_s, std::span<const double> p_start,
                          std::span<const double> p_end, std::span<double> dphi, int threads) {
  advance_checked(t_s, dt_s, p_start, p_end, dphi, threads, nullptr);
}

void BubbleField::advance(double t_s, double dt_s, std::span<const double> p_start,
                          std::span<const double> p_end, std::span<double> dphi, ThreadPool& pool) {
  advance_checked(t_s, dt_s, p_start, p_end, dphi, pool.size(), &pool);
}

void BubbleField::advance_checked(double t_s, double dt_s, std::span<const double> p_start,
                                  std::span<const double> p_end, std::span<double> dphi, int threads,
                                  ThreadPool* pool) {
  const std::size_t n = size();
  if (p_start.size() != n || p_end.size() != n || dphi.size() != n) {
    throw std::invalid_argument(fmt::format(
        "bubble field: advance() needs {} values per span (p_start {}, p_end {}, dphi {})", n,
        p_start.size(), p_end.size(), dphi.size()));
  }
  if (!std::isfinite(t_s) || !std::isfinite(dt_s) || dt_s < 0.0) {
    throw std::invalid_argument(fmt::format(
        "bubble field: advance() needs a finite t and a finite dt >= 0 (t = {}, dt = {})", t_s,
        dt_s));
  }
  std::fill(dphi.begin(), dphi.end(), 0.0);
  if (dt_s == 0.0 || bubble_cells_.empty()) return;
  // The model is chosen here, once per call: the per-cell loop is compiled
  // per model.
  switch (settings_.model) {
    case BubbleModel::kRayleighPlesset:
      advance_model<BubbleModel::kRayleighPlesset>(t_s, dt_s, p_start, p_end, dphi, threads, pool);
      break;
    case BubbleModel::kKellerMiksis:
      advance_model<BubbleModel::kKellerMiksis>(t_s, dt_s, p_start, p_end, dphi, threads, pool);
      break;
  }
}

template <BubbleModel Model>
void BubbleField::advance_model(double t_s, double dt_s, std::span<const double> p_start,
                                std::span<const double> p_end, std::span<double> dphi,
                                int threads, ThreadPool* pool) {
  const BubbleParameters& bubble = settings_.bubble;
  const double r0 = bubble.equilibrium_radius;
  const double c_sound = bubble.sound_speed;
  const double mach_limit = validity_mach_limit(Model);
  const double limit_speed = mach_limit * c_sound;
  const OdeState<2> scale = {r0, r0 * natural_angular_frequency_};
  const std::array<ComponentLabel, 2> labels = {{{"R", "m"}, {"dR/dt", "m/s"}}};

  const std::size_t cell_count = bubble_cells_.size();
  const std::size_t useful_threads = std::max<std::size_t>(1, cell_count / kMinCellsPerThread);
  const std::size_t thread_count =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), 1, useful_threads);

  std::vector<BlockResult> results(thread_count);
  std::atomic<std::size_t> lowest_failure{kNoFailure};

  auto failure_message = [&](std::size_t cell, const std::string& reason, double speed_max,
                             bool left_validity) {
    std::string context;
    if (left_validity) {
      context = fmt::format(
          "; the bubble model had already left its range of validity (|dR/dt|/c up to {:.3g}, "
          "valid below {:.3g}){}",
          speed_max / c_sound, mach_limit,
          Model == BubbleModel::kRayleighPlesset ? ", keller_miksis is valid to higher wall speeds"
                                                 : "");
    }
    return fmt::format(
        "bubble field ({}): cell {} (n0 = {:.4g} 1/m3, R0 = {:.4g} m) failed in the acoustic step "
        "from t = {:.9e} s, dt = {:.3e} s (p = {:.6g} -> {:.6g} Pa): {}{}",
        bubble_model_keyword(Model), cell, number_density_[cell], r0, t_s, dt_s, p_start[cell],
        p_end[cell], reason, context);
  };

  // Integrates cells of bubble_cells_ into next_ and dphi, simd::kWidth at a time
  // (merson_lanes.hpp): a lane whose cell has finished its acoustic step is
  // loaded with the next cell, so the lanes stay busy while a collapsing
  // cell takes thousands of sub-steps.
  //
  // Which thread takes which cells: the positions are split into one
  // contiguous share per thread, and a thread first works through its own
  // share in chunks of kCellsPerChunk (the same cells every step: its
  // core's cache still holds their state from the step before) and then
  // takes the chunks left in the other shares. Why: with every chunk
  // claimed from one shared counter (the first version) the cells moved
  // between the cores every step, and with shares dealt out chunk by chunk
  // every chunk's edge was a cache line both threads wrote; the line
  // transfers made two threads no faster than one on the paper scene.
  // Fixed shares alone would leave one thread waiting while the other
  // integrates the collapses under the tip (they sit together); taking
  // the other share's chunks evens that out. A failure is recorded with
  // its position; no cell above the lowest failure of any thread is
  // started (that one is reported).
  struct alignas(64) ShareCursor {
    std::atomic<std::size_t> claimed{0};  // chunks of this share taken, by anyone
  };
  std::vector<ShareCursor> shares(thread_count);
  const std::size_t chunk_count = (cell_count + kCellsPerChunk - 1) / kCellsPerChunk;
  // Share s is the contiguous run of chunks [s C / T, (s + 1) C / T).
  auto claim_from = [&](std::size_t share) -> std::size_t {
    const std::size_t begin = share * chunk_count / thread_count;
    const std::size_t end = (share + 1) * chunk_count / thread_count;
    const std::size_t chunk = begin + shares[share].claimed.fetch_add(1, std::memory_order_relaxed);
    return chunk < end ? chunk : kNoFailure;
  };
  auto integrate_block = [&](std::size_t task, BlockResult& result) {
    using simd::Lanes;
    using simd::Mask;
    using Ops = LaneOps<Lanes>;
    constexpr int kWidth = simd::kWidth;
    constexpr std::size_t kIdle = kNoFailure;
    const MersonLaneControl control{settings_.relative_tolerance, settings_.min_step_s,
                                    settings_.max_step_s,
                                    static_cast<double>(settings_.max_substeps_per_cell_step), dt_s};
    MersonLanes<2> lanes;
    CellWallOdeLanes<Model> ode{&bubble};
    Lanes speed_max = 0.0;
    Lanes first_invalid = kNaN;
    std::array<std::size_t, kWidth> ordinal;
    Mask active(false);
    std::size_t next = 0;
    std::size_t chunk_end = 0;
    // This thread's own share: a pool worker's index, so that the same core
    // takes the same cells every step (the task index a worker gets varies).
    const int worker = ThreadPool::worker_index();
    const std::size_t home = (worker >= 0 ? static_cast<std::size_t>(worker) : task) % thread_count;
    std::size_t share = home;  // the share being worked through
    std::size_t shares_left = thread_count;
    // The thread's next position in bubble_cells_, or kIdle when none is left.
    auto next_position = [&]() -> std::size_t {
      while (next == chunk_end) {
        if (shares_left == 0) return kIdle;
        const std::size_t chunk = claim_from(share);
        if (chunk == kNoFailure) {
          share = (share + 1) % thread_count;
          --shares_left;
          continue;
        }
        next = chunk * kCellsPerChunk;
        chunk_end = std::min(next + kCellsPerChunk, cell_count);
      }
      return next++;
    };

    auto fail = [&](std::size_t k, std::exception_ptr error, double speed, double first_inv) {
      if (k < result.failed_ordinal) {
        result.failed_ordinal = k;
        result.failed_speed_max = speed;
        result.failed_first_invalid_s = first_inv;
        result.error = std::move(error);
      }
      lower_to(lowest_failure, k);
    };
    // A lane without a cell computes a bubble at rest, harmlessly.
    auto park = [&](int j) {
      ordinal[j] = kIdle;
      active[j] = false;
      lanes.y[0][j] = r0;
      lanes.y[1][j] = 0.0;
      lanes.tau[j] = 0.0;
      lanes.step[j] = settings_.max_step_s;
      ode.p_start[j] = 0.0;
      ode.p_rate[j] = 0.0;
      ode.feedback_per_volume[j] = 0.0;
      ode.radius_cubed_at_begin[j] = r0 * r0 * r0;
    };
    // Puts the block's next cell into lane j, or parks it.
    auto load = [&](int j) {
      for (;;) {
        const std::size_t k = next_position();
        if (k == kIdle) {
          park(j);
          return;
        }
        // A thread's positions do not increase across shares: skip, do
        // not stop, above a failure.
        if (k > lowest_failure.load(std::memory_order_relaxed)) continue;
        const std::size_t cell = bubble_cells_[k];
        const double radius = state_.radius[cell];
        const double velocity = state_.wall_velocity[cell];
        const double pa = p_start[cell];
        const double pb = p_end[cell];
        const double rate = (pb - pa) / dt_s;
        if (!std::isfinite(pa) || !std::isfinite(pb) || !std::isfinite(rate)) {
          const double first_inv = state_.first_invalid_time_s[cell];
          const double speed = state_.max_wall_mach[cell] * c_sound;
          const std::string reason = fmt::format(
              "the acoustic pressure is not finite at t = {:.9e} s (R = {:.6e} m, dR/dt = {:.6e} m/s)",
              t_s, radius, velocity);
          fail(k, std::make_exception_ptr(SolverError(
                      failure_message(cell, reason, speed, !std::isnan(first_inv)), t_s)),
               speed, first_inv);
          continue;  // on to the next position (skipped if above this failure)
        }
        ordinal[j] = k;
        active[j] = true;
        lanes.y[0][j] = radius;
        lanes.y[1][j] = velocity;
        lanes.tau[j] = 0.0;
        lanes.step[j] = std::clamp(state_.step_s[cell], settings_.min_step_s, settings_.max_step_s);
        lanes.accepted[j] = 0.0;
        lanes.rejected[j] = 0.0;
        lanes.last_rejected[j] = false;
        ode.p_start[j] = pa;
        ode.p_rate[j] = rate;
        ode.feedback_per_volume[j] = settings_.local_feedback_stiffness_pa * 4.0 / 3.0 *
                                     std::numbers::pi * number_density_[cell];
        ode.radius_cubed_at_begin[j] = radius * radius * radius;
        speed_max[j] = state_.max_wall_mach[cell] * c_sound;
        first_invalid[j] = state_.first_invalid_time_s[cell];
        return;
      }
    };
    // A lane's cell finished its acoustic step, or failed: record it.
    auto settle = [&](int j, const MersonLaneIteration& it) {
      const std::size_t k = ordinal[j];
      const std::size_t cell = bubble_cells_[k];
      const double radius = lanes.y[0][j];
      const double velocity = lanes.y[1][j];
      const double speed = speed_max[j];
      const double first_inv = first_invalid[j];
      try {
        if (it.finished[j]) {
          result.accepted += static_cast<std::int64_t>(lanes.accepted[j]);
          next_.radius[cell] = radius;
          next_.wall_velocity[cell] = velocity;
          // The integrator's own end minus start state (see the header).
          next_.step_mean_wall_acceleration[cell] = (velocity - state_.wall_velocity[cell]) / dt_s;
          next_.step_s[cell] = lanes.step[j];
          next_.void_fraction[cell] = void_fraction_of(number_density_[cell], radius);
          next_.max_wall_mach[cell] = speed / c_sound;
          next_.first_invalid_time_s[cell] = first_inv;
          dphi[cell] = void_fraction_change(number_density_[cell], state_.radius[cell], radius);
          if (std::isnan(state_.first_invalid_time_s[cell]) && !std::isnan(first_inv)) {
            ++result.newly_invalid;
            result.earliest_new_invalid_s = std::min(result.earliest_new_invalid_s, first_inv);
          }
          return;
        }
        const double time = t_s + double(lanes.tau[j]);
        std::string reason;
        if (it.count_exceeded[j]) {
          reason = fmt::format(
              "more than max_substeps_per_cell_step = {} sub-steps ({} accepted, {} "
              "rejected) at t = {:.9e} s (R = {:.6e} m, dR/dt = {:.6e} m/s); raise "
              "max_substeps_per_cell_step or shorten the acoustic step",
              settings_.max_substeps_per_cell_step, static_cast<std::int64_t>(lanes.accepted[j]),
              static_cast<std::int64_t>(lanes.rejected[j]), time, radius, velocity);
        } else {
          reason = step_floor_message(settings_.min_step_s, time,
                                      describe_state(OdeState<2>{radius, velocity}, labels),
                                      it.trial_step[j], static_cast<bool>(it.usable[j]), it.error[j]);
        }
        fail(k, std::make_exception_ptr(
                    SolverError(failure_message(cell, reason, speed, !std::isnan(first_inv)), time)),
             speed, first_inv);
      } catch (...) {
        fail(k, std::current_exception(), speed, first_inv);
      }
    };

    for (int j = 0; j < kWidth; ++j) load(j);
    while (simd::stdx::any_of(active)) {
      const MersonLaneIteration it = merson_lanes_iterate(ode, lanes, active, control, scale);
      // What MersonIntegrator's on_accepted did for one cell: the validity
      // record over every accepted sub-step.
      const Lanes speed = Ops::abs(lanes.y[1]);
      speed_max = simd::select(it.accepted, Ops::max(speed_max, speed), speed_max);
      const Mask newly_invalid = it.accepted && (speed > limit_speed) && simd::stdx::isnan(first_invalid);
      first_invalid = simd::select(newly_invalid, t_s + lanes.tau, first_invalid);
      const Mask settled = it.finished || it.count_exceeded || it.below_floor;
      if (simd::stdx::none_of(settled)) continue;
      for (int j = 0; j < kWidth; ++j) {
        if (!settled[j]) continue;
        settle(j, it);
        load(j);
      }
    }
  };

  // Every thread integrates; then, when every cell succeeded, the new
  // states become the field's (a swap: both buffers agree on the cells
  // without bubbles, which are never written, and a success writes every
  // bubble cell of next_).
  if (thread_count == 1) {
    integrate_block(0, results[0]);
  } else if (pool != nullptr) {
    pool->parallel_for(thread_count, [&](std::size_t i) { integrate_block(i, results[i]); });
  } else {
    ThreadPool local(static_cast<int>(thread_count));
    local.parallel_for(thread_count, [&](std::size_t i) { integrate_block(i, results[i]); });
  }
  const bool commit = lowest_failure.load(std::memory_order_relaxed) == kNoFailure;
  if (commit) std::swap(state_, next_);

  if (!commit) {
    // The lowest-index failure: the same cell for any thread count.
    const BlockResult* first = nullptr;
    for (const BlockResult& r : results) {
      if (r.error && (first == nullptr || r.failed_ordinal < first->failed_ordinal)) first = &r;
    }
    if (first == nullptr) throw std::logic_error("bubble field: a block failed without an error");
    // The state stays at t, but the validity record of the reported cell
    // keeps what its failed attempt saw (a collapse that fails has usually
    // just left the model's range): the same cell for any thread count.
    if (first->failed_ordinal < cell_count) {
      const std::size_t cell = bubble_cells_[first->failed_ordinal];
      state_.max_wall_mach[cell] =
          std::max(state_.max_wall_mach[cell], first->failed_speed_max / c_sound);
      if (std::isnan(state_.first_invalid_time_s[cell]) &&
          !std::isnan(first->failed_first_invalid_s)) {
        state_.first_invalid_time_s[cell] = first->failed_first_invalid_s;
        ++cells_out_of_validity_;
        if (!(first->failed_first_invalid_s >= first_out_of_validity_time_s_)) {
          first_out_of_validity_time_s_ = first->failed_first_invalid_s;
        }
      }
    }
    std::rethrow_exception(first->error);
  }
  for (const BlockResult& r : results) {
    substeps_ += r.accepted;
    cells_out_of_validity_ += r.newly_invalid;
    if (r.newly_invalid > 0 && !(r.earliest_new_invalid_s >= first_out_of_validity_time_s_)) {
      first_out_of_validity_time_s_ = r.earliest_new_invalid_s;
    }
  }
}

}  // namespace sonodem
