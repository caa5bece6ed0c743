#include "io/job_runner_protocol.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <stdexcept>

#include <fmt/format.h>

namespace sonodem::io {

bool write_all(int fd, std::string_view bytes) {
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    written += static_cast<std::size_t>(n);
  }
  return true;
}

bool write_frame(int fd, const google::protobuf::MessageLite& message) {
  const std::string payload = message.SerializeAsString();
  std::string frame(4, '\0');
  const auto size = static_cast<std::uint32_t>(payload.size());
  for (int k = 0; k < 4; ++k) frame[k] = static_cast<char>((size >> (8 * k)) & 0xff);
  frame += payload;
  return write_all(fd, frame);
}

std::optional<std::string> FrameReader::next() {
  if (buffer_.size() < 4) return std::nullopt;
  std::uint32_t size = 0;
  for (int k = 0; k < 4; ++k) size |= static_cast<std::uint32_t>(static_cast<unsigned char>(buffer_[k])) << (8 * k);
  if (size > kMaxRunnerFrameBytes) {
    throw std::runtime_error(fmt::format("the job process sent a {}-byte message (at most {})", size,
                                         kMaxRunnerFrameBytes));
  }
  if (buffer_.size() < 4 + static_cast<std::size_t>(size)) return std::nullopt;
  std::string payload = buffer_.substr(4, size);
  buffer_.erase(0, 4 + static_cast<std::size_t>(size));
  return payload;
}

internal::RunnerReport report_to_proto(const RunReport& report) {
  internal::RunnerReport p;
  for (const auto& e : report.effects) p.add_effects(e);
  for (const auto& w : report.warnings) p.add_warnings(w);
  for (const auto& [k, v] : report.stage_wall_time_s) (*p.mutable_stage_wall_time_s())[k] = v;
  for (const auto& [k, v] : report.summary) (*p.mutable_summary())[k] = v;
  p.set_cancelled(report.cancelled);
  p.set_sim_time_reached_s(report.sim_time_reached_s);
  return p;
}

RunReport report_from_proto(const internal::RunnerReport& p) {
  RunReport report;
  report.effects.assign(p.effects().begin(), p.effects().end());
  report.warnings.assign(p.warnings().begin(), p.warnings().end());
  for (const auto& [k, v] : p.stage_wall_time_s()) report.stage_wall_time_s[k] = v;
  for (const auto& [k, v] : p.summary()) report.summary[k] = v;
  report.cancelled = p.cancelled();
  report.sim_time_reached_s = p.sim_time_reached_s();
  return report;
}

internal::RunnerOutcome outcome_to_proto(const JobOutcome& outcome) {
  internal::RunnerOutcome p;
  switch (outcome.ending) {
    case JobOutcome::Ending::kSucceeded: p.set_ending(internal::RunnerOutcome::SUCCEEDED); break;
    case JobOutcome::Ending::kCancelled: p.set_ending(internal::RunnerOutcome::CANCELLED); break;
    case JobOutcome::Ending::kSolverFailed: p.set_ending(internal::RunnerOutcome::SOLVER_FAILED); break;
    case JobOutcome::Ending::kError: p.set_ending(internal::RunnerOutcome::ERROR); break;
  }
  *p.mutable_report() = report_to_proto(outcome.report);
  p.set_error(outcome.error);
  p.set_error_sim_time_s(outcome.error_sim_time_s);
  p.set_over_limit(outcome.over_limit);
  return p;
}

JobOutcome outcome_from_proto(const internal::RunnerOutcome& p) {
  JobOutcome outcome;
  switch (p.ending()) {
    case internal::RunnerOutcome::SUCCEEDED: outcome.ending = JobOutcome::Ending::kSucceeded; break;
    case internal::RunnerOutcome::CANCELLED: outcome.ending = JobOutcome::Ending::kCancelled; break;
    case internal::RunnerOutcome::SOLVER_FAILED: outcome.ending = JobOutcome::Ending::kSolverFailed; break;
    default: outcome.ending = JobOutcome::Ending::kError; break;
  }
  outcome.report = report_from_proto(p.report());
  outcome.error = p.error();
  outcome.error_sim_time_s = p.error_sim_time_s();
  outcome.over_limit = p.over_limit();
  if (outcome.ending == JobOutcome::Ending::kError && outcome.error.empty()) {
    outcome.error = "the job process reported an error without a message";
  }
  return outcome;
}

v1::Progress progress_to_proto(const ProgressSample& s) {
  v1::Progress p;
  p.set_fraction(s.fraction);
  p.set_stage(s.stage);
  p.set_sim_time_s(s.sim_time_s);
  p.set_wall_time_s(s.wall_time_s);
  p.set_eta_s(s.eta_s);
  for (const auto& [k, v] : s.observables) (*p.mutable_observables())[k] = v;
  return p;
}

ProgressSample progress_from_proto(const v1::Progress& p) {
  ProgressSample s;
  s.fraction = p.fraction();
  s.stage = p.stage();
  s.sim_time_s = p.sim_time_s();
  s.wall_time_s = p.wall_time_s();
  s.eta_s = p.eta_s();
  for (const auto& [k, v] : p.observables()) s.observables.emplace_back(k, v);
  return s;
}

}  // namespace sonodem::io
