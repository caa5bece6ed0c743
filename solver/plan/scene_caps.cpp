#include "plan/scene_caps.hpp"

#include <fmt/format.h>

#include <set>
#include <string_view>

namespace sonodem {
namespace {

void cap_size(FieldViolations& out, const std::string& field, std::size_t size, std::size_t cap,
              const char* unit) {
  if (size > cap) {
    out.push_back({field, fmt::format("{} {}", size, unit), fmt::format("<= {} {}", cap, unit),
                   "admission cap (solver/plan/scene_caps.hpp)"});
  }
}

void cap_chars(FieldViolations& out, const std::string& field, const std::string& value, std::size_t cap) {
  cap_size(out, field, value.size(), cap, "characters");
}

void cap_table(FieldViolations& out, const std::string& field, std::size_t times, std::size_t values,
               const char* values_name) {
  cap_size(out, field + ".time_s", times, kMaxTablePoints, "points");
  cap_size(out, field + "." + values_name, values, kMaxTablePoints, "points");
}

}  // namespace

bool valid_probe_name(const std::string& name) {
  if (name.empty() || name.size() > kMaxProbeNameChars) return false;
  for (const char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                    ch == '_' || ch == '-';
    if (!ok) return false;
  }
  // cluster_NNNN are the coupled scene's trace points (their own groups).
  return std::string_view(name).substr(0, 8) != "cluster_";
}

FieldViolations check_scene_caps(const Scene& s) {
  FieldViolations out;
  cap_chars(out, "name", s.name, kMaxSceneNameChars);
  cap_chars(out, "description", s.description, kMaxDescriptionChars);
  cap_chars(out, "effects.bubbles", s.effects.bubbles, kMaxKeywordChars);
  cap_chars(out, "effects.acoustic", s.effects.acoustic, kMaxKeywordChars);
  cap_chars(out, "effects.dem", s.effects.dem, kMaxKeywordChars);
  cap_chars(out, "effects.normal_contact", s.effects.normal_contact, kMaxKeywordChars);
  cap_chars(out, "effects.tangential_contact", s.effects.tangential_contact, kMaxKeywordChars);
  cap_size(out, "effects.fluid_forces", s.effects.fluid_forces.size(), kMaxFluidForces, "entries");
  if (s.effects.fluid_forces.size() <= kMaxFluidForces) {
    for (std::size_t i = 0; i < s.effects.fluid_forces.size(); ++i) {
      cap_chars(out, fmt::format("effects.fluid_forces[{}]", i), s.effects.fluid_forces[i], kMaxKeywordChars);
    }
  }
  cap_chars(out, "clusters.packing", s.clusters.packing, kMaxKeywordChars);
  cap_chars(out, "numerics.acoustic.time_scheme", s.numerics.acoustic.time_scheme, kMaxKeywordChars);

  cap_table(out, "drive.table", s.drive.table.time_s.size(), s.drive.table.pressure_pa.size(), "pressure_pa");
  cap_table(out, "pulse.table", s.pulse.table_time_s.size(), s.pulse.table_velocity_m_s.size(), "velocity_m_s");
  cap_size(out, "outputs.snapshot_times_s", s.outputs.snapshot_times_s.size(), kMaxSnapshotTimes, "times");
  cap_size(out, "outputs.field_snapshot_times_s", s.outputs.field_snapshot_times_s.size(), kMaxFieldSnapshotTimes,
           "times");
  cap_size(out, "particles.explicit_particles", s.particles.explicit_particles.size(), kMaxExplicitParticles,
           "particles");
  cap_size(out, "clusters.centres_m", s.clusters.centres_m.size(), kMaxClusterCentres, "centres");

  // The grid's counts bound every loop over its clusters (validation's
  // coupled-scene check, the cost estimate, the DEM stage): checked here,
  // before any of them runs, so a 2147483647-column grid builds nothing.
  if (s.clusters.present && s.clusters.centres_m.empty()) {
    for (const auto& [field, v] : {std::pair{"clusters.grid.rows", s.clusters.grid.rows},
                                   std::pair{"clusters.grid.columns", s.clusters.grid.columns}}) {
      if (!(v >= 1 && v <= kMaxGridRowsOrColumns)) {
        out.push_back({field, std::to_string(v), fmt::format("[1, {}]", kMaxGridRowsOrColumns), ""});
      }
    }
  }

  const auto& probes = s.outputs.probes;
  cap_size(out, "outputs.probes", probes.size(), kMaxProbes, "probes");
  if (probes.size() <= kMaxProbes) {
    // The group each probe writes: its name, or probe_NNNN when unnamed.
    std::set<std::string> groups;
    for (std::size_t i = 0; i < probes.size(); ++i) {
      const std::string& name = probes[i].name;
      const std::string field = fmt::format("outputs.probes[{}].name", i);
      if (!name.empty() && !valid_probe_name(name)) {
        out.push_back({field, name.size() > kMaxProbeNameChars ? fmt::format("{} characters", name.size()) : name,
                       fmt::format("1 to {} of [A-Za-z0-9_-], not starting with cluster_", kMaxProbeNameChars),
                       "the name is the probe's group in the result file"});
        continue;
      }
      const std::string group = name.empty() ? fmt::format("probe_{:04d}", i + 1) : name;
      if (!groups.insert(group).second) {
        out.push_back({field, group, "a name no other probe has (unnamed probe k is probe_NNNN)",
                       "two probes would write the same group of the result file"});
      }
    }
  }
  return out;
}

}  // namespace sonodem
