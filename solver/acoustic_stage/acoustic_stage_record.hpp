// What the acoustic stage produced, kept so that a later job with the same
// acoustic inputs can reuse it instead of recomputing (issue 5: a sweep over
// gamma or particle size runs the acoustics once).
//
// The acoustic stage depends only on part of a scene (melt, bubbles, drive,
// crucible, sonotrode, the acoustic and bubble numerics and outputs, and the
// points it traces for the clusters); everything particle-side can change
// without touching it. The caller (the server or the CLI) names that part by
// a key; the solver never computes it, because the canonical form of a scene
// is the proto message, which the solver does not know.
//
// A record holds every series and field frame the stage wrote, the traces
// it handed to the DEM, and what it added to the run report, so a replay is
// indistinguishable from a run for everything downstream.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/result_sink.hpp"
#include "core/run_stopped.hpp"

namespace sonodem {

struct RecordedSeries {
  std::string group, name, unit;
  std::vector<double> time_s, value;
};

struct RecordedField {
  std::string name, unit;
  std::size_t rows = 0, columns = 0;
  std::vector<std::int64_t> step;
  std::vector<double> time_s;
  std::vector<double> values;  // frames x rows x columns, row-major
};

struct AcousticStageRecord {
  // In declaration order: replaying declares them in the same order.
  std::vector<RecordedSeries> series;
  std::vector<RecordedField> fields;
  std::vector<double> field_grid_r_m, field_grid_z_m;
  // Per trace point (cluster), every acoustic step.
  std::vector<std::vector<double>> trace_time_s, trace_wall_velocity_m_s, trace_wall_acceleration_m_s2,
      trace_velocity_r_m_s, trace_velocity_z_m_s;
  // What the stage added to the run report.
  std::vector<std::string> warnings;
  std::map<std::string, double> summary;
  double sim_time_reached_s = 0.0;
  double wall_time_s = 0.0;  // of the run that computed it
};

// Where records live between jobs. Implementations must be safe to call
// from several worker threads.
//
// Protocol: load(key) returns the record, or nullopt; a nullopt reserves the
// key for the caller, who then must call store() (success) or release()
// (failure, cancel): meanwhile a load() of the same key from another thread
// waits, so concurrent jobs of one sweep compute the acoustics once. The
// wait asks stop_requested every few tens of milliseconds and throws
// RunStopped (having reserved nothing) when it says yes, so a cancelled
// job never waits for another job's acoustic stage to end.
class AcousticStageCache {
 public:
  virtual ~AcousticStageCache() = default;
  virtual std::optional<AcousticStageRecord> load(const std::string& key,
                                                  const StopRequested& stop_requested = {}) = 0;
  virtual void store(const std::string& key, const AcousticStageRecord& record) = 0;
  virtual void release(const std::string& key) = 0;
};

// How a run may reuse the acoustic stage: a cache and the key of this
// scene's acoustic part (both set, or the stage always runs).
struct AcousticReuse {
  AcousticStageCache* cache = nullptr;
  std::string key;
};

}  // namespace sonodem
