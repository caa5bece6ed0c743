#include "plan/scene_caps.hpp"

#include <fmt/format.h>

#include <cstdint>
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
  if (value.size() <= cap && !valid_utf8(value)) {
    out.push_back({field, "(not UTF-8)", "UTF-8 text", "a scene's strings must be well-formed UTF-8"});
  }
}

void cap_table(FieldViolations& out, const std::string& field, std::size_t times, std::size_t values,
               const char* values_name) {
  cap_size(out, field + ".time_s", times, kMaxTablePoints, "points");
  cap_size(out, field + "." + values_name, values, kMaxTablePoints, "points");
}

}  // namespace

bool valid_utf8(const std::string& text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p < end) {
    const unsigned char c = *p;
    int more = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++p;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      more = 1;
      cp = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      more = 2;
      cp = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      more = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (end - p <= more) return false;
    for (int k = 1; k <= more; ++k) {
      if ((p[k] & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (p[k] & 0x3f);
    }
    static constexpr std::uint32_t kMinimum[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMinimum[more] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    p += more + 1;
  }
  return true;
}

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
  cap_size(out, "pulse.table.acceleration_m_s2", s.pulse.table_acceleration_m_s2.size(), kMaxTablePoints, "points");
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
