#include "study_command.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "study_knobs.hpp"
#include "study_tables_writer.hpp"

namespace sonodem::study {
namespace {

using Clock = std::chrono::steady_clock;

std::string number(double v, const char* spec = "{:.6g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string();
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Cases in the order their first row appears.
std::vector<std::string> case_names(const KnobResult& knob) {
  std::vector<std::string> names;
  for (const auto& r : knob.rows) {
    if (std::find(names.begin(), names.end(), r.case_name) == names.end()) names.push_back(r.case_name);
  }
  return names;
}

bool plottable(const Row& r) { return !r.is_reference && r.error > 0 && std::isfinite(r.error) && r.wall_s > 0; }

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown CPU";
}

std::string machine() { return fmt::format("{} ({} hardware threads)", cpu_model(), std::thread::hardware_concurrency()); }

std::string today_utc() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[16];
  std::strftime(text, sizeof text, "%Y-%m-%d", &utc);
  return text;
}

// Writes the solver's tables file and says on stderr, table by table,
// whether this run measured it and whether its numbers changed against
// the tables compiled into this build.
void write_tables_file(const StudyOptions& o, StudyTablesFile file, const std::string& note,
                       const std::vector<KnobResult>& ran) {
  auto knob_ran = [&](const std::string& name) {
    return std::any_of(ran.begin(), ran.end(), [&](const KnobResult& k) { return k.name == name; });
  };
  const StudyTablesFile before = tables_from_current();
  file.written_by = o.command_line;
  file.written_on = today_utc();
  file.machine = machine();
  file.note = note;
  const std::string text = generated_source(file);
  {
    std::ofstream out(o.write_tables);
    out << text;
    if (!out) throw StudyError(kExitFailed, fmt::format("cannot write {}", o.write_tables));
  }
  fmt::print(stderr, "study: wrote {}\n", o.write_tables);
  for (std::size_t i = 0; i < file.tables.size(); ++i) {
    const MeasuredTable& now = file.tables[i];
    const MeasuredTable& was = before.tables[i];
    const bool measured = knob_ran(table_specs()[i].knob);
    const bool same = now.points.size() == was.points.size() &&
                      std::equal(now.points.begin(), now.points.end(), was.points.begin(), [](auto a, auto b) {
                        return a.setting == b.setting && a.error == b.error;
                      });
    fmt::print(stderr, "  {}: {}{}\n", now.name, measured ? "measured" : "kept",
               same ? ", numbers unchanged" : ", numbers changed");
  }
  bool costs_same = file.costs.size() == before.costs.size();
  for (std::size_t i = 0; costs_same && i < file.costs.size(); ++i) costs_same = file.costs[i].value == before.costs[i].value;
  const bool costs_measured =
      std::any_of(ran.begin(), ran.end(), [](const KnobResult& k) { return k.measured_costs.has_value(); });
  fmt::print(stderr, "  per-unit costs: {}{}\n", costs_measured ? "measured" : "kept",
             costs_same ? ", numbers unchanged" : ", numbers changed");
}

std::string table_text(const KnobResult& knob) {
  std::string out = fmt::format("\n== {}: {}\n", knob.name, knob.title);
  for (const auto& name : case_names(knob)) {
    const Row* first = nullptr;
    for (const auto& r : knob.rows) if (r.case_name == name) { first = &r; break; }
    out += fmt::format("-- {}\n   error: {}; reference: {}\n", name, first->error_metric, first->reference);
    const std::string unit = first->value_unit.empty() ? "" : " [" + first->value_unit + "]";
    const std::string header = knob.value_name + unit;
    std::size_t width = std::max<std::size_t>(header.size(), 10);
    for (const auto& r : knob.rows) if (r.case_name == name) width = std::max(width, r.value.size() + 2);
    out += fmt::format("   {:<{}} {:>10} {:>10} {:>9} {:>7} {:>3}  {}\n", header, width, "error", "wall [s]", "speed-up",
                       "order", "", "note");
    for (const auto& r : knob.rows) {
      if (r.case_name != name) continue;
      const std::string marks = std::string(r.baseline ? "*" : "") + (r.pareto ? "P" : "");
      out += fmt::format("   {:<{}} {:>10} {:>10} {:>9} {:>7} {:>3}  {}\n", r.value, width,
                         std::isfinite(r.error) ? (r.is_reference ? std::string("(ref)") : fmt::format("{:.3e}", r.error))
                                                : std::string("failed"),
                         number(r.wall_s, "{:.3g}"), std::isfinite(r.speedup) ? fmt::format("{:.3g}x", r.speedup) : "",
                         number(r.observed_order, "{:.2f}"), marks, r.note);
    }
  }
  out += "   (* the baseline of the speed-ups: the finest or reference setting; P on the Pareto front of error "
         "against wall time)\n";
  for (const auto& f : knob.findings) out += "   " + f + "\n";
  return out;
}

}  // namespace

