// The scene codec (io/scene_codec.hpp) alone: JSON <-> proto <-> the
// solver's Scene, for every example scene, and the refusals of a scene file
// that is not the Scene message (an unknown field, a wrong type).
//
// A file writes only some fields and scene_to_proto() writes every one, so
// the file's own text does not come back. What must hold: every field the
// file sets has the same value after JSON -> proto -> Scene -> proto, and
// the explicit form is a fixed point (its JSON, read back and converted
// again, gives the same JSON and the same message).
#include <gtest/gtest.h>
#include <google/protobuf/util/field_comparator.h>
#include <google/protobuf/util/message_differencer.h>

#include <string>
#include <vector>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"

namespace sonodem {
namespace {

using google::protobuf::util::DefaultFieldComparator;
using google::protobuf::util::MessageDifferencer;

// Equal messages, with NaN equal to NaN (an unresolved derived default,
// such as bubbles.initial_radius_m, is written as NaN). `partial`: only the
// fields `expected` sets are compared. Returns the differences, empty if none.
std::string differences(const v1::Scene& expected, const v1::Scene& actual, bool partial) {
  DefaultFieldComparator comparator;
  comparator.set_treat_nan_as_equal(true);
  MessageDifferencer differencer;
  differencer.set_field_comparator(&comparator);
  if (partial) differencer.set_scope(MessageDifferencer::PARTIAL);
  std::string report;
  differencer.ReportDifferencesToString(&report);
  if (differencer.Compare(expected, actual)) return "";
  return report.empty() ? "(differ)" : report;
}

// The message of the SceneFormatError parse_scene_json() throws, or "" if
// it accepts the text.
std::string format_error(const std::string& json) {
  try {
    io::parse_scene_json(json);
  } catch (const io::SceneFormatError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneCodec, EveryExampleSceneSurvivesJsonProtoSceneProtoJson) {
  ASSERT_FALSE(io::example_scenes().empty());
  for (const io::ExampleScene& example : io::example_scenes()) {
    SCOPED_TRACE(example.name);
    const v1::Scene file = io::parse_scene_json(example.json);
    const v1::Scene first = io::scene_to_proto(io::scene_from_proto(file));
    // Everything the file says is kept, value for value.
    EXPECT_EQ(differences(file, first, /*partial=*/true), "");
    EXPECT_EQ(first.name(), example.name);
    // The explicit form is a fixed point of JSON -> proto -> Scene -> proto -> JSON.
    const std::string json = io::scene_to_json(first);
    const v1::Scene read_back = io::parse_scene_json(json);
    EXPECT_EQ(differences(first, read_back, /*partial=*/false), "");
    const v1::Scene second = io::scene_to_proto(io::scene_from_proto(read_back));
    EXPECT_EQ(differences(first, second, /*partial=*/false), "");
    EXPECT_EQ(io::scene_to_json(second), json);
  }
}

TEST(SceneCodec, EveryExampleScenePreparesToAFixedPoint) {
  // The validated scene, submitted again, is the same scene: the same
  // canonical JSON, nothing refused.
  for (const io::ExampleScene& example : io::example_scenes()) {
    SCOPED_TRACE(example.name);
    const io::PreparedScene once = io::prepare(io::parse_scene_json(example.json));
    ASSERT_TRUE(once.violations.empty()) << io::describe(once.violations);
    const io::PreparedScene twice = io::prepare(io::parse_scene_json(io::scene_to_json(once.validated)));
    ASSERT_TRUE(twice.violations.empty()) << io::describe(twice.violations);
    EXPECT_EQ(twice.canonical_json, once.canonical_json);
    EXPECT_EQ(differences(once.validated, twice.validated, /*partial=*/false), "");
  }
}

TEST(SceneCodec, FieldsTheMessageLeavesOutKeepTheSolverDefaults) {
  EXPECT_EQ(io::scene_to_json(io::scene_to_proto(io::scene_from_proto(v1::Scene{}))),
            io::scene_to_json(io::scene_to_proto(Scene{})));
}

TEST(SceneCodec, ThePulseTablesAccelerationColumnIsKeptAndOptional) {
  // pulse.table.acceleration_m_s2 reaches the solver's Scene and comes
  // back; a table without it has none (dU/dt from the interpolant).
  const v1::Scene with = io::parse_scene_json(
      R"({"end_time_s": 1e-6, "pulse": {"table": {"time_s": [0, 5e-7], "velocity_m_s": [0, 10],
          "acceleration_m_s2": [2e7, 0]}}})");
  const Scene s = io::scene_from_proto(with);
  EXPECT_EQ(s.pulse.table_acceleration_m_s2, (std::vector<double>{2e7, 0.0}));
  const v1::Scene back = io::scene_to_proto(s);
  ASSERT_EQ(back.pulse().table().acceleration_m_s2_size(), 2);
  EXPECT_EQ(back.pulse().table().acceleration_m_s2(0), 2e7);
  EXPECT_EQ(differences(with, back, /*partial=*/true), "");
  const v1::Scene without =
      io::parse_scene_json(R"({"end_time_s": 1e-6, "pulse": {"table": {"time_s": [0, 5e-7], "velocity_m_s": [0, 10]}}})");
  EXPECT_TRUE(io::scene_from_proto(without).pulse.table_acceleration_m_s2.empty());
  EXPECT_EQ(io::scene_to_proto(io::scene_from_proto(without)).pulse().table().acceleration_m_s2_size(), 0);
}

