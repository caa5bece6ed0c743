#include "bubble_stage/single_bubble_stage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "bubble/rk_merson.hpp"
#include "core/solver_error.hpp"

namespace sonodem {
namespace {

constexpr const char* kGroup = "bubble";
constexpr const char* kStage = "bubble";
// Samples held before one append() per series: one virtual call per batch.
constexpr std::size_t kBatchSamples = 256;
// Accepted steps between polls of the stop flag and the progress clock:
// a few microseconds of work, far below the "fraction of a second" promise.
constexpr std::int64_t kPollEverySteps = 256;

// The wall ODE y = (R, dR/dt) in the local time tau of one output interval
// that starts at interval_start_s: the drive is evaluated at the global
// time interval_start_s + tau, the state never sees the global time.
template <BubbleModel Model>
struct BubbleWallOde {
  const BubbleParameters* bubble;
  const PrescribedPressure* drive;
  double static_pressure_pa;
  double interval_start_s;

  OdeState<2> derivative(double tau, const OdeState<2>& y) const {
    const double p = drive->pressure(interval_start_s + tau);
    return {y[1], wall_acceleration<Model>(*bubble, y[0], y[1], p, static_pressure_pa)};
  }
  bool admissible(const OdeState<2>& y) const { return y[0] > 0.0; }
};

// What one stored sample holds, derived from the state at a sample time.
struct Sample {
  double time_s, radius, wall_velocity, driving_pressure, gas_pressure, wall_mach;
};

class SampleBuffer {
 public:
  explicit SampleBuffer(const std::array<SeriesId, 5>& ids) : ids_(ids) {
    time_.reserve(kBatchSamples);
    for (auto& v : values_) v.reserve(kBatchSamples);
  }

  void add(ResultSink& sink, const Sample& s) {
    const std::array<double, 5> values = {s.radius, s.wall_velocity, s.driving_pressure,
                                          s.gas_pressure, s.wall_mach};
    for (double v : values) {
      // The integrator accepts only finite states, so this is a guard:
      // NaN must never reach a result file.
      if (!std::isfinite(v)) {
        throw SolverError(fmt::format("non-finite bubble sample at t = {:.9e} s (R = {:.6e} m, "
                                      "dR/dt = {:.6e} m/s)",
                                      s.time_s, s.radius, s.wall_velocity),
                          s.time_s);
      }
    }
    time_.push_back(s.time_s);
    for (std::size_t i = 0; i < values.size(); ++i) values_[i].push_back(values[i]);
    if (time_.size() >= kBatchSamples) flush(sink);
  }

  void flush(ResultSink& sink) {
    if (time_.empty()) return;
    for (std::size_t i = 0; i < values_.size(); ++i) sink.append(ids_[i], time_, values_[i]);
    time_.clear();
    for (auto& v : values_) v.clear();
  }

 private:
  std::array<SeriesId, 5> ids_;
  std::vector<double> time_;
  std::array<std::vector<double>, 5> values_;
};

// Extremes over every accepted step, and where the model first left its
// range of validity.
struct Extremes {
  double radius_min = std::numeric_limits<double>::infinity();
  double radius_max = -std::numeric_limits<double>::infinity();
  double wall_speed_max = 0.0;
  double first_invalid_time_s = std::numeric_limits<double>::quiet_NaN();

  void observe(double time_s, double radius, double wall_velocity, double mach_limit_speed) {
    radius_min = std::min(radius_min, radius);
    radius_max = std::max(radius_max, radius);
    const double speed = std::abs(wall_velocity);
    wall_speed_max = std::max(wall_speed_max, speed);
    if (speed > mach_limit_speed && std::isnan(first_invalid_time_s)) first_invalid_time_s = time_s;
  }
};

class ProgressReporter {
  using Clock = std::chrono::steady_clock;

 public:
  ProgressReporter(RunControl& control, double end_time_s)
      : control_(control), end_time_s_(end_time_s), start_(Clock::now()), last_(start_) {}

  double wall_time_s() const { return seconds_since(start_); }

  // Reports when progress_interval_s of wall time has passed (or always).
  void maybe_report(double time_s, double radius, double wall_velocity, double pressure,
                    bool always = false) {
    if (!control_.on_progress) return;
    const Clock::time_point now = Clock::now();
    if (!always &&
        std::chrono::duration<double>(now - last_).count() < control_.progress_interval_s) {
      return;
    }
    last_ = now;
    ProgressSample sample;
    sample.fraction = end_time_s_ > 0.0 ? std::clamp(time_s / end_time_s_, 0.0, 1.0) : 1.0;
    sample.stage = kStage;
    sample.sim_time_s = time_s;
    sample.wall_time_s = std::chrono::duration<double>(now - start_).count();
    sample.eta_s = sample.fraction > 0.0
                       ? sample.wall_time_s * (1.0 - sample.fraction) / sample.fraction
                       : 0.0;
    sample.observables = {
        {"radius", radius}, {"wall_velocity", wall_velocity}, {"driving_pressure", pressure}};
    control_.on_progress(sample);
  }

