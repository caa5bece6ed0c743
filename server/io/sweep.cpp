#include "io/sweep.hpp"

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <tuple>

namespace sonodem::io {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

std::string text(double v) { return fmt::format("{}", v); }

bool is_numeric(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

bool is_integer(const FieldDescriptor* f) {
  return f->cpp_type() != FieldDescriptor::CPPTYPE_DOUBLE && f->cpp_type() != FieldDescriptor::CPPTYPE_FLOAT;
}

// The range an integer field holds, as doubles (exact for the 32-bit
// types; for the 64-bit ones the nearest doubles inside the range).
std::pair<double, double> integer_range(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      return {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()};
    case FieldDescriptor::CPPTYPE_UINT32:
      return {0, std::numeric_limits<std::uint32_t>::max()};
    case FieldDescriptor::CPPTYPE_INT64:
      return {-9.2233720368547748e18, 9.2233720368547748e18};
    default:
      return {0, 1.8446744073709550e19};
  }
}

std::string type_word(const FieldDescriptor* f) {
  if (f->is_repeated()) return "a list";
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_STRING: return "text";
    case FieldDescriptor::CPPTYPE_BOOL: return "a true/false flag";
    case FieldDescriptor::CPPTYPE_ENUM: return "an enum";
    case FieldDescriptor::CPPTYPE_MESSAGE: return "a group of fields";
    default: return "a number";
  }
}

// Whether a message type holds anything a sweep can reach.
bool has_sweepable(const Descriptor* d, int depth = 0) {
  if (depth > 8) return false;
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    if (is_numeric(f)) return true;
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE && has_sweepable(f->message_type(), depth + 1)) return true;
  }
  return false;
}

// What a sweep can name directly under a message: numeric fields, and
// groups that hold some (with a trailing ".").
std::string sweepable_names(const Descriptor* d) {
  std::string out;
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated() || f->name() == "sweep") continue;
    std::string name;
    if (is_numeric(f)) name = f->name();
    else if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE && has_sweepable(f->message_type())) name = f->name() + ".";
    if (name.empty()) continue;
    out += (out.empty() ? "" : ", ") + name;
  }
  return out;
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

// A resolved sweep field: the descriptors from Scene down to the number.
struct FieldPath {
  std::vector<const FieldDescriptor*> steps;
  std::string canonical;  // snake_case names joined by "."
};

// Resolves "particles.surface_energy_j_m2" (or lowerCamelCase parts) to
// descriptors, or explains why not.
std::optional<FieldPath> resolve(const std::string& path, const std::string& where, FieldViolations& out) {
  const std::string example = "a numeric scene field, e.g. particles.surface_energy_j_m2";
  if (path.empty()) {
    out.push_back({where, "\"\"", example, "the field to sweep is empty"});
    return std::nullopt;
  }
  FieldPath resolved;
  const Descriptor* message = v1::Scene::descriptor();
  std::string walked;  // the canonical path so far
  const auto parts = split_path(path);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const FieldDescriptor* f = part.empty() ? nullptr : message->FindFieldByName(part);
    if (f == nullptr && !part.empty()) f = message->FindFieldByCamelcaseName(part);
    const std::string scope = walked.empty() ? std::string("the scene") : walked;
    if (f == nullptr || f->name() == "sweep") {
      out.push_back({where, path, fmt::format("one of [{}] under {}", sweepable_names(message), scope),
                     fmt::format("{} has no field '{}'", scope, part)});
      return std::nullopt;
    }
    walked += (walked.empty() ? "" : ".") + f->name();
    resolved.steps.push_back(f);
    const bool last = i + 1 == parts.size();
    if (f->is_repeated()) {
      out.push_back({where, path, "a numeric field outside lists",
                     fmt::format("{} is a list; its entries cannot be swept", walked)});
      return std::nullopt;
    }
    if (!last) {
      if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
        out.push_back({where, path, fmt::format("a numeric field; {} has no fields under it", walked),
                       fmt::format("{} is {}", walked, type_word(f))});
        return std::nullopt;
      }
      message = f->message_type();
      continue;
    }
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      out.push_back({where, path, fmt::format("one of [{}] under {}", sweepable_names(f->message_type()), walked),
                     fmt::format("{} is a group of fields, not a number", walked)});
      return std::nullopt;
    }
    if (!is_numeric(f)) {
      out.push_back({where, path, "a numeric field (only numbers can be swept)",
                     fmt::format("{} is {}", walked, type_word(f))});
      return std::nullopt;
    }
  }
  resolved.canonical = walked;
  return resolved;
}

