// A scene is validated once, at admission, stored in its canonical form and
// read back without being prepared again: the canonical form is a fixed
// point of prepare() (so skipping it loses nothing), restoring it gives the
// solver the scene that was validated, and the scene cache answers a row
// only for the exact text it was made from.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "plan/validation.hpp"
#include "service/scene_cache.hpp"

namespace sonodem {
namespace {

using google::protobuf::util::MessageDifferencer;

v1::Scene example(const std::string& name) { return io::parse_scene_json(io::find_example_scene(name)->json); }

// The example single bubble, 2 drive periods: a run of well under a second.
v1::Scene short_bubble() {
  v1::Scene scene = example("single-bubble");
  scene.set_end_time_s(1.13e-4);
  return scene;
}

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

// ---- the scene cache ---------------------------------------------------

TEST(SceneCache, AnAdmittedSceneIsAnsweredWithoutAParse) {
  const io::PreparedScene admitted = io::prepare(short_bubble());
  service::SceneCache cache(1 << 20);
  cache.put("job-000001", admitted.canonical_json, admitted.validated);
  const auto before = io::codec_counts().json_parses;
  for (int i = 0; i < 3; ++i) {
    const auto entry = cache.get("job-000001", admitted.canonical_json);
    ASSERT_TRUE(entry.scene);
    EXPECT_TRUE(MessageDifferencer::Equals(*entry.scene, admitted.validated));
  }
  EXPECT_EQ(cache.parses(), 0u);
  EXPECT_EQ(io::codec_counts().json_parses, before);
}

TEST(SceneCache, ARowWhoseTextChangedIsParsedAfreshNotAnsweredFromMemory) {
  const io::PreparedScene admitted = io::prepare(short_bubble());
  service::SceneCache cache(1 << 20);
  cache.put("job-000001", admitted.canonical_json, admitted.validated);
  v1::Scene other = admitted.validated;
  other.set_end_time_s(2e-4);
  const std::string changed = io::scene_to_json(other, false);
  const auto entry = cache.get("job-000001", changed);
  ASSERT_TRUE(entry.scene);
  EXPECT_EQ(entry.scene->end_time_s(), 2e-4);
  EXPECT_EQ(cache.parses(), 1u);
  // Remembered now for the new text, and only for it.
  EXPECT_EQ(cache.get("job-000001", changed).scene->end_time_s(), 2e-4);
  EXPECT_EQ(cache.parses(), 1u);
  EXPECT_EQ(cache.get("job-000001", admitted.canonical_json).scene->end_time_s(), admitted.validated.end_time_s());
  EXPECT_EQ(cache.parses(), 2u);
}

TEST(SceneCache, ARowThatDoesNotParseGivesTheReasonAndIsNotParsedAgain) {
  service::SceneCache cache(1 << 20);
  const std::string corrupt = R"({"end_time_s": 1e-4, "melt": {"density_kg_m3": )";
  const auto entry = cache.get("job-000007", corrupt);
  EXPECT_FALSE(entry.scene);
  EXPECT_NE(entry.error.find("scene JSON"), std::string::npos) << entry.error;
  const auto again = cache.get("job-000007", corrupt);
  EXPECT_FALSE(again.scene);
  EXPECT_EQ(again.error, entry.error);
  EXPECT_EQ(cache.parses(), 1u);
}

TEST(SceneCache, TheByteBudgetEvictsTheLeastRecentlyUsed) {
  const io::PreparedScene admitted = io::prepare(short_bubble());
  service::SceneCache probe(1 << 20);
  probe.put("job-000001", admitted.canonical_json, admitted.validated);
  const std::size_t one = probe.bytes();
  ASSERT_GT(one, admitted.canonical_json.size());

  service::SceneCache cache(2 * one + one / 2);  // room for two
  cache.put("job-000001", admitted.canonical_json, admitted.validated);
  cache.put("job-000002", admitted.canonical_json, admitted.validated);
  ASSERT_TRUE(cache.get("job-000001", admitted.canonical_json).scene);  // 1 is now the more recent
  cache.put("job-000003", admitted.canonical_json, admitted.validated);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_LE(cache.bytes(), 2 * one + one / 2);
  EXPECT_EQ(cache.parses(), 0u);
  cache.get("job-000001", admitted.canonical_json);
  cache.get("job-000003", admitted.canonical_json);
  EXPECT_EQ(cache.parses(), 0u);
  cache.get("job-000002", admitted.canonical_json);  // evicted: parsed once more
  EXPECT_EQ(cache.parses(), 1u);
}

}  // namespace
}  // namespace sonodem