void finalize(KnobResult& knob) {
  for (const auto& name : case_names(knob)) {
    double baseline_wall = kNaN;
    for (const auto& r : knob.rows) if (r.case_name == name && r.baseline) baseline_wall = r.wall_s;
    std::vector<Row*> rows;
    for (auto& r : knob.rows) {
      if (r.case_name != name) continue;
      r.speedup = baseline_wall / r.wall_s;
      r.pareto = false;
      if (!r.is_reference && std::isfinite(r.error) && std::isfinite(r.wall_s)) rows.push_back(&r);
    }
    for (Row* a : rows) {
      bool dominated = false;
      for (const Row* b : rows) {
        if (a == b) continue;
        if (b->wall_s <= a->wall_s && b->error <= a->error && (b->wall_s < a->wall_s || b->error < a->error)) {
          dominated = true;
          break;
        }
      }
      a->pareto = !dominated;
    }
  }
}

void print_table(const KnobResult& knob, std::FILE* out) { fmt::print(out, "{}", table_text(knob)); }

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> columns = {
      "knob",  "case",       "value",          "value_number", "value_unit", "error",  "error_metric", "reference",
      "wall_s", "speedup",   "observed_order", "baseline",     "is_reference", "pareto", "note"};
  return columns;
}

void write_csv(const std::filesystem::path& file, const std::vector<KnobResult>& knobs) {
  std::ofstream out(file);
  if (!out) throw StudyError(kExitFailed, fmt::format("cannot write {}", file.string()));
  const auto& columns = csv_columns();
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  for (const auto& knob : knobs) {
    for (const auto& r : knob.rows) {
      const std::vector<std::string> fields = {knob.name,
                                               r.case_name,
                                               r.value,
                                               number(r.value_number),
                                               r.value_unit,
                                               number(r.error),
                                               r.error_metric,
                                               r.reference,
                                               number(r.wall_s),
                                               number(r.speedup),
                                               number(r.observed_order),
                                               r.baseline ? "1" : "0",
                                               r.is_reference ? "1" : "0",
                                               r.pareto ? "1" : "0",
                                               r.note};
      for (std::size_t i = 0; i < fields.size(); ++i) out << (i ? "," : "") << csv_field(fields[i]);
      out << "\n";
    }
  }
  if (!out) throw StudyError(kExitFailed, fmt::format("cannot write {}", file.string()));
}

