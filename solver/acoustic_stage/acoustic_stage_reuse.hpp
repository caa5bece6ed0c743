// Reuse of the acoustic stage between jobs (acoustic_stage_record.hpp): the
// stage recorded into the cache as it runs, or replayed from a record so it
// is never built. Both are Stages and trace sources, so the run and the DEM
// see no difference.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "acoustic_stage/acoustic_stage.hpp"
#include "acoustic_stage/acoustic_stage_record.hpp"
#include "acoustic_stage/acoustic_stage_recorder.hpp"
#include "core/stage.hpp"
#include "coupling/cluster_traces.hpp"

namespace sonodem {

// A key reserved in the cache (load() said "not there"): released unless
// the stage's record was stored, on every way out of the run.
class CacheReservation {
 public:
  CacheReservation(AcousticStageCache& cache, std::string key) : cache_(&cache), key_(std::move(key)) {}
  ~CacheReservation() {
    if (cache_ != nullptr) cache_->release(key_);
  }
  CacheReservation(const CacheReservation&) = delete;
  CacheReservation& operator=(const CacheReservation&) = delete;
  void store(const AcousticStageRecord& record);

 private:
  AcousticStageCache* cache_;
  std::string key_;
};

// The acoustic stage, with everything it writes and reports recorded and
// stored under the reserved key when it runs to its end (a cancelled or
// failed stage is not stored).
class RecordingAcousticStage final : public Stage, public ClusterTraceSource {
 public:
  RecordingAcousticStage(std::unique_ptr<AcousticStage> stage, AcousticStageCache& cache, std::string key);
  std::string_view name() const override { return stage_->name(); }
  void declare_outputs(ResultSink& sink) override;
  void run(StageContext& context) override;
  const ClusterTraces& cluster_traces() const override { return stage_->cluster_traces(); }

 private:
  std::unique_ptr<AcousticStage> stage_;
  CacheReservation reservation_;
  std::optional<AcousticStageRecorder> recorder_;
};

// A stored acoustic stage played back: the same declarations, samples,
// frames, warnings and summary (acoustic.reused = 1), bit for bit.
class AcousticReplayStage final : public Stage, public ClusterTraceSource {
 public:
  explicit AcousticReplayStage(AcousticStageRecord record);
  AcousticReplayStage(const AcousticReplayStage&) = delete;  // replay_ refers to record_
  AcousticReplayStage& operator=(const AcousticReplayStage&) = delete;
  std::string_view name() const override { return "acoustic"; }
  void declare_outputs(ResultSink& sink) override { replay_.declare(sink); }
  void run(StageContext& context) override;
  const ClusterTraces& cluster_traces() const override { return traces_; }
  std::size_t traced_points() const { return record_.trace_time_s.size(); }

 private:
  AcousticStageRecord record_;
  AcousticStageReplay replay_;
  ClusterTraces traces_;
};

}  // namespace sonodem
