#include "job_format.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <vector>

#include "io/sweep.hpp"
#include "sweep_cli.hpp"

namespace sonodem::cli {

std::string to_json(const google::protobuf::Message& message, bool pretty) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;  // stable keys for scripts
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  if (!pretty) return out;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

bool is_terminal(v1::JobState s) { return s == v1::SUCCEEDED || s == v1::FAILED || s == v1::CANCELLED; }

namespace {

std::string time_text(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  return google::protobuf::util::TimeUtil::ToString(t);
}

}  // namespace

std::string progress_label(const v1::Progress& p) {
  // A sweep parent has no simulated time of its own, only its children.
  std::string label = p.stage() == "sweep" ? p.stage()
                                           : fmt::format("{} t = {:.4g} s", p.stage().empty() ? "-" : p.stage(), p.sim_time_s());
  if (p.eta_s() > 0) label += fmt::format(", ETA {:.1f} s", p.eta_s());
  // Observables in name order, so the line does not jump about.
  std::vector<std::pair<std::string, double>> obs(p.observables().begin(), p.observables().end());
  std::sort(obs.begin(), obs.end());
  for (const auto& [k, v] : obs) label += fmt::format(", {} {:.4g}", k, v);
  return label;
}

// SWEEP: "sweep(N)" on a sweep parent, the parent's id on a child.
std::string job_row_header() {
  return fmt::format("{:<14} {:<11} {:>7}  {:<24} {:<12} {}", "ID", "STATE", "DONE", "CREATED", "SWEEP", "NAME");
}

std::string job_row(const v1::Job& job, bool child_indent) {
  std::string sweep = "-";
  std::string name = job.name();
  if (job.child_job_ids_size() > 0) sweep = fmt::format("sweep({})", job.child_job_ids_size());
  if (!job.parent_job_id().empty()) {
    sweep = job.parent_job_id();
    name += " [" + io::sweep_point_label(job.sweep_point()) + "]";
  }
  return fmt::format("{:<14} {:<11} {:>6.1f}%  {:<24} {:<12} {}", (child_indent ? "  " : "") + job.id(),
                     v1::JobState_Name(job.state()), 100.0 * job.progress().fraction(),
                     time_text(job.create_time()), sweep, name);
}

std::string job_text(const v1::Job& job) {
  std::string out = fmt::format("{}  {}  {}\n", job.id(), v1::JobState_Name(job.state()), job.name());
  out += fmt::format("  created   {}\n  started   {}\n  ended     {}\n", time_text(job.create_time()),
                     time_text(job.start_time()), time_text(job.end_time()));
  if (!job.parent_job_id().empty()) {
    out += fmt::format("  sweep     child of {} ({})\n", job.parent_job_id(), io::sweep_point_label(job.sweep_point()));
  }
  if (job.child_job_ids_size() > 0) {
    std::string over;
    for (const auto& p : job.sweep().parameters()) {
      std::string values;
      for (double v : p.values()) values += fmt::format("{}{:.6g}", values.empty() ? "" : ", ", v);
      over += fmt::format("{}{} in [{}]", over.empty() ? "" : " x ", p.field(), values);
    }
    out += fmt::format("  sweep     {} children: {}\n", job.child_job_ids_size(), over);
  }
  out += fmt::format("  attempts  {}\n", job.attempts());
  out += fmt::format("  progress  {:.1f}%  {}\n", 100.0 * job.progress().fraction(), progress_label(job.progress()));
  if (job.effects_size() > 0) {
    out += "  effects  ";
    for (const auto& e : job.effects()) out += " " + e;
    out += "\n";
  }
  for (const auto& w : job.warnings()) out += fmt::format("  warning   {}\n", w);
  if (job.has_error() && (job.error().code() != 0 || !job.error().message().empty())) {
    out += fmt::format("  error     code {}: {}", job.error().code(), job.error().message());
    if (job.error().has_sim_time_s()) out += fmt::format(" (at t = {:.6g} s)", job.error().sim_time_s());
    out += "\n";
  }
  std::vector<std::pair<std::string, double>> summary(job.summary().begin(), job.summary().end());
  std::sort(summary.begin(), summary.end());
  for (const auto& [k, v] : summary) out += fmt::format("  {:<34} {:.6g}\n", k, v);
  std::vector<std::pair<std::string, double>> stages(job.stage_wall_time_s().begin(), job.stage_wall_time_s().end());
  std::sort(stages.begin(), stages.end());
  for (const auto& [k, v] : stages) out += fmt::format("  wall time {:<24} {:.3f} s\n", k, v);
  if (!job.result_file().empty() && is_terminal(job.state())) out += fmt::format("  results   {}\n", job.result_file());
  if (job.sweep_summary().rows_size() > 0) {
    out += "\n";
    std::string table = sweep_table_text(job.sweep_summary());
    std::size_t start = 0;
    while (start <= table.size()) {
      const auto nl = table.find('\n', start);
      out += "  " + table.substr(start, nl == std::string::npos ? std::string::npos : nl - start) + "\n";
      if (nl == std::string::npos) break;
      start = nl + 1;
    }
  }
  out.pop_back();
  return out;
}

}  // namespace sonodem::cli
