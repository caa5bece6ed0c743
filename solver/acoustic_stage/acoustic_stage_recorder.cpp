#include "acoustic_stage/acoustic_stage_recorder.hpp"

#include <stdexcept>

namespace sonodem {

SeriesId AcousticStageRecorder::declare_series(const std::string& group, const std::string& name,
                                               const std::string& unit) {
  const SeriesId id = target_.declare_series(group, name, unit);
  routes_[id] = {false, record_.series.size()};
  record_.series.push_back({group, name, unit, {}, {}});
  return id;
}

SeriesId AcousticStageRecorder::declare_frames(const std::string&, const std::string&, const std::string&,
                                               std::size_t, std::size_t, FrameType) {
  throw std::logic_error("AcousticStageRecorder: the acoustic stage declared particle frames");
}

SeriesId AcousticStageRecorder::declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                                              std::size_t columns) {
  const SeriesId id = target_.declare_field(name, unit, rows, columns);
  routes_[id] = {true, record_.fields.size()};
  RecordedField field;
  field.name = name;
  field.unit = unit;
  field.rows = rows;
  field.columns = columns;
  record_.fields.push_back(std::move(field));
  return id;
}

void AcousticStageRecorder::set_field_grid(std::span<const double> r_m, std::span<const double> z_m) {
  target_.set_field_grid(r_m, z_m);
  record_.field_grid_r_m.assign(r_m.begin(), r_m.end());
  record_.field_grid_z_m.assign(z_m.begin(), z_m.end());
}

void AcousticStageRecorder::append(SeriesId series, std::span<const double> time_s, std::span<const double> value) {
  target_.append(series, time_s, value);
  const Route& route = routes_.at(series);
  RecordedSeries& s = record_.series.at(route.index);
  s.time_s.insert(s.time_s.end(), time_s.begin(), time_s.end());
  s.value.insert(s.value.end(), value.begin(), value.end());
}

void AcousticStageRecorder::append_frame(SeriesId frames, std::int64_t step, double time_s,
                                         std::span<const double> values) {
  target_.append_frame(frames, step, time_s, values);
  const Route& route = routes_.at(frames);
  if (!route.field) throw std::logic_error("AcousticStageRecorder: a frame for a series");
  RecordedField& f = record_.fields.at(route.index);
  f.step.push_back(step);
  f.time_s.push_back(time_s);
  f.values.insert(f.values.end(), values.begin(), values.end());
}

void AcousticStageRecorder::append_frame_int(SeriesId, std::int64_t, double, std::span<const std::int32_t>) {
  throw std::logic_error("AcousticStageRecorder: the acoustic stage wrote integer frames");
}

void AcousticStageReplay::declare(ResultSink& sink) {
  series_ids_.clear();
  field_ids_.clear();
  for (const auto& s : record_.series) series_ids_.push_back(sink.declare_series(s.group, s.name, s.unit));
  if (!record_.field_grid_r_m.empty() || !record_.field_grid_z_m.empty())
    sink.set_field_grid(record_.field_grid_r_m, record_.field_grid_z_m);
  for (const auto& f : record_.fields) field_ids_.push_back(sink.declare_field(f.name, f.unit, f.rows, f.columns));
}

void AcousticStageReplay::append(ResultSink& sink) const {
  for (std::size_t k = 0; k < record_.series.size(); ++k) {
    const auto& s = record_.series[k];
    if (!s.time_s.empty()) sink.append(series_ids_.at(k), s.time_s, s.value);
  }
  for (std::size_t k = 0; k < record_.fields.size(); ++k) {
    const auto& f = record_.fields[k];
    const std::size_t size = f.rows * f.columns;
    for (std::size_t frame = 0; frame < f.step.size(); ++frame) {
      sink.append_frame(field_ids_.at(k), f.step[frame], f.time_s[frame],
                        std::span<const double>(f.values).subspan(frame * size, size));
    }
  }
}

}  // namespace sonodem
