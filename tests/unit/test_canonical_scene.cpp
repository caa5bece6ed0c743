// A scene is validated once, at admission, stored in its canonical form and
// read back without being prepared again: the canonical form is a fixed
// point of prepare() (so skipping it loses nothing), and restoring it gives
// the solver the scene that was validated.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "plan/validation.hpp"

namespace sonodem {
namespace {

using google::protobuf::util::MessageDifferencer;

v1::Scene example(const std::string& name) { return io::parse_scene_json(io::find_example_scene(name)->json); }

std::string differences(const google::protobuf::Message& a, const google::protobuf::Message& b) {
  std::string out;
  MessageDifferencer d;
  d.ReportDifferencesToString(&out);
  d.Compare(a, b);
  return out;
}

// ---- the canonical form ------------------------------------------------

TEST(CanonicalScene, PreparingTheCanonicalSceneAgainChangesNothing) {
  int checked = 0;
  for (const auto& e : io::example_scenes()) {
    const v1::Scene scene = io::parse_scene_json(e.json);
    if (io::has_sweep(scene)) continue;
    const io::PreparedScene first = io::prepare(scene);
    ASSERT_TRUE(first.violations.empty()) << e.name << ": " << io::describe(first.violations);
    const io::PreparedScene again = io::prepare(first.validated);
    ASSERT_TRUE(again.violations.empty()) << e.name << ": " << io::describe(again.violations);
    EXPECT_TRUE(MessageDifferencer::Equals(again.validated, first.validated))
        << e.name << ":\n" << differences(again.validated, first.validated);
    EXPECT_EQ(again.canonical_json, first.canonical_json) << e.name;
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST(CanonicalScene, RestoringTheStoredSceneGivesTheValidatedSolverSceneWithoutPreparingIt) {
  for (const auto& e : io::example_scenes()) {
    const v1::Scene scene = io::parse_scene_json(e.json);
    if (io::has_sweep(scene)) continue;
    const io::PreparedScene admitted = io::prepare(scene);
    ASSERT_TRUE(admitted.violations.empty()) << e.name;
    // What a worker reads back: the stored text, decoded.
    const v1::Scene stored = io::parse_scene_json(admitted.canonical_json);
    const auto before = io::codec_counts();
    const io::PreparedScene restored = io::restore_prepared(stored, admitted.canonical_json);
    EXPECT_EQ(io::codec_counts().preparations, before.preparations) << e.name;
    EXPECT_EQ(io::codec_counts().json_parses, before.json_parses) << e.name;
    ASSERT_TRUE(restored.violations.empty()) << e.name;
    EXPECT_TRUE(MessageDifferencer::Equals(restored.validated, admitted.validated)) << e.name;
    EXPECT_EQ(restored.canonical_json, admitted.canonical_json) << e.name;
    // The solver's struct is the one admission validated, field for field
    // (through the codec, which writes every field), and still valid.
    EXPECT_TRUE(MessageDifferencer::Equals(io::scene_to_proto(restored.resolved), io::scene_to_proto(admitted.resolved)))
        << e.name << ":\n" << differences(io::scene_to_proto(restored.resolved), io::scene_to_proto(admitted.resolved));
    EXPECT_TRUE(validate(restored.resolved).empty()) << e.name << ": " << io::describe(validate(restored.resolved));
  }
}

TEST(CanonicalScene, RestoreRefusesAnUnresolvedJobTrace) {
  v1::Scene scene = example("pulse");
  scene.mutable_pulse()->mutable_job_trace()->set_job_id("job-000001");
  const io::PreparedScene restored = io::restore_prepared(scene);
  ASSERT_EQ(restored.violations.size(), 1u);
  EXPECT_EQ(restored.violations[0].field, "pulse.job_trace");
}

}  // namespace
}  // namespace sonodem
