// Records what the acoustic stage writes (a tee in front of the real sink)
// and replays a record into a sink, for the reuse of the acoustic stage
// across jobs (acoustic_stage_record.hpp).
//
// Replay follows the sink protocol in two halves: declare() before the
// sink's begin(), append() after it. Series ids are whatever the target sink
// hands out at replay time, never the recorded ones.
#pragma once

#include "acoustic_stage/acoustic_stage_record.hpp"
#include "core/result_sink.hpp"

namespace sonodem {

class AcousticStageRecorder final : public ResultSink {
 public:
  explicit AcousticStageRecorder(ResultSink& target) : target_(target) {}

  SeriesId declare_series(const std::string& group, const std::string& name, const std::string& unit) override;
  // The acoustic stage writes no particle frames; a recorder refuses them
  // (std::logic_error) rather than silently not replaying them.
  SeriesId declare_frames(const std::string& group, const std::string& name, const std::string& unit,
                          std::size_t particles, std::size_t components, FrameType type) override;
  SeriesId declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                         std::size_t columns) override;
  void set_field_grid(std::span<const double> r_m, std::span<const double> z_m) override;
  void set_effects(const std::vector<std::string>& effects) override { target_.set_effects(effects); }
  void begin() override { target_.begin(); }
  void append(SeriesId series, std::span<const double> time_s, std::span<const double> value) override;
  void append_frame(SeriesId frames, std::int64_t step, double time_s, std::span<const double> values) override;
  void append_frame_int(SeriesId frames, std::int64_t step, double time_s,
                        std::span<const std::int32_t> values) override;
  void flush() override { target_.flush(); }
  void finish(const RunReport& report, const std::string& error) override { target_.finish(report, error); }

  AcousticStageRecord& record() { return record_; }

 private:
  struct Route {
    bool field = false;
    std::size_t index = 0;  // into record_.series or record_.fields
  };
  ResultSink& target_;
  AcousticStageRecord record_;
  std::map<SeriesId, Route> routes_;  // target id -> where its data is recorded
};

class AcousticStageReplay {
 public:
  explicit AcousticStageReplay(const AcousticStageRecord& record) : record_(record) {}
  // Before sink.begin(): the same declarations, in the same order.
  void declare(ResultSink& sink);
  // After sink.begin(): every recorded sample and frame.
  void append(ResultSink& sink) const;

 private:
  const AcousticStageRecord& record_;
  std::vector<SeriesId> series_ids_, field_ids_;
};

}  // namespace sonodem
