// An in-memory ResultSink for tests: keeps every series as "group/name" ->
// {unit, time, value} and every frames array as "group/name" -> {unit,
// shape, type, steps, times, values} (frame ids are their own id space, as
// in the ResultSink contract), checks the sink protocol (declare, begin, append,
// finish) so that a stage that breaks it fails its test, and counts
// non-finite values so a test can assert that no NaN ever reached a sink.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/result_sink.hpp"

namespace sonodem::test_support {

class MemorySink : public ResultSink {
 public:
  struct Series {
    std::string group;
    std::string name;
    std::string unit;
    std::vector<double> time_s;
    std::vector<double> value;
  };

  struct Frames {
    std::string group;
    std::string name;
    std::string unit;
    std::size_t particles = 0;
    std::size_t components = 0;
    FrameType type = FrameType::kFloat64;
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    // All frames, row-major [frame][particle][component]; int32 frames are
    // stored converted (exactly) to double, and also as int_values.
    std::vector<double> values;
    std::vector<std::int32_t> int_values;  // kInt32 frames only

    std::size_t frame_count() const { return steps.size(); }
    std::size_t frame_size() const { return particles * components; }
    // Frame i (0-based) as particles * components values.
    std::span<const double> frame(std::size_t i) const {
      return std::span<const double>(values).subspan(i * frame_size(), frame_size());
    }
    std::span<const std::int32_t> int_frame(std::size_t i) const {
      return std::span<const std::int32_t>(int_values).subspan(i * frame_size(), frame_size());
    }
  };

  SeriesId declare_series(const std::string& group, const std::string& name,
                          const std::string& unit) override {
    if (begun_) throw std::logic_error("MemorySink: declare_series after begin");
    const std::string key = group + "/" + name;
    if (index_.count(key)) throw std::logic_error("MemorySink: series declared twice: " + key);
    index_[key] = series_.size();
    series_.push_back({group, name, unit, {}, {}});
    return series_.size() - 1;
  }

  SeriesId declare_frames(const std::string& group, const std::string& name,
                          const std::string& unit, std::size_t particles, std::size_t components,
                          FrameType type) override {
    if (begun_) throw std::logic_error("MemorySink: declare_frames after begin");
    const std::string key = group + "/" + name;
    if (frame_index_.count(key)) throw std::logic_error("MemorySink: frames declared twice: " + key);
    if (components == 0) throw std::logic_error("MemorySink: frames with 0 components: " + key);
    if (type != FrameType::kFloat64 && type != FrameType::kInt32)
      throw std::logic_error("MemorySink: unknown frame type: " + key);
    frame_index_[key] = frames_.size();
    Frames f;
    f.group = group;
    f.name = name;
    f.unit = unit;
    f.particles = particles;
    f.components = components;
    f.type = type;
    frames_.push_back(std::move(f));
    return frames_.size() - 1;
  }

  // Fields are kept as frames under the key "fields/<name>".
  SeriesId declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                         std::size_t columns) override {
    return declare_frames("fields", name, unit, rows, columns, FrameType::kFloat64);
  }

  void set_field_grid(std::span<const double> r_m, std::span<const double> z_m) override {
    if (begun_) throw std::logic_error("MemorySink: set_field_grid after begin");
    grid_r_.assign(r_m.begin(), r_m.end());
    grid_z_.assign(z_m.begin(), z_m.end());
  }
  const std::vector<double>& grid_r() const { return grid_r_; }
  const std::vector<double>& grid_z() const { return grid_z_; }

  void set_effects(const std::vector<std::string>& effects) override {
    if (begun_) throw std::logic_error("MemorySink: set_effects after begin");
    effects_ = effects;
  }

  void begin() override {
    if (begun_) throw std::logic_error("MemorySink: begin twice");
    begun_ = true;
  }

