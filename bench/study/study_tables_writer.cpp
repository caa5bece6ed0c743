#include "study_tables_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "plan/cost_estimate.hpp"
#include "plan/study_tables.generated.hpp"

namespace sonodem::study {
namespace {

// The per-unit costs in the order of CostCoefficients.
struct CostSpec {
  const char* name;
  double CostCoefficients::*member;
};

const std::vector<CostSpec>& cost_specs() {
  static const std::vector<CostSpec> specs = {
      {"wave_leapfrog_ns_per_cell_step", &CostCoefficients::wave_leapfrog_ns_per_cell_step},
      {"wave_rk4_ns_per_cell_step", &CostCoefficients::wave_rk4_ns_per_cell_step},
      {"bubble_ns_per_substep", &CostCoefficients::bubble_ns_per_substep},
      {"bubble_collapse_factor", &CostCoefficients::bubble_collapse_factor},
      {"single_bubble_ns_per_step", &CostCoefficients::single_bubble_ns_per_step},
      {"single_bubble_steps_per_max_step", &CostCoefficients::single_bubble_steps_per_max_step},
      {"dem_ns_per_particle_step", &CostCoefficients::dem_ns_per_particle_step},
      {"dem_ns_per_contact_step", &CostCoefficients::dem_ns_per_contact_step},
  };
  return specs;
}

// The calibration prints its costs to 3 digits; they vary by far more
// than that between runs on a shared machine.
constexpr int kCostDigits = 3;
// The ladders' settings are round numbers: 6 digits undo the last bit a
// unit conversion (mm -> m) leaves, so a setting is the literal it was.
constexpr int kSettingDigits = 6;

double rounded(double x, int significant_digits) {
  return std::stod(fmt::format("{:.{}e}", x, significant_digits - 1));
}

// The shortest text that reads back as the same double.
std::string literal(double x) { return fmt::format("{}", x); }

std::string quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Words of `text` as // lines of at most 80 columns.
std::string comment(std::string_view text, std::string_view indent = "") {
  std::string out, line;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view word = text.substr(start, end - start);
    if (!line.empty() && indent.size() + 3 + line.size() + 1 + word.size() > 80) {
      out += fmt::format("{}// {}\n", indent, line);
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += word;
    start = end + 1;
  }
  if (!line.empty()) out += fmt::format("{}// {}\n", indent, line);
  return out;
}

MeasuredTable& table_named(StudyTablesFile& file, const std::string& name) {
  for (auto& t : file.tables)
    if (t.name == name) return t;
  throw std::logic_error("no table " + name);
}

std::vector<study_tables::Point> points_from_rows(const TableSpec& spec, const KnobResult& knob) {
  std::vector<const Row*> rows;
  for (const auto& r : knob.rows)
    if (r.case_name.rfind(spec.case_prefix, 0) == 0) rows.push_back(&r);
  if (rows.empty()) {
    throw std::runtime_error(
        fmt::format("table {}: knob {} has no case starting with '{}'", spec.name, knob.name, spec.case_prefix));
  }
  auto setting_of = [&](const Row& r) { return rounded(r.value_number * spec.setting_scale, kSettingDigits); };
  double against = kNaN;
  if (!std::isnan(spec.error_against_setting)) {
    for (const Row* r : rows)
      if (setting_of(*r) == spec.error_against_setting) against = r->quantity;
    if (!std::isfinite(against) || against == 0) {
      throw std::runtime_error(fmt::format("table {}: no measured quantity at the setting {:g} it is taken against",
                                           spec.name, spec.error_against_setting));
    }
  }
  std::vector<study_tables::Point> points;
  for (const Row* r : rows) {
    if (r->is_reference) continue;  // its error is 0 by construction
    const double setting = setting_of(*r);
    if (setting < spec.min_setting || setting > spec.max_setting) continue;
    const double raw = std::isnan(against) ? r->error : std::abs(r->quantity / against - 1);
    if (!std::isfinite(raw)) {
      throw std::runtime_error(
          fmt::format("table {}: the run at {} has no error ({})", spec.name, r->value, r->note));
    }
    double error = rounded(raw, spec.significant_digits);
    if (error == 0) {
      if (spec.zero_error_floor <= 0) {
        throw std::runtime_error(fmt::format("table {}: an error of 0 at {} and no floor for it", spec.name, r->value));
      }
      error = spec.zero_error_floor;
    }
    // A plateau (the same error as the next coarser setting): only the
    // coarser is kept, as the tables pasted by hand did, so interpolation
    // runs from the plateau's start to the next lower error.
    if (!points.empty() && error == points.back().error) continue;
    points.push_back({setting, error});
  }
  if (points.empty()) throw std::runtime_error(fmt::format("table {}: no rows in its range", spec.name));
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.setting < b.setting; });
  return points;
}

}  // namespace

