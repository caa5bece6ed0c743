#include "sweep_cli.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>

#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "job_format.hpp"

namespace sonodem::cli {
namespace {

std::string indented(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '\n' ? std::string("\n  ") : std::string(1, c);
  return out;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

}  // namespace

v1::Sweep parse_sweep_flags(const std::vector<std::string>& flags) {
  v1::Sweep sweep;
  for (const auto& flag : flags) {
    const auto eq = flag.find('=');
    if (eq == std::string::npos) {
      throw CliError(kExitUsage, fmt::format("--sweep '{}': expected FIELD=V1,V2,... (e.g. "
                                             "particles.surface_energy_j_m2=0.2,2.0)",
                                             flag));
    }
    auto* p = sweep.add_parameters();
    p->set_field(trim(flag.substr(0, eq)));
    const std::string list = flag.substr(eq + 1);
    if (trim(list).empty()) continue;  // no values: the validator says what is missing
    std::size_t start = 0;
    while (true) {
      const auto comma = list.find(',', start);
      const std::string item = trim(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      char* end = nullptr;
      errno = 0;
      const double v = item.empty() ? 0 : std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || errno == ERANGE) {
        throw CliError(kExitUsage, fmt::format("--sweep '{}': '{}' is not a number", flag, item));
      }
      p->add_values(v);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  return sweep;
}

int cmd_validate_sweep(const GlobalOptions& g, const v1::Scene& scene, const std::string& file) {
  const io::SweepPlan plan = io::plan_sweep(scene);
  const bool valid = plan.violations.empty();
  if (g.json) {
    v1::ErrorDetails details;
    for (const auto& v : plan.violations) *details.add_field_violations() = io::to_proto(v);
    fmt::print("{{\"valid\": {}, \"violations\": {}, \"validated_scene\": {}, \"sweep_children\": {}}}\n",
               valid ? "true" : "false", to_json(details, false),
               valid ? io::scene_to_json(io::scene_with_sweep(plan), false) : "null",
               valid ? plan.children.size() : 0);
    return valid ? kExitOk : kExitInvalidScene;
  }
  if (!valid) {
    throw CliError(kExitInvalidScene, fmt::format("{}: invalid sweep, {} problem(s):\n  {}", file,
                                                  plan.violations.size(), indented(io::describe(plan.violations))));
  }
  fmt::print(stderr, "{}: valid; the sweep has {} children (run them on the server: sonodem submit {}).\n", file,
             plan.children.size(), file);
  fmt::print(stderr, "The scene with every default filled in, and its sweep:\n");
  fmt::print("{}", io::scene_to_json(io::scene_with_sweep(plan), true));
  return kExitOk;
}

std::string embedded_sweep_refusal(const std::string& file, const std::string& what) {
  return fmt::format(
      "run: not running {} ({}): `run` runs one scene in this process; a sweep runs on the server, as "
      "one child job per combination on its worker pool. Start sonodem-server and use "
      "`sonodem submit {} [--sweep FIELD=V1,V2,...] --watch`",
      what, file, file);
}

std::string sweep_table_text(const v1::SweepSummary& table) {
  // Columns: the child, its state, each swept field, each compared number.
  std::vector<std::string> header = {"CHILD", "STATE"};
  for (const auto& f : table.fields()) header.push_back(f);
  for (const auto& k : table.keys()) header.push_back(k);
  std::vector<std::vector<std::string>> cells;
  for (const auto& row : table.rows()) {
    std::vector<std::string> line = {row.job_id().empty() ? row.result_file() : row.job_id(),
                                     v1::JobState_Name(row.state())};
    for (int i = 0; i < table.fields_size(); ++i) {
      line.push_back(i < row.values_size() ? fmt::format("{:.6g}", row.values(i)) : "-");
    }
    for (const auto& k : table.keys()) {
      auto it = row.summary().find(k);
      line.push_back(it == row.summary().end() ? "-" : fmt::format("{:.6g}", it->second));
    }
    cells.push_back(std::move(line));
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& line : cells) width[c] = std::max(width[c], line[c].size());
  }
  auto format_line = [&](const std::vector<std::string>& line) {
    std::string out;
    for (std::size_t c = 0; c < line.size(); ++c) {
      // Names left-aligned, numbers right-aligned.
      out += c < 2 ? fmt::format("{:<{}}", line[c], width[c]) : fmt::format("{:>{}}", line[c], width[c]);
      if (c + 1 < line.size()) out += "  ";
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out;
  };
  std::string out = format_line(header);
  for (const auto& line : cells) {
    out += '\n';
    out += format_line(line);
  }
  for (const auto& row : table.rows()) {
    if (!row.error().empty() && row.state() == v1::FAILED) out += fmt::format("\n{}: {}", row.job_id(), row.error());
  }
  return out;
}

}  // namespace sonodem::cli