TEST(SceneCodec, AnUnknownFieldIsRefusedNamingIt) {
  const std::string error = format_error(R"({"end_time_s": 1e-4, "numerics": {"bubble": {"max_stpe_s": 1e-7}}})");
  ASSERT_FALSE(error.empty()) << "an unknown field was accepted";
  EXPECT_NE(error.find("max_stpe_s"), std::string::npos) << error;
  // The same field spelled right is accepted.
  EXPECT_EQ(format_error(R"({"end_time_s": 1e-4, "numerics": {"bubble": {"max_step_s": 1e-7}}})"), "");
}

TEST(SceneCodec, AWrongTypeIsRefusedNamingTheField) {
  struct Case {
    const char* json;
    const char* field;
  };
  for (const Case& c : {Case{R"({"end_time_s": "soon"})", "end_time_s"},
                        Case{R"({"end_time_s": 1e-4, "melt": {"density_kg_m3": [2375]}})", "density_kg_m3"},
                        Case{R"({"end_time_s": 1e-4, "clusters": {"particle_count": 5.5}})", "particle_count"}}) {
    SCOPED_TRACE(c.json);
    const std::string error = format_error(c.json);
    ASSERT_FALSE(error.empty()) << "a wrong type was accepted";
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
  }
}

// A violation that echoes a scene's string that is not UTF-8 (a probe
// name) reaches the client: the refusal's ErrorDetails are proto3 strings,
// which a client's parse refuses when not UTF-8, so the bytes are escaped
// (found by the scene fuzzer, tests/unit/test_scene_fuzz.cpp).
TEST(SceneCodec, AViolationEchoingAProbeNameThatIsNotUtf8ReachesTheClientEscaped) {
  v1::Scene scene = io::parse_scene_json(R"({"name": "probes", "end_time_s": 1e-4,
    "effects": {"acoustic": "linear", "bubbles": "off"},
    "numerics": {"acoustic": {"grid_spacing_m": 0.0025}},
    "outputs": {"probes": [{"name": "inlet", "r_m": 0.02, "z_m": -0.1}]}})");
  scene.mutable_outputs()->mutable_probes(0)->set_name("in\xff\xfelet\xc3\xa9");
  const io::PreparedScene prepared = io::prepare(scene);
  v1::ErrorDetails details;
  for (const auto& v : prepared.violations) *details.add_field_violations() = io::to_proto(v);
  v1::ErrorDetails received;
  ASSERT_TRUE(received.ParseFromString(details.SerializeAsString())) << io::describe(prepared.violations);
  ASSERT_EQ(received.field_violations_size(), 1) << io::describe(prepared.violations);
  EXPECT_EQ(received.field_violations(0).field(), "outputs.probes[0].name");
  // Each stray byte as \xNN; the well-formed e-acute kept.
  EXPECT_EQ(received.field_violations(0).value(), "in\\xFF\\xFElet\xc3\xa9");
}

}  // namespace
}  // namespace sonodem