const std::vector<TableSpec>& table_specs() {
  static const std::vector<TableSpec> specs = {
      {.name = "acoustic_grid_spacing_m",
       .knob = "acoustic_grid",
       .case_prefix = "crucible mode (1,1)",
       .description = "|f/f_exact - 1| of the crucible's mode (1,1) with the production numerics (leapfrog, order 6, "
                      "C = 0.5), by numerics.acoustic.grid_spacing_m [m].",
       .setting_scale = 1e-3},
      {.name = "acoustic_courant_fraction",
       .knob = "courant_fraction",
       .case_prefix = "crucible mode (0,2)",
       .description = "|f/f_exact - 1| of the crucible's mode (0,2) at 2.5 mm, order 6, leapfrog, by "
                      "numerics.acoustic.courant_fraction."},
      // Order 2 only: the expected errors read it for every scheme other
      // than leapfrog at order 4 or 6, as the hand-pasted number was.
      {.name = "acoustic_spatial_order",
       .knob = "stencil_order",
       .case_prefix = "crucible mode (1,1), h = 2.5 mm",
       .description = "|f/f_exact - 1| of the crucible's mode (1,1) at 2.5 mm, leapfrog, C = 0.5, by "
                      "numerics.acoustic.spatial_order (order 2 only).",
       .min_setting = 2,
       .max_setting = 2},
      // At 640 samples per period the samples hit the every-step extremes:
      // error 0, written as 1e-3 (the number the hand-pasted table held).
      {.name = "probe_samples_per_period",
       .knob = "probe_sampling",
       .case_prefix = "pressure 1 cm under the tip",
       .description = "max(|peak - peak_ref|, |valley - valley_ref|) / (peak_ref - valley_ref) of the pressure "
                      "1 cm under the tip, sampled against every acoustic step, by "
                      "outputs.probe_samples_per_period (an error of 0 written as 1e-3).",
       .zero_error_floor = 1e-3},
      {.name = "bubble_relative_tolerance",
       .knob = "bubble_tolerance",
       .case_prefix = "RP, 0.15 MPa drive",
       .description = "max |R - R_ref| / R0 of a Rayleigh-Plesset bubble at 0.15 MPa over 3 periods, against "
                      "rtol 1e-12, by numerics.bubble.relative_tolerance."},
      // 0.05 to 0.4: the range of the hand-pasted table (finer steps fall
      // on as the square; the expected errors use the nearest end there).
      {.name = "dem_time_step_hertz_impact",
       .knob = "dem_time_step",
       .case_prefix = "Hertz impact",
       .description = "|t_c / t_Hertz - 1| of a 2 m/s head-on Hertz impact, by numerics.dem.time_step_fraction "
                      "(0.05 to 0.4).",
       .min_setting = 0.05,
       .max_setting = 0.4},
      // Against the 0.1 step, to 2 digits (the chaos floor at 0.1 is
      // ~9e-6: more digits are noise); 0.1 itself, error 0, written as
      // 1e-6 (the number the hand-pasted table held).
      {.name = "dem_time_step_broken_cluster",
       .knob = "dem_time_step",
       .case_prefix = "55-particle cluster, gamma 0.2, 20 m/s",
       .description = "|D_agg / D_agg(0.1) - 1| of the 55-particle cluster broken by a 20 m/s pulse (2 us), by "
                      "numerics.dem.time_step_fraction from 0.1 to 0.4 (0.1 itself written as 1e-6).",
       .min_setting = 0.1,
       .max_setting = 0.4,
       .significant_digits = 2,
       .zero_error_floor = 1e-6,
       .error_against_setting = 0.1},
  };
  return specs;
}

