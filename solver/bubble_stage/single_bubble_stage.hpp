// The single-bubble stage: one bubble in an infinite melt, driven by the
// scene's prescribed pressure p(t) (scene.drive), integrated with adaptive
// Runge-Kutta-Merson from t = 0 to scene.end_time_s.
//
// Outputs, group "bubble", one sample every outputs.sample_interval_s from
// t = 0, the last exactly at end_time_s: radius [m], wall_velocity [m/s],
// driving_pressure [Pa] (the prescribed p(t)), gas_pressure [Pa], wall_mach
// (|dR/dt| / c). The run summary (extremes, step counts) is taken over every
// accepted integrator step, not just the samples: a collapse lasts far less
// than a sample interval.
//
// When the wall Mach number leaves the chosen model's range of validity
// (0.1 for rayleigh_plesset, 0.3 for keller_miksis) the report gets one
// warning; the run goes on, since the result may still be wanted.
#pragma once

#include <array>

#include "bubble/bubble_models.hpp"
#include "bubble/bubble_parameters.hpp"
#include "bubble/pressure_drive.hpp"
#include "core/result_sink.hpp"
#include "plan/effect_plan.hpp"
#include "core/run_control.hpp"
#include "core/stage.hpp"
#include "scene/scene.hpp"

namespace sonodem {

class SingleBubbleStage final : public Stage {
 public:
  // The scene has its defaults resolved and is valid; a bubble model of
  // "off" or an unresolved default (NaN) throws std::invalid_argument.
  SingleBubbleStage(const Scene& scene, const EffectPlan& plan);
  // Plans the scene's effects itself (tests, the accuracy study).
  explicit SingleBubbleStage(const Scene& scene);

  // Declares the series; call before sink.begin().
  std::string_view name() const override { return "bubble"; }
  void declare_outputs(ResultSink& sink) override;
  void run(StageContext& context) override { run(context.sink, context.control, context.report); }

  // Runs the stage; call after sink.begin(). A stop request returns with
  // report.cancelled = true and the samples so far appended. A numerical
  // failure throws SolverError (with the simulated time) after appending the
  // samples so far and filling the report's summary; the caller finishes
  // the sink.
  void run(ResultSink& sink, RunControl& control, RunReport& report);

 private:
  template <BubbleModel Model>
  void run_model(ResultSink& sink, RunControl& control, RunReport& report);

  enum Series { kRadius, kWallVelocity, kDrivingPressure, kGasPressure, kWallMach, kSeriesCount };

  Scene scene_;
  BubbleModel model_;
  BubbleParameters bubble_;
  PrescribedPressure drive_;
  std::array<SeriesId, kSeriesCount> series_{};
  bool declared_ = false;
};

}  // namespace sonodem
