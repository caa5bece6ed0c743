// The framing and the conversions of the server <-> job-process protocol
// (proto/sonodem/internal/job_runner.proto): one place, so the two ends
// cannot disagree.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "core/run_control.hpp"
#include "io/job_execution.hpp"
#include "sonodem/internal/job_runner.pb.h"

namespace sonodem::io {

// A frame larger than this is a broken peer, not a message (a report or a
// progress sample is kilobytes).
inline constexpr std::size_t kMaxRunnerFrameBytes = std::size_t{64} << 20;

// Writes all of `bytes`; false if the pipe is closed (the reader is gone).
// Retries on EINTR and short writes.
bool write_all(int fd, std::string_view bytes);
// Writes the whole message with its 4-byte little-endian length.
bool write_frame(int fd, const google::protobuf::MessageLite& message);

// Accumulates bytes read from a pipe and yields the complete frames in it.
class FrameReader {
 public:
  void append(const char* data, std::size_t size) { buffer_.append(data, size); }
  // The next complete frame's payload, if one is buffered. Throws
  // std::runtime_error on a frame over kMaxRunnerFrameBytes.
  std::optional<std::string> next();
  bool empty() const { return buffer_.empty(); }

 private:
  std::string buffer_;
};

internal::RunnerReport report_to_proto(const RunReport& report);
RunReport report_from_proto(const internal::RunnerReport& proto);
internal::RunnerOutcome outcome_to_proto(const JobOutcome& outcome);
JobOutcome outcome_from_proto(const internal::RunnerOutcome& proto);
v1::Progress progress_to_proto(const ProgressSample& sample);
ProgressSample progress_from_proto(const v1::Progress& proto);

}  // namespace sonodem::io