std::string constant_name(const std::string& name) {
  std::string out = "k";
  bool upper = true;
  for (char c : name) {
    if (c == '_') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return out;
}

StudyTablesFile tables_from_current() {
  StudyTablesFile file;
  file.written_by = study_tables::kWrittenBy;
  file.written_on = study_tables::kWrittenOn;
  file.machine = study_tables::kMachine;
  file.note = study_tables::kNote;
  for (const TableSpec& spec : table_specs()) {
    MeasuredTable table{spec.name, "not measured yet", {}};
    for (const study_tables::Table& t : study_tables::kTables) {
      if (t.name == spec.name) {
        table.source = t.source;
        table.points.assign(t.points.begin(), t.points.end());
      }
    }
    file.tables.push_back(std::move(table));
  }
  file.costs_source = study_tables::kCostsSource;
  for (const CostSpec& spec : cost_specs()) {
    MeasuredCost cost{spec.name, kNaN};
    for (const study_tables::Cost& c : study_tables::kCosts)
      if (c.name == spec.name) cost.value = c.value;
    file.costs.push_back(cost);
  }
  return file;
}

StudyTablesFile tables_from_rows(const std::vector<KnobResult>& knobs, StudyTablesFile file,
                                 const std::string& source) {
  for (const TableSpec& spec : table_specs()) {
    const auto knob = std::find_if(knobs.begin(), knobs.end(), [&](const KnobResult& k) { return k.name == spec.knob; });
    if (knob == knobs.end()) continue;
    MeasuredTable& table = table_named(file, spec.name);
    table.points = points_from_rows(spec, *knob);
    table.source = source;
  }
  for (const KnobResult& knob : knobs) {
    if (!knob.measured_costs) continue;
    file.costs.clear();
    for (const CostSpec& spec : cost_specs()) file.costs.push_back({spec.name, rounded((*knob.measured_costs).*spec.member, kCostDigits)});
    file.costs_source = source;
  }
  return file;
}

std::string generated_source(const StudyTablesFile& file) {
  std::string out =
      "// The accuracy study's measured tables: the errors the expected errors\n"
      "// read (expected_error.cpp) and the per-unit costs of the cost model\n"
      "// (CostCoefficients, cost_estimate.hpp).\n"
      "//\n"
      "// GENERATED by bench/study/study_tables_writer.cpp: do not edit by hand.\n";
  out += comment(fmt::format("Written by `{}` on {}, {}.", file.written_by, file.written_on, file.machine));
  out += comment(file.note);
  out +=
      "// Regenerate with the full study (a few minutes; the costs want an\n"
      "// otherwise idle machine), from the repository's root:\n"
      "//   build/bench/study/sonodem-study accuracy --out build/study-accuracy --write-tables "
      "solver/plan/study_tables.generated.hpp\n"
      "// or with --knob NAME ... for those knobs' tables only, keeping the rest.\n"
      "// tests/study/test_study_tables.cpp checks that this file is what the\n"
      "// writer writes from the tables it holds.\n"
      "#pragma once\n"
      "\n"
      "#include <string_view>\n"
      "\n"
      "#include \"plan/study_tables.hpp\"\n"
      "\n"
      "namespace sonodem::study_tables {\n"
      "\n";
  out += fmt::format("inline constexpr std::string_view kWrittenBy = {};\n", quoted(file.written_by));
  out += fmt::format("inline constexpr std::string_view kWrittenOn = {};\n", quoted(file.written_on));
  out += fmt::format("inline constexpr std::string_view kMachine = {};\n", quoted(file.machine));
  out += fmt::format("inline constexpr std::string_view kNote = {};\n", quoted(file.note));
  for (const TableSpec& spec : table_specs()) {
    const MeasuredTable* table = nullptr;
    for (const auto& t : file.tables)
      if (t.name == spec.name) table = &t;
    if (!table || table->points.empty()) {
      throw std::runtime_error(fmt::format("table {} has no points: run its knob ({})", spec.name, spec.knob));
    }
    out += "\n" + comment(fmt::format("{} (knob {}): {}", spec.name, spec.knob, spec.description));
    out += fmt::format("inline constexpr Point {}[] = {{\n", constant_name(spec.name));
    for (const auto& p : table->points) out += fmt::format("    {{{}, {}}},\n", literal(p.setting), literal(p.error));
    out += "};\n";
  }
  out += "\n// Every table by name, with the study run that measured it.\n";
  out += "inline constexpr Table kTables[] = {\n";
  for (const TableSpec& spec : table_specs()) {
    const MeasuredTable& table = *std::find_if(file.tables.begin(), file.tables.end(),
                                               [&](const MeasuredTable& t) { return t.name == spec.name; });
    out += fmt::format("    {{{},\n     {},\n     {}}},\n", quoted(table.name), quoted(table.source),
                       constant_name(spec.name));
  }
  out += "};\n";
  out +=
      "\n"
      "// The cost model's per-unit costs (each described at its\n"
      "// CostCoefficients member), measured by the calibration knob.\n";
  out += fmt::format("inline constexpr std::string_view kCostsSource = {};\n", quoted(file.costs_source));
  for (const MeasuredCost& c : file.costs) {
    if (!std::isfinite(c.value)) throw std::runtime_error(fmt::format("cost {} has no value", c.name));
    out += fmt::format("inline constexpr double {} = {};\n", constant_name(c.name), literal(c.value));
  }
  out += "inline constexpr Cost kCosts[] = {\n";
  for (const MeasuredCost& c : file.costs) out += fmt::format("    {{{}, {}}},\n", quoted(c.name), constant_name(c.name));
  out +=
      "};\n"
      "\n"
      "}  // namespace sonodem::study_tables\n";
  return out;
}

}  // namespace sonodem::study