bool plot_knob(const KnobResult& knob, const std::filesystem::path& png) {
  // Ten distinct colours: the outcome knobs have up to nine cases a plot.
  static constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                             "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  std::string pattern = (std::filesystem::temp_directory_path() / "sonodem-study-XXXXXX").string();
  if (!mkdtemp(pattern.data())) {
    fmt::print(stderr, "sonodem-study: cannot create a temporary directory for {}\n", png.string());
    return false;
  }
  const std::filesystem::path tmp = pattern;
  std::vector<std::string> plots;
  std::size_t index = 0;
  bool front_titled = false;
  for (const auto& name : case_names(knob)) {
    std::vector<const Row*> rows;
    for (const auto& r : knob.rows) if (r.case_name == name && plottable(r)) rows.push_back(&r);
    if (rows.empty()) continue;
    const std::string colour = kColours[index % std::size(kColours)];
    const auto points = tmp / fmt::format("case{}.dat", index);
    const auto front = tmp / fmt::format("case{}_front.dat", index);
    {
      std::ofstream p(points), f(front);
      std::vector<const Row*> on_front;
      for (const Row* r : rows) {
        std::string label = r->value.substr(0, r->value.find(" ("));
        for (char& c : label) if (c == '"') c = '\'';
        p << fmt::format("{:.6g} {:.6g} \"{}\"\n", r->wall_s, r->error, label);
        if (r->pareto) on_front.push_back(r);
      }
      std::sort(on_front.begin(), on_front.end(), [](const Row* a, const Row* b) { return a->wall_s < b->wall_s; });
      for (const Row* r : on_front) f << fmt::format("{:.6g} {:.6g}\n", r->wall_s, r->error);
    }
    plots.push_back(fmt::format("{} using 1:2 with points pt 6 ps 1.4 lw 1.5 lc rgb '{}' title {}",
                                gp_quote(points.string()), colour, gp_quote(name)));
    plots.push_back(fmt::format("{} using 1:2:3 with labels offset char 0.9,0.7 font ',8' tc rgb '{}' notitle",
                                gp_quote(points.string()), colour));
    bool has_front = false;
    for (const Row* r : rows) has_front = has_front || r->pareto;
    if (has_front) {
      plots.push_back(fmt::format("{} using 1:2 with linespoints pt 7 ps 1.1 lw 2 dt 2 lc rgb '{}' {}",
                                  gp_quote(front.string()), colour,
                                  front_titled ? "notitle" : "title 'Pareto front (filled, dashed)'"));
      front_titled = true;
    }
    ++index;
  }
  bool ok = true;
  if (plots.empty()) {
    fmt::print(stderr, "sonodem-study: {} has no positive errors to plot\n", knob.name);
    ok = false;
  } else {
    std::string script = fmt::format(
        "set terminal pngcairo size 1000,{} noenhanced font 'sans,10'\n"
        "set output {}\n"
        "set title {}\n"
        "set logscale xy\nset format x '%g'\nset format y '%.0e'\n"
        "set xlabel 'wall time [s] (this machine, best of repeats)'\nset ylabel 'error'\n"
        "set grid\nset key below left Left reverse\nset offsets graph 0.05, graph 0.15, graph 0.1, graph 0.1\n"
        "plot ",
        620 + 22 * index, gp_quote(png.string()), gp_quote(fmt::format("{}: {}", knob.name, knob.title)));
    for (std::size_t i = 0; i < plots.size(); ++i) script += (i ? ", \\\n     " : "") + plots[i];
    script += "\n";
    const auto script_path = tmp / "plot.gp";
    std::ofstream(script_path) << script;
    if (std::system(fmt::format("gnuplot {} 2>&1", gp_quote(script_path.string())).c_str()) != 0) {
      fmt::print(stderr, "sonodem-study: gnuplot failed to draw {}\n", png.string());
      ok = false;
    }
  }
  std::error_code ec;
  std::filesystem::remove_all(tmp, ec);
  return ok;
}