  void append(SeriesId id, std::span<const double> time_s, std::span<const double> value) override {
    if (!begun_ || finished_) throw std::logic_error("MemorySink: append outside begin..finish");
    if (id >= series_.size()) throw std::logic_error("MemorySink: unknown series id");
    if (time_s.size() != value.size()) throw std::logic_error("MemorySink: length mismatch");
    Series& s = series_[id];
    for (std::size_t i = 0; i < time_s.size(); ++i) {
      if (!std::isfinite(time_s[i]) || !std::isfinite(value[i])) ++non_finite_values_;
      s.time_s.push_back(time_s[i]);
      s.value.push_back(value[i]);
    }
    ++append_calls_;
  }

  void append_frame(SeriesId id, std::int64_t step, double time_s,
                    std::span<const double> values) override {
    Frames& f = frame_for_append(id, FrameType::kFloat64, values.size(), step, time_s);
    for (double v : values) {
      if (!std::isfinite(v)) ++non_finite_values_;
      f.values.push_back(v);
    }
  }

  void append_frame_int(SeriesId id, std::int64_t step, double time_s,
                        std::span<const std::int32_t> values) override {
    Frames& f = frame_for_append(id, FrameType::kInt32, values.size(), step, time_s);
    f.int_values.insert(f.int_values.end(), values.begin(), values.end());
    for (std::int32_t v : values) f.values.push_back(static_cast<double>(v));
  }

  void flush() override { ++flush_calls_; }

  void finish(const RunReport& report, const std::string& error) override {
    if (finished_) throw std::logic_error("MemorySink: finish twice");
    finished_ = true;
    final_report_ = report;
    error_ = error;
  }

  bool has(const std::string& key) const { return index_.count(key) > 0; }
  // The series "group/name"; std::out_of_range when it was not declared.
  const Series& series(const std::string& key) const { return series_.at(index_.at(key)); }
  const std::vector<double>& values(const std::string& key) const { return series(key).value; }
  const std::vector<double>& times(const std::string& key) const { return series(key).time_s; }

  bool has_frames(const std::string& key) const { return frame_index_.count(key) > 0; }
  // The frames "group/name"; std::out_of_range when they were not declared.
  const Frames& frames(const std::string& key) const { return frames_.at(frame_index_.at(key)); }
  std::size_t frames_count() const { return frames_.size(); }
  std::size_t append_frame_calls() const { return append_frame_calls_; }

  std::size_t series_count() const { return series_.size(); }
  const std::vector<Series>& all_series() const { return series_; }
  const std::vector<Frames>& all_frames() const { return frames_; }
  std::size_t non_finite_values() const { return non_finite_values_; }
  std::size_t append_calls() const { return append_calls_; }
  std::size_t flush_calls() const { return flush_calls_; }
  bool begun() const { return begun_; }
  bool finished() const { return finished_; }
  const std::vector<std::string>& effects() const { return effects_; }
  const RunReport& final_report() const { return final_report_; }
  const std::string& error() const { return error_; }

 private:
  Frames& frame_for_append(SeriesId id, FrameType type, std::size_t size, std::int64_t step,
                           double time_s) {
    if (!begun_ || finished_)
      throw std::logic_error("MemorySink: append_frame outside begin..finish");
    if (id >= frames_.size()) throw std::logic_error("MemorySink: unknown frames id");
    Frames& f = frames_[id];
    if (f.type != type)
      throw std::logic_error("MemorySink: append_frame/append_frame_int does not match the "
                             "declared type of " + f.group + "/" + f.name);
    if (size != f.frame_size())
      throw std::logic_error("MemorySink: frame size mismatch for " + f.group + "/" + f.name);
    if (!std::isfinite(time_s)) ++non_finite_values_;
    f.steps.push_back(step);
    f.times.push_back(time_s);
    ++append_frame_calls_;
    return f;
  }

  std::vector<Series> series_;
  std::vector<Frames> frames_;
  std::map<std::string, std::size_t> frame_index_;
  std::size_t append_frame_calls_ = 0;
  std::map<std::string, std::size_t> index_;
  std::vector<std::string> effects_;
  bool begun_ = false;
  bool finished_ = false;
  std::size_t non_finite_values_ = 0;
  std::vector<double> grid_r_, grid_z_;
  std::size_t append_calls_ = 0;
  std::size_t flush_calls_ = 0;
  RunReport final_report_;
  std::string error_;
};

}  // namespace sonodem::test_support
