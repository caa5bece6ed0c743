// Admission caps and per-job limits (plan/scene_caps.hpp,
// plan/job_limits.hpp; issue 11 items 2 and 6): a scene that asks for
// billions of things is refused by its sizes before anything loops over
// them, each refusal naming the field, the value and the cap; and a scene
// whose estimate passes a per-job limit is refused naming the limit and the
// option that sets it.
#include <gtest/gtest.h>

#include <climits>
#include <string>

#include "plan/cost_estimate.hpp"
#include "plan/job_limits.hpp"
#include "plan/scene_caps.hpp"
#include "plan/validation.hpp"
#include "scene/scene.hpp"
#include "support/describe_violations.hpp"

namespace sonodem {
namespace {

using test_support::describe;

// The DEM under a prescribed pulse: one 55-particle cluster.
Scene pulse_scene() {
  Scene s;
  s.end_time_s = 1e-6;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 10.0;
  return s;
}

// The acoustic stage with bubbles, on a coarse grid.
Scene crucible_scene() {
  Scene s;
  s.end_time_s = 1e-4;
  s.effects.acoustic = "linear";
  s.numerics.acoustic.grid_spacing_m = 2.5e-3;
  return s;
}

// The acoustics and the DEM together: validation traces every cluster
// centre, which it once built for the whole grid before the range check.
Scene coupled_scene() {
  Scene s = crucible_scene();
  s.effects.dem = "on";
  s.clusters.present = true;
  s.clusters.grid.first_column_x_m = 0.02;
  s.clusters.grid.first_row_y_m = -0.05;
  return s;
}

FieldViolations prepared(Scene s) { return prepare_scene(s); }

// The only violation is `field`, and its valid range mentions `range`.
void expect_only(const FieldViolations& v, const std::string& field, const std::string& range) {
  ASSERT_EQ(v.size(), 1u) << describe(v);
  EXPECT_EQ(v[0].field, field) << describe(v);
  EXPECT_NE(v[0].valid_range.find(range), std::string::npos) << describe(v);
}

TEST(AdmissionCaps, TheBaseScenesAreValid) {
  EXPECT_TRUE(prepared(pulse_scene()).empty()) << describe(prepared(pulse_scene()));
  EXPECT_TRUE(prepared(crucible_scene()).empty()) << describe(prepared(crucible_scene()));
  EXPECT_TRUE(prepared(coupled_scene()).empty()) << describe(prepared(coupled_scene()));
}

// 2147483647 columns once cost 12.5 GB and 54 s (int overflow in rows x
// columns, then every centre built); now the count is refused first. Were
// the grid built, this test would run out of memory rather than pass.
TEST(AdmissionCaps, AHugeClusterGridIsRefusedBeforeAnyCentreIsBuilt) {
  for (Scene s : {pulse_scene(), coupled_scene()}) {
    s.clusters.grid.columns = INT_MAX;
    const FieldViolations v = prepared(s);
    expect_only(v, "clusters.grid.columns", "[1, 1000]");
    EXPECT_EQ(v[0].value, "2147483647");
    s.clusters.grid.columns = 1;
    s.clusters.grid.rows = INT_MIN;
    expect_only(prepared(s), "clusters.grid.rows", "[1, 1000]");
  }
  // The largest grid allowed in both counts, 1000 x 1000 clusters of one
  // particle, passes the caps (and is then judged on its particles).
  Scene s = pulse_scene();
  s.clusters.grid.rows = 1000;
  s.clusters.grid.columns = 1000;
  s.clusters.particle_count = 1;
  s.clusters.grid.row_spacing_m = 0.0;
  s.clusters.grid.column_spacing_m = 0.0;
  EXPECT_TRUE(check_scene_caps(s).empty()) << describe(check_scene_caps(s));
}

TEST(AdmissionCaps, ProbeNamesAreGroupNamesUniqueAndWithoutSlashes) {
  Scene s = crucible_scene();
  s.outputs.probes = {{"inlet", 0.02, -0.1}, {"inlet", 0.03, -0.1}};
  FieldViolations v = prepared(s);
  expect_only(v, "outputs.probes[1].name", "a name no other probe has");
  EXPECT_EQ(v[0].value, "inlet");

  s.outputs.probes = {{"a/b", 0.02, -0.1}};
  v = prepared(s);
  expect_only(v, "outputs.probes[0].name", "[A-Za-z0-9_-]");
  EXPECT_EQ(v[0].value, "a/b");

  // An unnamed second probe is probe_0002: a first probe of that name clashes.
  s.outputs.probes = {{"probe_0002", 0.02, -0.1}, {"", 0.03, -0.1}};
  expect_only(prepared(s), "outputs.probes[1].name", "a name no other probe has");

  s.outputs.probes = {{"cluster_0001", 0.02, -0.1}};
  expect_only(prepared(s), "outputs.probes[0].name", "not starting with cluster_");

  s.outputs.probes = {{std::string(65, 'p'), 0.02, -0.1}};
  v = prepared(s);
  expect_only(v, "outputs.probes[0].name", "1 to 64");
  EXPECT_EQ(v[0].value, "65 characters");

  s.outputs.probes = {{"ok_name-1", 0.02, -0.1}, {"", 0.03, -0.1}};
  EXPECT_TRUE(prepared(s).empty()) << describe(prepared(s));
}

TEST(AdmissionCaps, EveryRepeatedFieldAndStringHasACapNamedInTheRefusal) {
  struct Case {
    const char* field;
    void (*grow)(Scene&);
    const char* cap;
  };
  const Case cases[] = {
      {"outputs.probes", [](Scene& s) { s.outputs.probes.assign(1'000'000, Probe{"", 0.02, -0.1}); }, "<= 1000 probes"},
      {"name", [](Scene& s) { s.name.assign(50'000'000, 'x'); }, "<= 256 characters"},
      {"description", [](Scene& s) { s.description.assign(70'000, 'x'); }, "<= 65536 characters"},
      {"particles.explicit_particles",
       [](Scene& s) { s.particles.explicit_particles.resize(400'000); }, "<= 10000 particles"},
      {"outputs.field_snapshot_times_s",
       [](Scene& s) { s.outputs.field_snapshot_times_s.assign(1001, 0.0); }, "<= 1000 times"},
      {"outputs.snapshot_times_s", [](Scene& s) { s.outputs.snapshot_times_s.assign(1001, 0.0); }, "<= 1000 times"},
      {"clusters.centres_m", [](Scene& s) { s.clusters.centres_m.resize(100'001); }, "<= 100000 centres"},
      {"effects.fluid_forces", [](Scene& s) { s.effects.fluid_forces.assign(17, "drag"); }, "<= 16 entries"},
      {"effects.dem", [](Scene& s) { s.effects.dem.assign(65, 'o'); }, "<= 64 characters"},
      {"clusters.packing", [](Scene& s) { s.clusters.packing.assign(65, 'f'); }, "<= 64 characters"},
  };
  for (const Case& c : cases) {
    Scene s = crucible_scene();
    c.grow(s);
    const FieldViolations v = prepared(s);
    ASSERT_EQ(v.size(), 1u) << c.field << ": " << describe(v);
    EXPECT_EQ(v[0].field, c.field);
    EXPECT_EQ(v[0].valid_range, c.cap) << c.field;
  }
  // Tables: a pulse table of 100001 points (the cap an imported job trace
  // meets too).
  Scene s = pulse_scene();
  s.pulse.signal = Pulse::Signal::kTable;
  s.pulse.table_time_s.assign(kMaxTablePoints + 1, 0.0);
  s.pulse.table_velocity_m_s.assign(kMaxTablePoints + 1, 0.0);
  const FieldViolations v = prepared(s);
  ASSERT_EQ(v.size(), 2u) << describe(v);
  EXPECT_EQ(v[0].field, "pulse.table.time_s");
  EXPECT_EQ(v[1].field, "pulse.table.velocity_m_s");
  EXPECT_EQ(v[0].valid_range, "<= 100000 points");
}

// Found by the fuzzer (tests/unit/test_scene_fuzz.cpp): a scene file's
// strings may hold any bytes, but the canonical scene's proto strings must
// be UTF-8 or a peer cannot parse the reply.
TEST(AdmissionCaps, StringsMustBeUtf8) {
  Scene s = crucible_scene();
  s.name = "bad\xff";
  expect_only(prepared(s), "name", "UTF-8 text");
  s.name = "\xc0\xaf";  // an overlong '/'
  expect_only(prepared(s), "name", "UTF-8 text");
  s.name = "\xed\xa0\x80";  // a surrogate
  expect_only(prepared(s), "name", "UTF-8 text");
  s.name = "Schall im Tiegel \xc3\xa4 \xe2\x82\xac \xf0\x9f\x94\x8a";
  EXPECT_TRUE(prepared(s).empty()) << describe(prepared(s));
}

// Found by the fuzzer: a denormal courant_fraction passed (0, 1], the step
// underflowed to 0 s, and the step count (infinite) slipped past the
// "at most 1e9 steps" check into an int64 overflow in the estimate.
TEST(AdmissionCaps, ACourantFractionThatUnderflowsTheStepIsRefused) {
  Scene s = crucible_scene();
  s.numerics.acoustic.courant_fraction = 1e-320;
  expect_only(prepared(s), "end_time_s", "at most 1e9 acoustic steps");
}

JobLimits limits(double memory_gib, double hours, double output_gib) {
  return {{memory_gib * 1073741824.0, "--max-job-memory-gib"},
          {hours * 3600.0, "--max-job-hours"},
          {output_gib * 1073741824.0, "--max-job-output-gib"}};
}

// The crucible: 5e7 cells with bubbles, predicted at 8.6 GB and
// weeks; accepted before, and its OOM killed the server.
TEST(JobLimits, AFiftyMillionCellCrucibleIsOverTheMemoryAndHoursLimits) {
  Scene s = crucible_scene();
  s.numerics.acoustic.grid_spacing_m = 1.45e-5;  // 4138 x 12069 = 4.99e7 cells, just inside the cell cap
  ASSERT_TRUE(prepared(s).empty()) << describe(prepared(s));
  resolve_defaults(s);
  const CostEstimate e = estimate_cost(s);
  EXPECT_GT(e.memory_bytes, 8e9);
  const FieldViolations v = check_job_limits(e, limits(4, 48, 100));
  ASSERT_EQ(v.size(), 2u) << describe(v);
  EXPECT_EQ(v[0].field, "cost_estimate.memory_bytes");
  EXPECT_EQ(v[0].valid_range, "<= 4 GiB (--max-job-memory-gib)");
  EXPECT_NE(v[0].description.find("numerics.acoustic.grid_spacing_m"), std::string::npos) << v[0].description;
  EXPECT_EQ(v[1].field, "cost_estimate.total_wall_s");
  EXPECT_EQ(v[1].valid_range, "<= 48 h (--max-job-hours)");
  EXPECT_TRUE(check_job_limits(e, limits(16, 1e6, 100)).empty());
}

// 1000 field snapshots of a fine grid are the result file's bulk, and the
// recorder holds them all in memory too.
TEST(JobLimits, ManyFieldSnapshotsAreOverTheOutputLimitAndCountInMemory) {
  Scene s = crucible_scene();
  s.numerics.acoustic.grid_spacing_m = 2.5e-4;  // 240 x 700 cells
  for (int i = 0; i < 1000; ++i) s.outputs.field_snapshot_times_s.push_back(i * 1e-7);
  ASSERT_TRUE(prepared(s).empty()) << describe(prepared(s));
  const CostEstimate e = estimate_cost(s);
  // pressure, bubble radius and void fraction: 3 x 8 bytes a cell a frame.
  EXPECT_DOUBLE_EQ(e.field_frame_bytes, 1000.0 * 240 * 700 * 3 * 8);
  EXPECT_GE(e.output_bytes, e.field_frame_bytes);
  EXPECT_GE(e.recorder_bytes, e.field_frame_bytes);
  EXPECT_GE(e.memory_bytes, e.recorder_bytes);
  const FieldViolations v = check_job_limits(e, limits(1e3, 1e6, 1));
  ASSERT_EQ(v.size(), 1u) << describe(v);
  EXPECT_EQ(v[0].field, "cost_estimate.output_bytes");
  EXPECT_EQ(v[0].valid_range, "<= 1 GiB (--max-job-output-gib)");
  EXPECT_NE(v[0].description.find("outputs.field_snapshot_times_s"), std::string::npos) << v[0].description;
}

}  // namespace
}  // namespace sonodem