 private:
  static double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }

  RunControl& control_;
  double end_time_s_;
  Clock::time_point start_;
  Clock::time_point last_;
};

void require_resolved(double value, const char* field) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(
        fmt::format("single-bubble stage: {} is unset; resolve the scene's defaults first", field));
  }
}

}  // namespace

SingleBubbleStage::SingleBubbleStage(const Scene& scene) : SingleBubbleStage(scene, plan_effects_as_resolved(scene)) {}

SingleBubbleStage::SingleBubbleStage(const Scene& scene, const EffectPlan& plan)
    : scene_(scene),
      model_(BubbleModel::kRayleighPlesset),
      bubble_(make_bubble_parameters(scene.melt, scene.bubbles)),
      drive_(scene.drive) {
  const auto model = plan.bubble_model;
  if (!model) {
    throw std::invalid_argument(
        fmt::format("single-bubble stage: effects.bubbles = '{}' is not a bubble model",
                    scene.effects.bubbles));
  }
  model_ = *model;
  require_resolved(scene.end_time_s, "end_time_s");
  require_resolved(scene.bubbles.initial_radius_m, "bubbles.initial_radius_m");
  require_resolved(scene.numerics.bubble.max_step_s, "numerics.bubble.max_step_s");
  require_resolved(scene.outputs.sample_interval_s, "outputs.sample_interval_s");
  if (!(scene.end_time_s > 0.0)) {
    throw std::invalid_argument("single-bubble stage: end_time_s must be > 0");
  }
  if (!(scene.outputs.sample_interval_s > 0.0)) {
    throw std::invalid_argument("single-bubble stage: outputs.sample_interval_s must be > 0");
  }
  if (!std::isfinite(natural_angular_frequency(bubble_))) {
    throw std::invalid_argument("single-bubble stage: the bubble has no stable equilibrium");
  }
}

void SingleBubbleStage::declare_outputs(ResultSink& sink) {
  series_[kRadius] = sink.declare_series(kGroup, "radius", "m");
  series_[kWallVelocity] = sink.declare_series(kGroup, "wall_velocity", "m/s");
  series_[kDrivingPressure] = sink.declare_series(kGroup, "driving_pressure", "Pa");
  series_[kGasPressure] = sink.declare_series(kGroup, "gas_pressure", "Pa");
  series_[kWallMach] = sink.declare_series(kGroup, "wall_mach", "1");
  declared_ = true;
}

void SingleBubbleStage::run(ResultSink& sink, RunControl& control, RunReport& report) {
  if (!declared_) throw std::logic_error("single-bubble stage: declare_outputs() before run()");
  // The model is chosen here, once: the loop below is compiled per model.
  switch (model_) {
    case BubbleModel::kRayleighPlesset:
      run_model<BubbleModel::kRayleighPlesset>(sink, control, report);
      break;
    case BubbleModel::kKellerMiksis:
      run_model<BubbleModel::kKellerMiksis>(sink, control, report);
      break;
  }
}