// A oneof on the path whose case the base scene already set to another
// member: sweeping would silently replace that choice (a table drive by a
// harmonic one, say).
std::optional<std::string> oneof_conflict(const v1::Scene& base, const FieldPath& path) {
  const Message* message = &base;
  std::string walked;
  for (const FieldDescriptor* f : path.steps) {
    const auto* reflection = message->GetReflection();
    if (const auto* oneof = f->real_containing_oneof()) {
      const FieldDescriptor* set = reflection->GetOneofFieldDescriptor(*message, oneof);
      if (set != nullptr && set != f) {
        const std::string prefix = walked.empty() ? "" : walked + ".";
        return fmt::format("the scene sets {}{} (one of {}{}), which sweeping {} would replace", prefix,
                           set->name(), prefix, oneof->name(), path.canonical);
      }
    }
    walked += (walked.empty() ? "" : ".") + f->name();
    if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) break;
    message = &reflection->GetMessage(*message, f);
  }
  return std::nullopt;
}

void set_value(v1::Scene& scene, const FieldPath& path, double value) {
  Message* message = &scene;
  for (std::size_t i = 0; i + 1 < path.steps.size(); ++i) {
    message = message->GetReflection()->MutableMessage(message, path.steps[i]);
  }
  const FieldDescriptor* f = path.steps.back();
  const auto* r = message->GetReflection();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(message, f, value); break;
    case FieldDescriptor::CPPTYPE_FLOAT: r->SetFloat(message, f, static_cast<float>(value)); break;
    case FieldDescriptor::CPPTYPE_INT32: r->SetInt32(message, f, static_cast<std::int32_t>(value)); break;
    case FieldDescriptor::CPPTYPE_INT64: r->SetInt64(message, f, static_cast<std::int64_t>(value)); break;
    case FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(message, f, static_cast<std::uint32_t>(value)); break;
    case FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(message, f, static_cast<std::uint64_t>(value)); break;
    default: break;  // resolve() admits numbers only
  }
}

// Checks one parameter's values; false if any is unusable.
bool check_values(const v1::SweepParameter& p, const FieldPath& path, const std::string& where,
                  FieldViolations& out) {
  if (p.values().empty()) {
    out.push_back({where + ".values", "[]", "at least 1 value", fmt::format("no values given for {}", path.canonical)});
    return false;
  }
  bool ok = true;
  const FieldDescriptor* f = path.steps.back();
  std::set<double> seen;
  for (int j = 0; j < p.values_size(); ++j) {
    const double v = p.values(j);
    const std::string at = fmt::format("{}.values[{}]", where, j);
    if (!std::isfinite(v)) {
      out.push_back({at, text(v), "a finite number", fmt::format("{} = {}", path.canonical, text(v))});
      ok = false;
      continue;
    }
    if (is_integer(f)) {
      const auto [lo, hi] = integer_range(f);
      if (std::floor(v) != v || v < lo || v > hi) {
        out.push_back({at, text(v), fmt::format("a whole number in [{}, {}]", text(lo), text(hi)),
                       fmt::format("{} is an integer field", path.canonical)});
        ok = false;
        continue;
      }
    }
    if (!seen.insert(v).second) {
      out.push_back({at, text(v), "distinct values",
                     fmt::format("{} = {} is listed twice (the child would run twice)", path.canonical, text(v))});
      ok = false;
    }
  }
  return ok;
}

}  // namespace

bool has_sweep(const v1::Scene& scene, const v1::Sweep& extra) {
  return scene.sweep().parameters_size() > 0 || extra.parameters_size() > 0;
}

