#include "acoustic_stage/acoustic_stage_reuse.hpp"

#include <chrono>

namespace sonodem {

void CacheReservation::store(const AcousticStageRecord& record) {
  cache_->store(key_, record);
  cache_ = nullptr;
}

RecordingAcousticStage::RecordingAcousticStage(std::unique_ptr<AcousticStage> stage, AcousticStageCache& cache,
                                               std::string key)
    : stage_(std::move(stage)), reservation_(cache, std::move(key)) {}

void RecordingAcousticStage::declare_outputs(ResultSink& sink) {
  recorder_.emplace(sink);
  stage_->declare_outputs(*recorder_);
}

void RecordingAcousticStage::run(StageContext& context) {
  StageContext recorded{*recorder_, context.control, context.report, context.pool};
  stage_->run(recorded);
  const RunReport& report = context.report;
  if (report.cancelled) return;
  AcousticStageRecord& record = recorder_->record();
  const ClusterTraces& traces = stage_->cluster_traces();
  record.trace_time_s = traces.time_s;
  record.trace_wall_velocity_m_s = traces.wall_velocity_m_s;
  record.trace_wall_acceleration_m_s2 = traces.wall_acceleration_m_s2;
  record.trace_velocity_r_m_s = traces.velocity_r_m_s;
  record.trace_velocity_z_m_s = traces.velocity_z_m_s;
  record.warnings = report.warnings;
  record.summary = report.summary;
  record.sim_time_reached_s = report.sim_time_reached_s;
  const auto wall = report.stage_wall_time_s.find("acoustic");
  record.wall_time_s = wall != report.stage_wall_time_s.end() ? wall->second : 0.0;
  reservation_.store(record);
}

AcousticReplayStage::AcousticReplayStage(AcousticStageRecord record) : record_(std::move(record)), replay_(record_) {
  traces_.time_s = record_.trace_time_s;
  traces_.wall_velocity_m_s = record_.trace_wall_velocity_m_s;
  traces_.wall_acceleration_m_s2 = record_.trace_wall_acceleration_m_s2;
  traces_.velocity_r_m_s = record_.trace_velocity_r_m_s;
  traces_.velocity_z_m_s = record_.trace_velocity_z_m_s;
}

void AcousticReplayStage::run(StageContext& context) {
  const auto started = std::chrono::steady_clock::now();
  replay_.append(context.sink);
  RunReport& report = context.report;
  report.warnings = record_.warnings;
  report.summary = record_.summary;
  report.summary["acoustic.reused"] = 1;
  report.summary["acoustic.reused_wall_time_s"] = record_.wall_time_s;
  report.sim_time_reached_s = record_.sim_time_reached_s;
  report.stage_wall_time_s["acoustic"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

}  // namespace sonodem
