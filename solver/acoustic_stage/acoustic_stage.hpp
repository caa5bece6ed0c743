// The acoustic stage: the wave equations of the crucible (acoustic/) with,
// when the scene asks for bubbles, one representative bubble in every melt
// cell (bubble/bubble_field) feeding its volume change back as the source.
// Writes probe series (p, v, and the probe cell's bubble R, dR/dt, bubble
// pressure), field snapshots of p, R and phi with an XDMF sidecar, and
// where the bubble model left its range of validity.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "acoustic/acoustic_solver.hpp"
#include "bubble/bubble_field.hpp"
#include "core/result_sink.hpp"
#include "core/run_control.hpp"
#include "core/stage.hpp"
#include "coupling/cluster_traces.hpp"
#include "plan/effect_plan.hpp"
#include "scene/scene.hpp"

namespace sonodem {

class AcousticStage final : public Stage, public ClusterTraceSource {
 public:
  AcousticStage(const Scene& scene, const EffectPlan& plan);
  // Plans the scene's effects itself (tests, the accuracy study).
  explicit AcousticStage(const Scene& scene);
  ~AcousticStage();

  // The coupled scene: record, at every acoustic step, the bubble wall
  // velocity dR/dt of the cell holding each point (cluster centres, (x, y,
  // z) with y up: r = hypot(x, z), the crucible's z = y), and write it, the
  // pressure and R there as series of the groups `names` (cluster_NNNN).
  // Call before declare_outputs.
  void add_trace_points(const std::vector<Eigen::Vector3d>& points_m, const std::vector<std::string>& names);
  // After run(): per point, the time and dR/dt of every acoustic step.
  const std::vector<std::vector<double>>& trace_time_s() const { return traces_.time_s; }
  const std::vector<std::vector<double>>& trace_wall_velocity_m_s() const { return traces_.wall_velocity_m_s; }
  // The bubble integrator's mean d2R/dt2 over the step after each sample
  // (ClusterTraces; the last sample's is 0).
  const std::vector<std::vector<double>>& trace_wall_acceleration_m_s2() const {
    return traces_.wall_acceleration_m_s2;
  }
  // The acoustic velocity there, every acoustic step (v_r, v_z).
  const std::vector<std::vector<double>>& trace_velocity_r_m_s() const { return traces_.velocity_r_m_s; }
  const std::vector<std::vector<double>>& trace_velocity_z_m_s() const { return traces_.velocity_z_m_s; }
  const ClusterTraces& cluster_traces() const override { return traces_; }
  // Tabulate the dR/dt valleys and peaks of trace point `index` (the
  // paper's Table VI): series dr_dt_valley, dr_dt_peak, dr_dt_swing of its
  // group. Call after add_trace_points, before declare_outputs.
  void tabulate_peaks_of(std::size_t index) { table_point_ = index; }
  std::string_view name() const override { return "acoustic"; }
  void declare_outputs(ResultSink& sink) override;
  // As a stage of a run: on the run's pool, and the summary says
  // acoustic.reused = 0 (a replay of a stored stage says 1).
  void run(StageContext& context) override;
  // Alone, on a pool of its own (control.threads).
  void run(ResultSink& sink, RunControl& control, RunReport& report);

  const acoustic::AcousticSolver& solver() const { return *solver_; }
  bool has_bubbles() const { return bubbles_ != nullptr; }

 private:
  struct ProbeOutput {
    std::string name;
    double r_m = 0, z_m = 0;
    std::ptrdiff_t bubble_cell = -1;  // index into the fluid cells, -1: no bubbles there
    std::vector<SeriesId> series;
  };
  struct Hook;
  void run(ResultSink& sink, RunControl& control, RunReport& report, ThreadPool& pool);
  // A sampled point of the melt; throws std::invalid_argument (naming it)
  // outside the melt.
  ProbeOutput make_probe(std::string name, double r_m, double z_m) const;

  Scene scene_;
  EffectPlan plan_;
  std::unique_ptr<acoustic::AcousticSolver> solver_;
  std::unique_ptr<BubbleField> bubbles_;
  std::vector<ProbeOutput> probes_;
  // Trace points: probes whose bubble series also feed the DEM.
  std::size_t first_trace_ = 0;
  ClusterTraces traces_;
  std::optional<std::size_t> table_point_;
  SeriesId table_valley_ = 0, table_peak_ = 0, table_swing_ = 0;
  // Per trace point: dR/dt at every acoustic step, the pulse its cluster's
  // DEM follows (the sampled wall_velocity misses the collapse spikes), so
  // another job can take it as its pulse (pulse.job_trace), and beside it
  // the step-mean d2R/dt2 (pulse_acceleration), the pulse's dU/dt.
  std::vector<SeriesId> trace_series_;
  std::vector<SeriesId> trace_acceleration_series_;
  SeriesId field_pressure_ = 0, field_radius_ = 0, field_void_ = 0, field_mach_ = 0;
};

}  // namespace sonodem
