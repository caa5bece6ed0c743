// A small in-memory ResultSink for callers that run scenes in their own
// process and read the series back (the accuracy study, `sonodem-study`):
// keeps every time series as "group/name" -> {time, value}; particle
// frames and field snapshots are counted but not kept unless asked for
// (they are the large part of a result and the study never reads them).
// The test suite's tests/support/memory_sink.hpp is the strict variant
// that also checks the sink protocol.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/result_sink.hpp"

namespace sonodem {

class MemoryResultSink : public ResultSink {
 public:
  struct Series {
    std::string unit;
    std::vector<double> time_s;
    std::vector<double> value;
  };

  SeriesId declare_series(const std::string& group, const std::string& name, const std::string& unit) override {
    const std::string key = group + "/" + name;
    index_[key] = series_.size();
    series_.push_back({unit, {}, {}});
    return series_.size() - 1;
  }
  SeriesId declare_frames(const std::string&, const std::string&, const std::string&, std::size_t,
                          std::size_t, FrameType) override {
    return frames_declared_++;
  }
  SeriesId declare_field(const std::string&, const std::string&, std::size_t, std::size_t) override {
    return frames_declared_++;
  }
  void set_field_grid(std::span<const double>, std::span<const double>) override {}
  void set_effects(const std::vector<std::string>& effects) override { effects_ = effects; }
  void begin() override {}
  void append(SeriesId id, std::span<const double> time_s, std::span<const double> value) override {
    Series& s = series_.at(id);
    s.time_s.insert(s.time_s.end(), time_s.begin(), time_s.end());
    s.value.insert(s.value.end(), value.begin(), value.end());
  }
  void append_frame(SeriesId, std::int64_t, double, std::span<const double>) override { ++frames_appended_; }
  void append_frame_int(SeriesId, std::int64_t, double, std::span<const std::int32_t>) override {
    ++frames_appended_;
  }
  void flush() override {}
  void finish(const RunReport& report, const std::string& error) override {
    report_ = report;
    error_ = error;
  }

  bool has(const std::string& key) const { return index_.count(key) > 0; }
  // The series "group/name"; std::out_of_range naming it when it was not declared.
  const Series& series(const std::string& key) const {
    const auto it = index_.find(key);
    if (it == index_.end()) throw std::out_of_range("no series '" + key + "' in the run's results");
    return series_[it->second];
  }
  const std::vector<double>& values(const std::string& key) const { return series(key).value; }
  const std::vector<double>& times(const std::string& key) const { return series(key).time_s; }
  const std::vector<std::string>& effects() const { return effects_; }
  const RunReport& report() const { return report_; }
  const std::string& error() const { return error_; }
  std::size_t frames_appended() const { return frames_appended_; }

 private:
  std::vector<Series> series_;
  std::map<std::string, std::size_t> index_;
  std::vector<std::string> effects_;
  RunReport report_;
  std::string error_;
  std::size_t frames_declared_ = 0, frames_appended_ = 0;
};

}  // namespace sonodem