template <BubbleModel Model>
void SingleBubbleStage::run_model(ResultSink& sink, RunControl& control, RunReport& report) {
  const double end_time = scene_.end_time_s;
  const double interval = scene_.outputs.sample_interval_s;
  // Intervals of equal length, the last one ending exactly at end_time; a
  // rounding sliver (end_time / interval = 10.000000001) is absorbed.
  const auto interval_count =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(end_time / interval - 1e-9)));
  auto sample_time = [&](std::int64_t k) {
    return k >= interval_count ? end_time : static_cast<double>(k) * interval;
  };

  const BubbleNumerics& numerics = scene_.numerics.bubble;
  const double r0 = bubble_.equilibrium_radius;
  const double w0 = natural_angular_frequency(bubble_);
  MersonSettings settings;
  settings.relative_tolerance = numerics.relative_tolerance;
  settings.initial_step_s = numerics.initial_step_s;
  settings.min_step_s = numerics.min_step_s;
  settings.max_step_s = numerics.max_step_s;
  settings.max_step_count = numerics.max_step_count;
  MersonIntegrator<2> integrator(settings, {r0, r0 * w0}, {{{"R", "m"}, {"dR/dt", "m/s"}}});

  BubbleWallOde<Model> ode{&bubble_, &drive_, scene_.drive.static_pressure_pa, 0.0};
  OdeState<2> y = {scene_.bubbles.initial_radius_m, scene_.bubbles.initial_wall_velocity_m_s};

  const double c = bubble_.sound_speed;
  const double mach_limit = validity_mach_limit(Model);
  const double mach_limit_speed = mach_limit * c;
  Extremes extremes;
  ProgressReporter progress(control, end_time);
  SampleBuffer buffer({series_[kRadius], series_[kWallVelocity], series_[kDrivingPressure],
                       series_[kGasPressure], series_[kWallMach]});
  double last_sample_time = 0.0;
  double integrated_time = 0.0;  // time of y, ahead of the last sample mid-interval

  auto store_sample = [&](double t) {
    buffer.add(
        sink, {t, y[0], y[1], drive_.pressure(t), gas_pressure(bubble_, y[0]), std::abs(y[1]) / c});
    last_sample_time = t;
  };

  // Summary, warning and timing: written however the run ends.
  auto close_report = [&] {
    buffer.flush(sink);
    const MersonStatistics& stats = integrator.statistics();
    report.summary["bubble.radius_max_m"] = extremes.radius_max;
    report.summary["bubble.radius_min_m"] = extremes.radius_min;
    report.summary["bubble.wall_velocity_max_abs_m_s"] = extremes.wall_speed_max;
    report.summary["bubble.wall_mach_max"] = extremes.wall_speed_max / c;
    report.summary["bubble.steps_accepted"] = static_cast<double>(stats.accepted);
    report.summary["bubble.steps_rejected"] = static_cast<double>(stats.rejected);
    if (!std::isnan(extremes.first_invalid_time_s)) {
      report.warnings.push_back(fmt::format(
          "bubble model {} left its range of validity: |dR/dt|/c reached {:.3g} (valid below "
          "{:.3g}) first at t = {:.4g} s",
          bubble_model_keyword(Model), extremes.wall_speed_max / c, mach_limit,
          extremes.first_invalid_time_s));
    }
    report.sim_time_reached_s = last_sample_time;
    report.stage_wall_time_s[kStage] = progress.wall_time_s();
  };

  auto cancel = [&] {
    progress.maybe_report(integrated_time, y[0], y[1], drive_.pressure(integrated_time), true);
    close_report();
    report.cancelled = true;
  };

  try {
    extremes.observe(0.0, y[0], y[1], mach_limit_speed);
    store_sample(0.0);
    std::int64_t steps_since_poll = 0;
    for (std::int64_t k = 0; k < interval_count; ++k) {
      if (control.stop_requested()) return cancel();
      const double start = sample_time(k);
      const double duration = sample_time(k + 1) - start;
      ode.interval_start_s = start;

      auto on_accepted = [&](double tau, const OdeState<2>& state) {
        integrated_time = start + tau;
        extremes.observe(integrated_time, state[0], state[1], mach_limit_speed);
        if (++steps_since_poll < kPollEverySteps) return true;
        steps_since_poll = 0;
        if (control.stop_requested()) return false;
        progress.maybe_report(start + tau, state[0], state[1], drive_.pressure(start + tau));
        return true;
      };
      if (integrator.advance(ode, y, duration, start, on_accepted) == AdvanceOutcome::kStopped) {
        return cancel();
      }
      const double t = sample_time(k + 1);
      store_sample(t);
      progress.maybe_report(t, y[0], y[1], drive_.pressure(t));
    }
  } catch (const SolverError& e) {
    close_report();
    // A failure after the model left its range says more about the model
    // than about the numerics (RP collapses at |dR/dt| >> c): say so.
    std::string context;
    if (!std::isnan(extremes.first_invalid_time_s)) {
      context = fmt::format(
          "; the bubble model had already left its range of validity (|dR/dt|/c up to {:.3g}, "
          "valid below {:.3g}){}",
          extremes.wall_speed_max / c, mach_limit,
          Model == BubbleModel::kRayleighPlesset ? ", keller_miksis is valid to higher wall speeds"
                                                 : "");
    }
    throw SolverError(
        fmt::format("bubble stage ({}): {}{}", bubble_model_keyword(Model), e.what(), context),
        e.sim_time_s());
  }

  progress.maybe_report(end_time, y[0], y[1], drive_.pressure(end_time), true);
  close_report();
}

}  // namespace sonodem
