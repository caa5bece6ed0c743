#include "regression/regression_record.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sonodem::regression {
namespace {

std::vector<std::size_t> kept_indices(std::size_t length) {
  std::vector<std::size_t> out;
  if (length == 0) return out;
  if (length <= kMaxSamples) {
    for (std::size_t i = 0; i < length; ++i) out.push_back(i);
    return out;
  }
  for (std::size_t k = 0; k < kMaxSamples; ++k) out.push_back(k * (length - 1) / (kMaxSamples - 1));
  return out;
}

// Units and keys are written as single tokens; none of ours has a blank,
// but a space would break the format, so it is refused loudly.
const std::string& token(const std::string& s) {
  if (s.empty() || s.find_first_of(" \t\n") != std::string::npos)
    throw std::invalid_argument("regression record: '" + s + "' is not a single token");
  return s;
}

std::string unit_token(const std::string& unit) { return unit.empty() ? "-" : token(unit); }

}  // namespace

RegressionRecord record_run(const test_support::MemorySink& sink, const RunReport& report) {
  RegressionRecord r;
  r.effects = report.effects;
  r.warnings = report.warnings;
  r.sim_time_reached_s = report.sim_time_reached_s;
  for (const auto& [key, value] : report.summary) {
    if (key.find("wall_time") != std::string::npos) continue;  // a property of the machine
    // How the DEM split its contacts between the batched and the scalar
    // path is a property of the kernel, not of the result (both give the
    // same bits: DemBatchedContacts.*).
    if (key == "dem.batched_contact_evaluations") continue;
    r.summary[key] = value;
  }
  for (const auto& s : sink.all_series()) {
    RecordedValues v;
    v.unit = s.unit;
    v.length = s.value.size();
    v.index = kept_indices(v.length);
    for (std::size_t i : v.index) {
      v.time_s.push_back(s.time_s[i]);
      v.value.push_back(s.value[i]);
    }
    r.series[s.group + "/" + s.name] = std::move(v);
  }
  for (const auto& f : sink.all_frames()) {
    RecordedValues v;
    v.unit = f.unit;
    v.length = f.frame_count();
    v.time_s = f.times;
    v.steps.assign(f.steps.begin(), f.steps.end());
    if (v.length > 0) {
      const auto last = f.frame(v.length - 1);
      v.index = kept_indices(last.size());
      for (std::size_t i : v.index) v.value.push_back(last[i]);
    }
    r.frames[f.group + "/" + f.name] = std::move(v);
  }
  return r;
}

std::string to_text(const RegressionRecord& r) {
  std::string out = "# SonoDEM regression record; regenerate with tests/regression/regenerate.sh\n";
  for (const auto& e : r.effects) out += fmt::format("effect {}\n", e);
  for (const auto& w : r.warnings) {
    std::string one_line = w;
    std::replace(one_line.begin(), one_line.end(), '\n', ' ');
    out += fmt::format("warning {}\n", one_line);
  }
  out += fmt::format("sim_time_reached_s {:.17g}\n", r.sim_time_reached_s);
  for (const auto& [k, v] : r.summary) out += fmt::format("summary {} {:.17g}\n", token(k), v);
  for (const auto& [k, v] : r.series) {
    out += fmt::format("series {} {} {} {}\n", token(k), unit_token(v.unit), v.length, v.index.size());
    for (std::size_t n = 0; n < v.index.size(); ++n)
      out += fmt::format("{} {:.17g} {:.17g}\n", v.index[n], v.time_s[n], v.value[n]);
  }
  for (const auto& [k, v] : r.frames) {
    out += fmt::format("frames {} {} {} {}\n", token(k), unit_token(v.unit), v.length, v.index.size());
    for (std::size_t n = 0; n < v.length; ++n) out += fmt::format("frame {} {:.17g}\n", v.steps[n], v.time_s[n]);
    for (std::size_t n = 0; n < v.index.size(); ++n) out += fmt::format("{} {:.17g}\n", v.index[n], v.value[n]);
  }
  return out;
}

