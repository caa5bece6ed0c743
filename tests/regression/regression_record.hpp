// A regression record: what a run wrote, reduced to a text file small
// enough to check in and diff. Every series keeps at most kMaxSamples
// evenly spaced samples (always the first and the last) and its length;
// every frames array (particle snapshots, field snapshots) keeps its frame
// count, steps, times and at most kMaxSamples evenly spaced values of its
// last frame; the summary keeps every entry except wall-clock times; the
// effects and warnings are kept as text.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "support/memory_sink.hpp"

namespace sonodem::regression {

inline constexpr std::size_t kMaxSamples = 48;

struct RecordedValues {
  std::string unit;
  std::size_t length = 0;             // of the full series / frame count
  std::vector<std::size_t> index;     // which samples were kept
  std::vector<double> time_s;         // per kept sample (frames: per frame)
  std::vector<double> value;
  std::vector<long long> steps;       // frames only
};

struct RegressionRecord {
  std::vector<std::string> effects;
  std::vector<std::string> warnings;
  std::map<std::string, double> summary;
  double sim_time_reached_s = 0;
  std::map<std::string, RecordedValues> series;  // "group/name"
  std::map<std::string, RecordedValues> frames;  // "group/name"
};

RegressionRecord record_run(const test_support::MemorySink& sink, const RunReport& report);

std::string to_text(const RegressionRecord& record);
// Throws std::runtime_error naming the line that does not parse.
RegressionRecord from_text(const std::string& text);

// Differences of `actual` from `reference`, one line each (empty: equal
// within tolerance). Numbers agree when |a - r| <= relative_tolerance *
// scale + 1e-300, scale being the largest |r| of that series, frame or
// summary entry, so round-off passes and a changed result does not.
std::vector<std::string> compare(const RegressionRecord& reference, const RegressionRecord& actual,
                                 double relative_tolerance);

}  // namespace sonodem::regression