int run_accuracy_study(const StudyOptions& o) {
  if (o.tables_from_current) {
    if (o.write_tables.empty()) throw StudyError(kExitUsage, "--tables-from-current needs --write-tables FILE");
    if (o.quick || !o.knobs.empty()) throw StudyError(kExitUsage, "--tables-from-current runs no knobs");
    write_tables_file(o, tables_from_current(),
                      "No study ran: the tables compiled into this build, written back through the writer "
                      "(--tables-from-current); each table's source says which run measured its numbers.",
                      {});
    return kExitOk;
  }
  if (o.quick && !o.write_tables.empty()) {
    throw StudyError(kExitUsage, "--write-tables writes the full study's numbers: drop --quick");
  }
  const auto& specs = knob_specs();
  std::vector<const KnobSpec*> selected;
  for (const auto& name : o.knobs) {
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const KnobSpec& s) { return name == s.name; });
    if (it == specs.end()) {
      std::string valid;
      for (const auto& s : specs) valid += (valid.empty() ? "" : ", ") + std::string(s.name);
      throw StudyError(kExitUsage, fmt::format("no knob '{}'; knobs: {}", name, valid));
    }
    if (std::find(selected.begin(), selected.end(), &*it) == selected.end()) selected.push_back(&*it);
  }
  if (selected.empty()) for (const auto& s : specs) selected.push_back(&s);

  const std::filesystem::path out_dir = o.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw StudyError(kExitFailed, fmt::format("cannot create {}: {}", out_dir.string(), ec.message()));

  const auto started = Clock::now();
  std::string report = fmt::format(
      "sonodem-study accuracy{}: {} knob(s), {} thread(s), on {} ({} hardware threads); wall times are the best of "
      "repeated runs for runs under {} s, on this machine now\n",
      o.quick ? " --quick" : "", selected.size(), o.threads, cpu_model(), std::thread::hardware_concurrency(),
      o.quick ? "0.03" : "0.25");
  if (!o.json) {
    fmt::print("{}", report);
    std::fflush(stdout);
  }
  std::vector<KnobResult> results;
  std::vector<std::string> failed, files;
  for (const KnobSpec* spec : selected) {
    const auto t0 = Clock::now();
    if (!o.json) fmt::print(stderr, "study: {} ...\n", spec->name);
    KnobResult knob;
    try {
      knob = spec->run(o);
    } catch (const std::exception& e) {
      fmt::print(stderr, "sonodem-study: knob {} failed: {}\n", spec->name, e.what());
      failed.push_back(spec->name);
      continue;
    }
    finalize(knob);
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    std::string text = table_text(knob);
    text += fmt::format("   ({} took {:.1f} s)\n", knob.name, seconds);
    report += text;
    if (!o.json) {
      fmt::print("{}", text);
      std::fflush(stdout);
    }
    const auto csv = out_dir / (knob.name + ".csv");
    write_csv(csv, {knob});
    files.push_back(csv.string());
    if (o.plots && knob.name != "calibration") {
      const auto png = out_dir / (knob.name + ".png");
      if (plot_knob(knob, png)) files.push_back(png.string());
      else failed.push_back(knob.name + " (plot)");
    }
    results.push_back(std::move(knob));
  }
  const auto combined = out_dir / "study_accuracy.csv";
  write_csv(combined, results);
  files.push_back(combined.string());
  const double total = std::chrono::duration<double>(Clock::now() - started).count();
  report += fmt::format("\nstudy took {:.1f} s; results in {}\n", total, out_dir.string());
  {
    const auto summary = out_dir / "study_accuracy.txt";
    std::ofstream(summary) << report;
    files.push_back(summary.string());
  }
  // After the CSVs, so that a run whose tables cannot be written still
  // leaves its rows to look at.
  if (!o.write_tables.empty()) {
    if (results.size() < selected.size()) {
      fmt::print(stderr, "sonodem-study: not writing {}: a knob failed\n", o.write_tables);
      failed.push_back(o.write_tables);
    } else {
      try {
        write_tables_file(
            o,
            tables_from_rows(results, tables_from_current(),
                             fmt::format("measured by sonodem-study accuracy on {}, {}", today_utc(), machine())),
            "The tables (and costs) whose source names this date were measured by this run; the others were kept "
            "from the file it replaced.",
            results);
        files.push_back(o.write_tables);
      } catch (const std::exception& e) {
        fmt::print(stderr, "sonodem-study: not writing {}: {}\n", o.write_tables, e.what());
        failed.push_back(o.write_tables);
      }
    }
  }
  if (o.json) {
    std::string list;
    for (const auto& f : files) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", f);
    std::string bad;
    for (const auto& f : failed) bad += fmt::format("{}\"{}\"", bad.empty() ? "" : ", ", f);
    fmt::print("{{\"quick\": {}, \"wall_s\": {:.3f}, \"files\": [{}], \"failed\": [{}]}}\n", o.quick ? "true" : "false",
               total, list, bad);
  } else {
    fmt::print("\nstudy took {:.1f} s; CSV, PNG and the tables (study_accuracy.txt) in {}\n", total, out_dir.string());
  }
  if (!failed.empty()) {
    std::string names;
    for (const auto& f : failed) names += (names.empty() ? "" : ", ") + f;
    fmt::print(stderr, "sonodem-study: failed: {}\n", names);
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace sonodem::study