RegressionRecord from_text(const std::string& text) {
  RegressionRecord r;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  auto fail = [&](const std::string& why) {
    throw std::runtime_error(fmt::format("regression record line {}: {} ('{}')", line_number, why, line));
  };
  auto next_line = [&]() -> std::istringstream {
    if (!std::getline(in, line)) fail("unexpected end of file");
    ++line_number;
    return std::istringstream(line);
  };
  auto read_header = [&](std::istringstream& words, RecordedValues& v) {
    std::size_t kept = 0;
    if (!(words >> v.unit >> v.length >> kept)) fail("bad header");
    if (v.unit == "-") v.unit.clear();
    return kept;
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string tag;
    words >> tag;
    std::string rest;
    std::getline(words >> std::ws, rest);
    if (tag == "effect") {
      r.effects.push_back(rest);
    } else if (tag == "warning") {
      r.warnings.push_back(rest);
    } else if (tag == "sim_time_reached_s") {
      r.sim_time_reached_s = std::stod(rest);
    } else if (tag == "summary") {
      std::istringstream kv(rest);
      std::string key;
      double value = 0;
      if (!(kv >> key >> value)) fail("bad summary");
      r.summary[key] = value;
    } else if (tag == "series" || tag == "frames") {
      std::istringstream header(rest);
      std::string key;
      header >> key;
      RecordedValues v;
      const std::size_t kept = read_header(header, v);
      if (tag == "frames") {
        for (std::size_t n = 0; n < v.length; ++n) {
          auto w = next_line();
          std::string frame;
          long long step = 0;
          double t = 0;
          if (!(w >> frame >> step >> t) || frame != "frame") fail("expected a frame line");
          v.steps.push_back(step);
          v.time_s.push_back(t);
        }
      }
      for (std::size_t n = 0; n < kept; ++n) {
        auto w = next_line();
        std::size_t index = 0;
        double t = 0, value = 0;
        if (tag == "series") {
          if (!(w >> index >> t >> value)) fail("expected 'index time value'");
          v.time_s.push_back(t);
        } else if (!(w >> index >> value)) {
          fail("expected 'index value'");
        }
        v.index.push_back(index);
        v.value.push_back(value);
      }
      (tag == "series" ? r.series : r.frames)[key] = std::move(v);
    } else {
      fail("unknown tag");
    }
  }
  return r;
}

std::vector<std::string> compare(const RegressionRecord& ref, const RegressionRecord& act, double rtol) {
  std::vector<std::string> out;
  auto close = [&](double r, double a, double scale) {
    if (std::isnan(r) || std::isnan(a)) return std::isnan(r) && std::isnan(a);
    return std::abs(a - r) <= rtol * scale + 1e-300;
  };
  if (ref.effects != act.effects)
    out.push_back(fmt::format("effects: [{}] != reference [{}]", fmt::join(act.effects, ", "),
                              fmt::join(ref.effects, ", ")));
  if (ref.warnings != act.warnings)
    out.push_back(fmt::format("warnings: [{}] != reference [{}]", fmt::join(act.warnings, " | "),
                              fmt::join(ref.warnings, " | ")));
  if (!close(ref.sim_time_reached_s, act.sim_time_reached_s, std::abs(ref.sim_time_reached_s)))
    out.push_back(fmt::format("sim_time_reached_s: {:.17g} != reference {:.17g}", act.sim_time_reached_s,
                              ref.sim_time_reached_s));
  for (const auto& [k, r] : ref.summary) {
    const auto it = act.summary.find(k);
    if (it == act.summary.end()) out.push_back("summary " + k + ": missing");
    else if (!close(r, it->second, std::abs(r)))
      out.push_back(fmt::format("summary {}: {:.17g} != reference {:.17g}", k, it->second, r));
  }
  for (const auto& [k, v] : act.summary)
    if (!ref.summary.count(k)) out.push_back(fmt::format("summary {}: new entry {:.17g}", k, v));
  auto compare_values = [&](const char* what, const std::map<std::string, RecordedValues>& refs,
                            const std::map<std::string, RecordedValues>& acts) {
    for (const auto& [k, r] : refs) {
      const auto it = acts.find(k);
      if (it == acts.end()) {
        out.push_back(fmt::format("{} {}: missing", what, k));
        continue;
      }
      const RecordedValues& a = it->second;
      if (a.unit != r.unit) out.push_back(fmt::format("{} {}: unit '{}' != reference '{}'", what, k, a.unit, r.unit));
      if (a.length != r.length || a.index != r.index || a.steps != r.steps || a.time_s.size() != r.time_s.size()) {
        out.push_back(fmt::format("{} {}: {} samples != reference {} (or other sample indices or steps)", what, k,
                                  a.length, r.length));
        continue;
      }
      double time_scale = 0, value_scale = 0;
      for (double t : r.time_s) time_scale = std::max(time_scale, std::abs(t));
      for (double v : r.value) value_scale = std::max(value_scale, std::abs(v));
      for (std::size_t n = 0; n < r.time_s.size(); ++n)
        if (!close(r.time_s[n], a.time_s[n], time_scale))
          out.push_back(fmt::format("{} {}: time [{}] {:.17g} != reference {:.17g}", what, k, n, a.time_s[n],
                                    r.time_s[n]));
      for (std::size_t n = 0; n < r.value.size(); ++n)
        if (!close(r.value[n], a.value[n], value_scale))
          out.push_back(fmt::format("{} {}: value [{}] {:.17g} != reference {:.17g}", what, k, r.index[n],
                                    a.value[n], r.value[n]));
    }
    for (const auto& [k, v] : acts)
      if (!refs.count(k)) out.push_back(fmt::format("{} {}: new output", what, k));
  };
  compare_values("series", ref.series, act.series);
  compare_values("frames", ref.frames, act.frames);
  return out;
}

}  // namespace sonodem::regression
