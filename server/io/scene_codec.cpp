#include "io/scene_codec.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "plan/scene_caps.hpp"
#include "plan/validation.hpp"

namespace sonodem::io {
namespace {

std::atomic<std::uint64_t> json_parses{0};
std::atomic<std::uint64_t> preparations{0};

// Copies an optional proto scalar onto a solver field only when the
// message has it, so unset fields keep the solver's default.
#define SONODEM_TAKE(msg, field, dst) \
  if ((msg).has_##field()) (dst) = (msg).field()

Vec3 from_proto(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

v1::Vector3 to_proto(const Vec3& v) {
  v1::Vector3 p;
  p.set_x(v.x);
  p.set_y(v.y);
  p.set_z(v.z);
  return p;
}

}  // namespace

v1::Scene parse_scene_json(const std::string& json) {
  json_parses.fetch_add(1, std::memory_order_relaxed);
  v1::Scene scene;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;  // a typo must not pass silently
  const auto status = google::protobuf::util::JsonStringToMessage(json, &scene, options);
  if (!status.ok()) throw SceneFormatError(fmt::format("scene JSON: {}", status.message().as_string()));
  return scene;
}

std::string scene_to_json(const v1::Scene& scene, bool pretty) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.preserve_proto_field_names = true;
  const auto status = google::protobuf::util::MessageToJsonString(scene, &out, options);
  if (!status.ok()) throw std::runtime_error(fmt::format("scene to JSON: {}", status.message().as_string()));
  return out;
}

Scene scene_from_proto(const v1::Scene& p) {
  Scene s;
  s.name = p.name();
  s.description = p.description();
  SONODEM_TAKE(p, end_time_s, s.end_time_s);

  const auto& m = p.melt();
  SONODEM_TAKE(m, density_kg_m3, s.melt.density_kg_m3);
  SONODEM_TAKE(m, sound_speed_m_s, s.melt.sound_speed_m_s);
  SONODEM_TAKE(m, viscosity_pa_s, s.melt.viscosity_pa_s);
  SONODEM_TAKE(m, surface_tension_n_m, s.melt.surface_tension_n_m);
  SONODEM_TAKE(m, vapour_pressure_pa, s.melt.vapour_pressure_pa);
  SONODEM_TAKE(m, ambient_pressure_pa, s.melt.ambient_pressure_pa);
  SONODEM_TAKE(m, bulk_modulus_pa, s.melt.bulk_modulus_pa);
  SONODEM_TAKE(m, temperature_k, s.melt.temperature_k);

  const auto& b = p.bubbles();
  SONODEM_TAKE(b, equilibrium_radius_m, s.bubbles.equilibrium_radius_m);
  SONODEM_TAKE(b, polytropic_exponent, s.bubbles.polytropic_exponent);
  SONODEM_TAKE(b, initial_radius_m, s.bubbles.initial_radius_m);
  SONODEM_TAKE(b, initial_wall_velocity_m_s, s.bubbles.initial_wall_velocity_m_s);
  SONODEM_TAKE(b, number_density_per_m3, s.bubbles.number_density_per_m3);
  SONODEM_TAKE(b.region(), r_min_m, s.bubbles.region.r_min_m);
  SONODEM_TAKE(b.region(), r_max_m, s.bubbles.region.r_max_m);
  SONODEM_TAKE(b.region(), z_min_m, s.bubbles.region.z_min_m);
  SONODEM_TAKE(b.region(), z_max_m, s.bubbles.region.z_max_m);

  SONODEM_TAKE(p.crucible(), radius_m, s.crucible.radius_m);
  SONODEM_TAKE(p.crucible(), liquid_height_m, s.crucible.liquid_height_m);
  SONODEM_TAKE(p.sonotrode(), tip_radius_m, s.sonotrode.tip_radius_m);
  SONODEM_TAKE(p.sonotrode(), immersion_depth_m, s.sonotrode.immersion_depth_m);
  SONODEM_TAKE(p.sonotrode(), frequency_hz, s.sonotrode.frequency_hz);
  SONODEM_TAKE(p.sonotrode(), amplitude_m, s.sonotrode.amplitude_m);
  const auto& na = p.numerics().acoustic();
  SONODEM_TAKE(na, grid_spacing_m, s.numerics.acoustic.grid_spacing_m);
  SONODEM_TAKE(na, spatial_order, s.numerics.acoustic.spatial_order);
  SONODEM_TAKE(na, time_scheme, s.numerics.acoustic.time_scheme);
  SONODEM_TAKE(na, courant_fraction, s.numerics.acoustic.courant_fraction);
  SONODEM_TAKE(na, time_step_s, s.numerics.acoustic.time_step_s);
  for (const auto& probe : p.outputs().probes()) s.outputs.probes.push_back({probe.name(), probe.r_m(), probe.z_m()});
  SONODEM_TAKE(p.outputs(), probe_samples_per_period, s.outputs.probe_samples_per_period);
  SONODEM_TAKE(p.outputs(), peak_valley_cluster, s.outputs.peak_valley_cluster);
  s.outputs.field_snapshot_times_s.assign(p.outputs().field_snapshot_times_s().begin(),
                                          p.outputs().field_snapshot_times_s().end());

  const auto& d = p.drive();
  SONODEM_TAKE(d, static_pressure_pa, s.drive.static_pressure_pa);
  switch (d.waveform_case()) {
    case v1::PressureDrive::kHarmonic:
      s.drive.waveform = PressureDrive::Waveform::kHarmonic;
      SONODEM_TAKE(d.harmonic(), amplitude_pa, s.drive.harmonic.amplitude_pa);
      SONODEM_TAKE(d.harmonic(), frequency_hz, s.drive.harmonic.frequency_hz);
      SONODEM_TAKE(d.harmonic(), phase_rad, s.drive.harmonic.phase_rad);
      break;
    case v1::PressureDrive::kTable:
      s.drive.waveform = PressureDrive::Waveform::kTable;
      s.drive.table.time_s.assign(d.table().time_s().begin(), d.table().time_s().end());
      s.drive.table.pressure_pa.assign(d.table().pressure_pa().begin(), d.table().pressure_pa().end());
      break;
    case v1::PressureDrive::WAVEFORM_NOT_SET:
      s.drive.waveform = PressureDrive::Waveform::kNone;
      break;
  }

  SONODEM_TAKE(p.effects(), bubbles, s.effects.bubbles);
  SONODEM_TAKE(p.effects(), acoustic, s.effects.acoustic);
  SONODEM_TAKE(p.effects(), dem, s.effects.dem);
  SONODEM_TAKE(p.effects(), normal_contact, s.effects.normal_contact);
  SONODEM_TAKE(p.effects(), tangential_contact, s.effects.tangential_contact);
  s.effects.fluid_forces.assign(p.effects().fluid_forces().begin(), p.effects().fluid_forces().end());

  const auto& pm = p.particles();
  SONODEM_TAKE(pm, radius_m, s.particles.radius_m);
  SONODEM_TAKE(pm, youngs_modulus_pa, s.particles.youngs_modulus_pa);
  SONODEM_TAKE(pm, poisson_ratio, s.particles.poisson_ratio);
  SONODEM_TAKE(pm, density_kg_m3, s.particles.density_kg_m3);
  SONODEM_TAKE(pm, friction_coefficient, s.particles.friction_coefficient);
  SONODEM_TAKE(pm, surface_energy_j_m2, s.particles.surface_energy_j_m2);
  SONODEM_TAKE(pm, release_time_s, s.particles.release_time_s);
  for (const auto& e : pm.explicit_particles()) {
    ExplicitParticle x;
    x.position_m = from_proto(e.position_m());
    x.velocity_m_s = from_proto(e.velocity_m_s());
    x.angular_velocity_rad_s = from_proto(e.angular_velocity_rad_s());
    SONODEM_TAKE(e, radius_m, x.radius_m);
    s.particles.explicit_particles.push_back(x);
  }

  if (p.has_clusters()) {
    const auto& c = p.clusters();
    s.clusters.present = true;
    SONODEM_TAKE(c, packing, s.clusters.packing);
    SONODEM_TAKE(c, particle_count, s.clusters.particle_count);
    SONODEM_TAKE(c, seed, s.clusters.seed);
    SONODEM_TAKE(c.grid(), rows, s.clusters.grid.rows);
    SONODEM_TAKE(c.grid(), columns, s.clusters.grid.columns);
    SONODEM_TAKE(c.grid(), first_column_x_m, s.clusters.grid.first_column_x_m);
    SONODEM_TAKE(c.grid(), first_row_y_m, s.clusters.grid.first_row_y_m);
    SONODEM_TAKE(c.grid(), column_spacing_m, s.clusters.grid.column_spacing_m);
    SONODEM_TAKE(c.grid(), row_spacing_m, s.clusters.grid.row_spacing_m);
    for (const auto& v : c.centres_m()) s.clusters.centres_m.push_back(from_proto(v));
  }

  const auto& pulse = p.pulse();
  switch (pulse.signal_case()) {
    case v1::Pulse::kConstantVelocityMS:
      s.pulse.signal = Pulse::Signal::kConstant;
      s.pulse.constant_velocity_m_s = pulse.constant_velocity_m_s();
      break;
    case v1::Pulse::kTable:
      s.pulse.signal = Pulse::Signal::kTable;
      s.pulse.table_time_s.assign(pulse.table().time_s().begin(), pulse.table().time_s().end());
      s.pulse.table_velocity_m_s.assign(pulse.table().velocity_m_s().begin(), pulse.table().velocity_m_s().end());
      s.pulse.table_acceleration_m_s2.assign(pulse.table().acceleration_m_s2().begin(),
                                             pulse.table().acceleration_m_s2().end());
      break;
    case v1::Pulse::kJobTrace:  // resolved into a table before this (io/job_trace.hpp); prepare() refuses it
    case v1::Pulse::SIGNAL_NOT_SET:
      break;
  }
  SONODEM_TAKE(pulse, bubble_radius_m, s.pulse.bubble_radius_m);

  const auto& nd = p.numerics().dem();
  SONODEM_TAKE(nd, time_step_fraction, s.numerics.dem.time_step_fraction);
  SONODEM_TAKE(nd, skin_fraction, s.numerics.dem.skin_fraction);
  SONODEM_TAKE(nd, normal_damping_ratio, s.numerics.dem.normal_damping_ratio);
  SONODEM_TAKE(nd, void_fraction, s.numerics.dem.void_fraction);

  const auto& nb = p.numerics().bubble();
  SONODEM_TAKE(nb, relative_tolerance, s.numerics.bubble.relative_tolerance);
  SONODEM_TAKE(nb, initial_step_s, s.numerics.bubble.initial_step_s);
  SONODEM_TAKE(nb, min_step_s, s.numerics.bubble.min_step_s);
  SONODEM_TAKE(nb, max_step_s, s.numerics.bubble.max_step_s);
  SONODEM_TAKE(nb, max_step_count, s.numerics.bubble.max_step_count);

  SONODEM_TAKE(p.outputs(), sample_interval_s, s.outputs.sample_interval_s);
  SONODEM_TAKE(p.outputs(), samples_per_period, s.outputs.samples_per_period);
  SONODEM_TAKE(p.outputs(), dem_sample_interval_s, s.outputs.dem_sample_interval_s);
  s.outputs.snapshot_times_s.assign(p.outputs().snapshot_times_s().begin(), p.outputs().snapshot_times_s().end());
  return s;
}

#undef SONODEM_TAKE

v1::Scene scene_to_proto(const Scene& s) {
  v1::Scene p;
  p.set_name(s.name);
  p.set_description(s.description);
  p.set_end_time_s(s.end_time_s);

  auto* m = p.mutable_melt();
  m->set_density_kg_m3(s.melt.density_kg_m3);
  m->set_sound_speed_m_s(s.melt.sound_speed_m_s);
  m->set_viscosity_pa_s(s.melt.viscosity_pa_s);
  m->set_surface_tension_n_m(s.melt.surface_tension_n_m);
  m->set_vapour_pressure_pa(s.melt.vapour_pressure_pa);
  m->set_ambient_pressure_pa(s.melt.ambient_pressure_pa);
  m->set_bulk_modulus_pa(s.melt.bulk_modulus_pa);
  m->set_temperature_k(s.melt.temperature_k);

  auto* b = p.mutable_bubbles();
  b->set_equilibrium_radius_m(s.bubbles.equilibrium_radius_m);
  b->set_polytropic_exponent(s.bubbles.polytropic_exponent);
  b->set_initial_radius_m(s.bubbles.initial_radius_m);
  b->set_initial_wall_velocity_m_s(s.bubbles.initial_wall_velocity_m_s);
  b->set_number_density_per_m3(s.bubbles.number_density_per_m3);
  {
    const Region& r = s.bubbles.region;
    if (!std::isnan(r.r_min_m)) b->mutable_region()->set_r_min_m(r.r_min_m);
    if (!std::isnan(r.r_max_m)) b->mutable_region()->set_r_max_m(r.r_max_m);
    if (!std::isnan(r.z_min_m)) b->mutable_region()->set_z_min_m(r.z_min_m);
    if (!std::isnan(r.z_max_m)) b->mutable_region()->set_z_max_m(r.z_max_m);
  }
  p.mutable_crucible()->set_radius_m(s.crucible.radius_m);
  p.mutable_crucible()->set_liquid_height_m(s.crucible.liquid_height_m);
  p.mutable_sonotrode()->set_tip_radius_m(s.sonotrode.tip_radius_m);
  p.mutable_sonotrode()->set_immersion_depth_m(s.sonotrode.immersion_depth_m);
  p.mutable_sonotrode()->set_frequency_hz(s.sonotrode.frequency_hz);
  p.mutable_sonotrode()->set_amplitude_m(s.sonotrode.amplitude_m);
  {
    auto* na = p.mutable_numerics()->mutable_acoustic();
    na->set_grid_spacing_m(s.numerics.acoustic.grid_spacing_m);
    na->set_spatial_order(s.numerics.acoustic.spatial_order);
    na->set_time_scheme(s.numerics.acoustic.time_scheme);
    na->set_courant_fraction(s.numerics.acoustic.courant_fraction);
    if (!std::isnan(s.numerics.acoustic.time_step_s)) na->set_time_step_s(s.numerics.acoustic.time_step_s);
  }

  auto* d = p.mutable_drive();
  d->set_static_pressure_pa(s.drive.static_pressure_pa);
  switch (s.drive.waveform) {
    case PressureDrive::Waveform::kHarmonic: {
      auto* h = d->mutable_harmonic();
      h->set_amplitude_pa(s.drive.harmonic.amplitude_pa);
      h->set_frequency_hz(s.drive.harmonic.frequency_hz);
      h->set_phase_rad(s.drive.harmonic.phase_rad);
      break;
    }
    case PressureDrive::Waveform::kTable: {
      auto* t = d->mutable_table();
      for (double v : s.drive.table.time_s) t->add_time_s(v);
      for (double v : s.drive.table.pressure_pa) t->add_pressure_pa(v);
      break;
    }
    case PressureDrive::Waveform::kNone: break;
  }

  auto* e = p.mutable_effects();
  e->set_bubbles(s.effects.bubbles);
  e->set_acoustic(s.effects.acoustic);
  e->set_dem(s.effects.dem);
  e->set_normal_contact(s.effects.normal_contact);
  e->set_tangential_contact(s.effects.tangential_contact);
  for (const auto& f : s.effects.fluid_forces) e->add_fluid_forces(f);

  auto* pm = p.mutable_particles();
  pm->set_radius_m(s.particles.radius_m);
  pm->set_youngs_modulus_pa(s.particles.youngs_modulus_pa);
  pm->set_poisson_ratio(s.particles.poisson_ratio);
  pm->set_density_kg_m3(s.particles.density_kg_m3);
  pm->set_friction_coefficient(s.particles.friction_coefficient);
  pm->set_surface_energy_j_m2(s.particles.surface_energy_j_m2);
  pm->set_release_time_s(s.particles.release_time_s);
  for (const auto& x : s.particles.explicit_particles) {
    auto* ep = pm->add_explicit_particles();
    *ep->mutable_position_m() = to_proto(x.position_m);
    *ep->mutable_velocity_m_s() = to_proto(x.velocity_m_s);
    *ep->mutable_angular_velocity_rad_s() = to_proto(x.angular_velocity_rad_s);
    ep->set_radius_m(x.radius_m);
  }

  if (s.clusters.present) {
    auto* c = p.mutable_clusters();
    c->set_packing(s.clusters.packing);
    c->set_particle_count(s.clusters.particle_count);
    c->set_seed(s.clusters.seed);
    if (s.clusters.centres_m.empty()) {
      auto* g = c->mutable_grid();
      g->set_rows(s.clusters.grid.rows);
      g->set_columns(s.clusters.grid.columns);
      g->set_first_column_x_m(s.clusters.grid.first_column_x_m);
      g->set_first_row_y_m(s.clusters.grid.first_row_y_m);
      g->set_column_spacing_m(s.clusters.grid.column_spacing_m);
      g->set_row_spacing_m(s.clusters.grid.row_spacing_m);
    }
    for (const auto& v : s.clusters.centres_m) *c->add_centres_m() = to_proto(v);
  }

  auto* pulse = p.mutable_pulse();
  switch (s.pulse.signal) {
    case Pulse::Signal::kConstant: pulse->set_constant_velocity_m_s(s.pulse.constant_velocity_m_s); break;
    case Pulse::Signal::kTable:
      for (double v : s.pulse.table_time_s) pulse->mutable_table()->add_time_s(v);
      for (double v : s.pulse.table_velocity_m_s) pulse->mutable_table()->add_velocity_m_s(v);
      for (double a : s.pulse.table_acceleration_m_s2) pulse->mutable_table()->add_acceleration_m_s2(a);
      break;
    case Pulse::Signal::kNone: break;
  }
  if (!std::isnan(s.pulse.bubble_radius_m)) pulse->set_bubble_radius_m(s.pulse.bubble_radius_m);

  auto* nd = p.mutable_numerics()->mutable_dem();
  nd->set_time_step_fraction(s.numerics.dem.time_step_fraction);
  nd->set_skin_fraction(s.numerics.dem.skin_fraction);
  nd->set_normal_damping_ratio(s.numerics.dem.normal_damping_ratio);
  nd->set_void_fraction(s.numerics.dem.void_fraction);

  auto* nb = p.mutable_numerics()->mutable_bubble();
  nb->set_relative_tolerance(s.numerics.bubble.relative_tolerance);
  nb->set_initial_step_s(s.numerics.bubble.initial_step_s);
  nb->set_min_step_s(s.numerics.bubble.min_step_s);
  if (!std::isnan(s.numerics.bubble.max_step_s)) nb->set_max_step_s(s.numerics.bubble.max_step_s);
  nb->set_max_step_count(s.numerics.bubble.max_step_count);

  auto* o = p.mutable_outputs();
  if (!std::isnan(s.outputs.sample_interval_s)) o->set_sample_interval_s(s.outputs.sample_interval_s);
  o->set_samples_per_period(s.outputs.samples_per_period);
  if (!std::isnan(s.outputs.dem_sample_interval_s)) o->set_dem_sample_interval_s(s.outputs.dem_sample_interval_s);
  for (double t : s.outputs.snapshot_times_s) o->add_snapshot_times_s(t);
  for (const auto& probe : s.outputs.probes) {
    auto* pp = o->add_probes();
    pp->set_name(probe.name);
    pp->set_r_m(probe.r_m);
    pp->set_z_m(probe.z_m);
  }
  o->set_probe_samples_per_period(s.outputs.probe_samples_per_period);
  for (double t : s.outputs.field_snapshot_times_s) o->add_field_snapshot_times_s(t);
  o->set_peak_valley_cluster(s.outputs.peak_valley_cluster);
  return p;
}

namespace {

// Protobuf's JSON printer writes a negative zero as "-0", which its parser
// reads back as +0 (an integer token, converted), so a canonical scene with
// -0.0 anywhere would not be a fixed point of JSON: the stored canonical
// text and the scene parsed back from it would differ (found by
// tests/fuzz/fuzz_scene.cpp). A zero's sign means nothing in a scene, so
// admission writes every -0.0 of the message as +0.0. True when it changed
// something.
bool clear_negative_zeros(google::protobuf::Message& m) {
  namespace pb = google::protobuf;
  const pb::Reflection* r = m.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  bool changed = false;
  for (const pb::FieldDescriptor* f : fields) {
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        if (f->is_repeated()) {
          for (int i = 0; i < r->FieldSize(m, f); ++i) {
            const double v = r->GetRepeatedDouble(m, f, i);
            if (v == 0.0 && std::signbit(v)) {
              r->SetRepeatedDouble(&m, f, i, 0.0);
              changed = true;
            }
          }
        } else if (const double v = r->GetDouble(m, f); v == 0.0 && std::signbit(v)) {
          r->SetDouble(&m, f, 0.0);
          changed = true;
        }
        break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT:
        if (f->is_repeated()) {
          for (int i = 0; i < r->FieldSize(m, f); ++i) {
            const float v = r->GetRepeatedFloat(m, f, i);
            if (v == 0.0f && std::signbit(v)) {
              r->SetRepeatedFloat(&m, f, i, 0.0f);
              changed = true;
            }
          }
        } else if (const float v = r->GetFloat(m, f); v == 0.0f && std::signbit(v)) {
          r->SetFloat(&m, f, 0.0f);
          changed = true;
        }
        break;
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        if (f->is_repeated()) {
          for (int i = 0; i < r->FieldSize(m, f); ++i) changed |= clear_negative_zeros(*r->MutableRepeatedMessage(&m, f, i));
        } else {
          changed |= clear_negative_zeros(*r->MutableMessage(&m, f));
        }
        break;
      default: break;
    }
  }
  return changed;
}

FieldViolation unresolved_job_trace() {
  return {"pulse.job_trace", "unresolved", "a table (resolved from the named job's results)",
          "the server, or `sonodem run` for a result_file, reads the trace before validation"};
}

}  // namespace

PreparedScene prepare(const v1::Scene& scene) {
  preparations.fetch_add(1, std::memory_order_relaxed);
  PreparedScene out;
  if (scene.pulse().signal_case() == v1::Pulse::kJobTrace) {
    out.violations.push_back(unresolved_job_trace());
    return out;
  }
  out.resolved = scene_from_proto(scene);
  out.violations = prepare_scene(out.resolved);
  // The table's source is the one string the solver's scene does not
  // carry: capped here as scene_caps caps the others.
  if (scene.pulse().has_table()) {
    const std::string& source = scene.pulse().table().source();
    if (source.size() > kMaxTableSourceChars || !valid_utf8(source)) {
      out.violations.push_back({"pulse.table.source", fmt::format("{} bytes", source.size()),
                                fmt::format("<= {} characters of UTF-8", kMaxTableSourceChars), ""});
    }
  }
  if (out.violations.empty()) {
    out.validated = scene_to_proto(out.resolved);
    if (scene.pulse().has_table() && !scene.pulse().table().source().empty())
      out.validated.mutable_pulse()->mutable_table()->set_source(scene.pulse().table().source());
    // The run gets what a restored job gets (restore_prepared of the
    // canonical scene), zeros' signs included.
    if (clear_negative_zeros(out.validated)) out.resolved = scene_from_proto(out.validated);
    out.canonical_json = scene_to_json(out.validated, /*pretty=*/false);
  }
  return out;
}

PreparedScene restore_prepared(const v1::Scene& validated, std::string canonical_json) {
  PreparedScene out;
  if (validated.pulse().signal_case() == v1::Pulse::kJobTrace) {
    out.violations.push_back(unresolved_job_trace());
    return out;
  }
  out.resolved = scene_from_proto(validated);
  out.validated = validated;
  out.canonical_json = std::move(canonical_json);
  return out;
}

CodecCounts codec_counts() {
  return {json_parses.load(std::memory_order_relaxed), preparations.load(std::memory_order_relaxed)};
}

namespace {

// A violation may echo what the scene holds (a probe's name, a keyword),
// and that may not be UTF-8 in a scene built in-process (the JSON and wire
// parsers refuse such strings); the refusal goes to the client as proto3
// strings, whose parse refuses such text, so the client would lose every
// violation (found by tests/unit/test_scene_fuzz.cpp). Bytes that start no
// well-formed character are written as \xNN.
std::string utf8_or_escaped(const std::string& text) {
  if (valid_utf8(text)) return text;
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    const std::size_t length = c < 0x80 ? 1 : (c & 0xe0) == 0xc0 ? 2 : (c & 0xf0) == 0xe0 ? 3 : (c & 0xf8) == 0xf0 ? 4 : 0;
    if (length > 0 && valid_utf8(text.substr(i, length))) {
      out.append(text, i, length);
      i += length;
    } else {
      out += fmt::format("\\x{:02X}", c);
      ++i;
    }
  }
  return out;
}

}  // namespace

v1::FieldViolation to_proto(const FieldViolation& v) {
  v1::FieldViolation p;
  p.set_field(utf8_or_escaped(v.field));
  p.set_value(utf8_or_escaped(v.value));
  p.set_valid_range(utf8_or_escaped(v.valid_range));
  p.set_description(utf8_or_escaped(v.description));
  return p;
}

std::string describe(const FieldViolations& violations) {
  std::string out;
  for (const auto& v : violations) {
    out += fmt::format("{} = {}: valid {}", v.field, v.value, v.valid_range);
    if (!v.description.empty()) out += fmt::format(" ({})", v.description);
    out += '\n';
  }
  if (!out.empty()) out.pop_back();
  return out;
}

}  // namespace sonodem::io