SweepPlan plan_sweep(const v1::Scene& scene, const v1::Sweep& extra, const std::string& extra_label) {
  SweepPlan plan;
  v1::Scene base = scene;
  base.clear_sweep();

  // Where each parameter came from, for the violation's field path.
  struct Entry {
    const v1::SweepParameter* parameter;
    std::string where;
  };
  std::vector<Entry> entries;
  for (int i = 0; i < scene.sweep().parameters_size(); ++i) {
    entries.push_back({&scene.sweep().parameters(i), fmt::format("sweep.parameters[{}]", i)});
  }
  for (int i = 0; i < extra.parameters_size(); ++i) {
    entries.push_back({&extra.parameters(i), fmt::format("{}.parameters[{}]", extra_label, i)});
  }

  std::vector<FieldPath> paths;
  std::set<std::string> fields;
  bool parameters_ok = true;
  for (const auto& e : entries) {
    auto path = resolve(e.parameter->field(), e.where + ".field", plan.violations);
    if (!path) {
      parameters_ok = false;
      continue;
    }
    if (!fields.insert(path->canonical).second) {
      plan.violations.push_back({e.where + ".field", e.parameter->field(), "each field swept once",
                                 fmt::format("{} is swept twice (put every value in one list)", path->canonical)});
      parameters_ok = false;
      continue;
    }
    if (auto conflict = oneof_conflict(base, *path)) {
      plan.violations.push_back({e.where + ".field", e.parameter->field(), "a field of the choice the scene made", *conflict});
      parameters_ok = false;
      continue;
    }
    if (!check_values(*e.parameter, *path, e.where, plan.violations)) parameters_ok = false;
    auto* p = plan.sweep.add_parameters();
    p->set_field(path->canonical);
    *p->mutable_values() = e.parameter->values();
    paths.push_back(std::move(*path));
  }
  if (!parameters_ok) return plan;

  // The product, stopping early once it is over the cap (no overflow).
  std::size_t count = 1;
  double total = 1;  // for the message only
  std::string shape;
  for (const auto& p : plan.sweep.parameters()) {
    count = std::min(count * static_cast<std::size_t>(p.values_size()), kMaxSweepChildren + 1);
    total *= p.values_size();
    shape += (shape.empty() ? "" : " x ") + std::to_string(p.values_size());
  }
  if (count > kMaxSweepChildren) {
    plan.violations.push_back({"sweep", fmt::format("{} children ({})", text(total), shape),
                               fmt::format("at most {} children", kMaxSweepChildren),
                               "the children are the product of every parameter's value count"});
    return plan;
  }

  plan.base = prepare(base);
  if (!plan.base.violations.empty()) {
    // The base scene is a normal scene; its own problems are reported as
    // such, once, not once per child.
    plan.violations = plan.base.violations;
    return plan;
  }

  std::set<std::tuple<std::string, std::string, std::string>> reported;
  for (std::size_t index = 0; index < count; ++index) {
    SweepChildPlan child;
    child.index = index;
    v1::Scene scene_k = base;
    // Mixed radix, last parameter fastest.
    std::size_t rest = index;
    std::vector<int> digits(paths.size());
    for (std::size_t i = paths.size(); i-- > 0;) {
      const auto n = static_cast<std::size_t>(plan.sweep.parameters(static_cast<int>(i)).values_size());
      digits[i] = static_cast<int>(rest % n);
      rest /= n;
    }
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const double v = plan.sweep.parameters(static_cast<int>(i)).values(digits[i]);
      set_value(scene_k, paths[i], v);
      v1::SweepValue sv;
      sv.set_field(paths[i].canonical);
      sv.set_value(v);
      child.point.push_back(std::move(sv));
    }
    child.prepared = prepare(scene_k);
    for (const auto& v : child.prepared.violations) {
      if (!reported.insert({v.field, v.value, v.valid_range}).second) continue;
      FieldViolation named = v;
      named.description = fmt::format("sweep child {} of {} ({}){}{}", index + 1, count, sweep_point_label(child.point),
                                      v.description.empty() ? "" : ": ", v.description);
      plan.violations.push_back(std::move(named));
    }
    plan.children.push_back(std::move(child));
  }
  return plan;
}

v1::Scene scene_with_sweep(const SweepPlan& plan) {
  v1::Scene scene = plan.base.validated;
  *scene.mutable_sweep() = plan.sweep;
  return scene;
}

std::string sweep_point_label(const std::vector<v1::SweepValue>& point) {
  std::string out;
  for (const auto& v : point) out += fmt::format("{}{}={}", out.empty() ? "" : ", ", v.field(), text(v.value()));
  return out;
}

std::string sweep_point_label(const google::protobuf::RepeatedPtrField<v1::SweepValue>& point) {
  return sweep_point_label(std::vector<v1::SweepValue>(point.begin(), point.end()));
}

const std::vector<std::string>& sweep_summary_keys() {
  static const std::vector<std::string> keys = {
      // Particles: how far the clusters dispersed, how many broke, when.
      "dem.d_agg_final_mean",
      "dem.d_agg_final_max",
      "dem.clusters_broken",
      "dem.breakup_time_first_s",
      "dem.max_overlap_ratio",
      // The single bubble.
      "bubble.radius_max_m",
      "bubble.radius_min_m",
      "bubble.wall_velocity_max_abs_m_s",
      "bubble.wall_mach_max",
      // The acoustic field and its bubbles.
      "acoustic.max_pressure_pa",
      "bubbles.max_wall_mach",
      "bubbles.cells_out_of_validity",
      "table.largest_swing_m_s",
  };
  return keys;
}

v1::SweepSummary make_sweep_summary(const v1::Sweep& sweep, std::vector<v1::SweepRow> rows) {
  v1::SweepSummary table;
  for (const auto& p : sweep.parameters()) table.add_fields(p.field());
  std::vector<std::string> keys;
  for (const auto& key : sweep_summary_keys()) {
    const bool any = std::any_of(rows.begin(), rows.end(), [&](const v1::SweepRow& r) { return r.summary().count(key) > 0; });
    if (any) keys.push_back(key);
  }
  for (const auto& k : keys) table.add_keys(k);
  for (auto& row : rows) {
    google::protobuf::Map<std::string, double> kept;
    for (const auto& k : keys) {
      if (auto it = row.summary().find(k); it != row.summary().end()) kept[k] = it->second;
    }
    *row.mutable_summary() = std::move(kept);
    *table.add_rows() = std::move(row);
  }
  return table;
}

}  // namespace sonodem::io
