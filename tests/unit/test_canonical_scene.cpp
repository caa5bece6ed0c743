// A scene is validated once, at admission, stored in its canonical form and
// read back without being prepared again: the canonical form is a fixed
// point of prepare() (so skipping it loses nothing), restoring it gives the
// solver the scene that was validated, the scene cache answers a row only
// with the scene of the exact text it holds, and the job manager (in this
// process, with its workers) neither parses a stored scene nor prepares it
// again for GetJob, ListJobs, WatchJob or the run, while a row that does
// not decode fails its own job with the reason and nothing else.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "io/example_scenes.hpp"
#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "plan/validation.hpp"
#include "service/job_manager.hpp"
#include "service/scene_cache.hpp"
#include "store/job_store.hpp"
#include "support/temp_dir.hpp"

namespace sonodem {
namespace {

using google::protobuf::util::MessageDifferencer;
using namespace std::chrono_literals;
// The caller of a server without --auth-tokens.
const service::Caller kLocal{store::kLocalOwner, /*admin=*/true};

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

// Protobuf prints -0.0 as "-0" and parses "-0" back as +0, so a negative
// zero kept in the canonical form would make the stored text and the scene
// read back from it differ (found by the libFuzzer target, tests/fuzz;
// regression input tests/fuzz/corpus/negative-zero.json).
TEST(CanonicalScene, ANegativeZeroIsWrittenAsZeroSoTheCanonicalJsonParsesBackToItself) {
  v1::Scene scene = short_bubble();
  scene.mutable_melt()->set_vapour_pressure_pa(-0.0);
  scene.mutable_drive()->set_static_pressure_pa(-0.0);
  const io::PreparedScene prepared = io::prepare(scene);
  ASSERT_TRUE(prepared.violations.empty()) << io::describe(prepared.violations);
  EXPECT_NE(prepared.canonical_json.find("\"vapour_pressure_pa\":0,"), std::string::npos) << prepared.canonical_json;
  EXPECT_NE(prepared.canonical_json.find("\"static_pressure_pa\":0"), std::string::npos) << prepared.canonical_json;
  EXPECT_EQ(prepared.canonical_json.find(":-0,"), std::string::npos) << prepared.canonical_json;
  EXPECT_FALSE(std::signbit(prepared.resolved.melt.vapour_pressure_pa));
  EXPECT_FALSE(std::signbit(prepared.resolved.drive.static_pressure_pa));
  const v1::Scene back = io::parse_scene_json(prepared.canonical_json);
  EXPECT_EQ(io::scene_to_json(back, /*pretty=*/false), prepared.canonical_json);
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
  cache.put(admitted.canonical_json, admitted.validated);
  const auto before = io::codec_counts().json_parses;
  for (int i = 0; i < 3; ++i) {
    const auto entry = cache.get(admitted.canonical_json);
    ASSERT_TRUE(entry.scene);
    EXPECT_TRUE(MessageDifferencer::Equals(*entry.scene, admitted.validated));
  }
  EXPECT_EQ(cache.parses(), 0u);
  EXPECT_EQ(io::codec_counts().json_parses, before);
}

TEST(SceneCache, ARowWhoseTextChangedIsParsedAfreshNotAnsweredFromMemory) {
  const io::PreparedScene admitted = io::prepare(short_bubble());
  service::SceneCache cache(1 << 20);
  cache.put(admitted.canonical_json, admitted.validated);
  v1::Scene other = admitted.validated;
  other.set_end_time_s(2e-4);
  const std::string changed = io::scene_to_json(other, false);
  const auto entry = cache.get(changed);
  ASSERT_TRUE(entry.scene);
  EXPECT_EQ(entry.scene->end_time_s(), 2e-4);
  EXPECT_EQ(cache.parses(), 1u);
  // Remembered now for the new text; the admitted text keeps its own scene.
  EXPECT_EQ(cache.get(changed).scene->end_time_s(), 2e-4);
  EXPECT_EQ(cache.get(admitted.canonical_json).scene->end_time_s(), admitted.validated.end_time_s());
  EXPECT_EQ(cache.parses(), 1u);
  EXPECT_EQ(cache.size(), 2u);
}

TEST(SceneCache, ARowThatDoesNotParseGivesTheReasonAndIsNotParsedAgain) {
  service::SceneCache cache(1 << 20);
  const std::string corrupt = R"({"end_time_s": 1e-4, "melt": {"density_kg_m3": )";
  const auto entry = cache.get(corrupt);
  EXPECT_FALSE(entry.scene);
  EXPECT_NE(entry.error.find("scene JSON"), std::string::npos) << entry.error;
  const auto again = cache.get(corrupt);
  EXPECT_FALSE(again.scene);
  EXPECT_EQ(again.error, entry.error);
  EXPECT_EQ(cache.parses(), 1u);
}

TEST(SceneCache, TheByteBudgetEvictsTheLeastRecentlyUsed) {
  std::vector<io::PreparedScene> admitted;
  for (double end : {1e-4, 1.1e-4, 1.2e-4}) {
    v1::Scene scene = short_bubble();
    scene.set_end_time_s(end);
    admitted.push_back(io::prepare(scene));
    ASSERT_TRUE(admitted.back().violations.empty());
  }
  service::SceneCache probe(1 << 20);
  probe.put(admitted[0].canonical_json, admitted[0].validated);
  const std::size_t one = probe.bytes();
  ASSERT_GT(one, admitted[0].canonical_json.size());

  service::SceneCache cache(2 * one + one / 2);  // room for two
  cache.put(admitted[0].canonical_json, admitted[0].validated);
  cache.put(admitted[1].canonical_json, admitted[1].validated);
  ASSERT_TRUE(cache.get(admitted[0].canonical_json).scene);  // 0 is now the more recent
  cache.put(admitted[2].canonical_json, admitted[2].validated);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_LE(cache.bytes(), 2 * one + one / 2);
  EXPECT_EQ(cache.parses(), 0u);
  cache.get(admitted[0].canonical_json);
  cache.get(admitted[2].canonical_json);
  EXPECT_EQ(cache.parses(), 0u);
  const auto evicted = cache.get(admitted[1].canonical_json);  // parsed once more, and right
  EXPECT_EQ(cache.parses(), 1u);
  ASSERT_TRUE(evicted.scene);
  EXPECT_TRUE(MessageDifferencer::Equals(*evicted.scene, admitted[1].validated));
}

// ---- the job manager ---------------------------------------------------

service::ManagerOptions options_in(const std::filesystem::path& dir) {
  service::ManagerOptions o;
  o.data_dir = dir;
  o.workers = 1;
  o.acoustic_cache_bytes = 0;
  return o;
}

v1::Job wait_until_ended(service::JobManager& manager, const std::string& id) {
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  v1::Job job = manager.get(kLocal, id);
  while (!store::is_terminal(static_cast<store::JobState>(job.state())) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
    job = manager.get(kLocal, id);
  }
  return job;
}

v1::SubmitJobResponse submit(service::JobManager& manager, const v1::Scene& scene, const v1::Sweep& sweep = {}) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  *request.mutable_sweep() = sweep;
  return manager.submit(kLocal, request);
}

TEST(JobManagerScenes, AJobIsPreparedOnceAtSubmitAndNeverParsedAfter) {
  test_support::TempDir dir("sonodem-canonical");
  const v1::Scene scene = short_bubble();
  service::JobManager manager(options_in(dir.path));
  manager.start();

  const auto before = io::codec_counts();
  const v1::SubmitJobResponse response = submit(manager, scene);
  const std::string id = response.job().id();
  EXPECT_EQ(io::codec_counts().preparations, before.preparations + 1);
  // SubmitJob's reply carries the stored scene: the validated one.
  EXPECT_TRUE(MessageDifferencer::Equals(response.job().scene(), response.validated_scene()))
      << differences(response.job().scene(), response.validated_scene());

  const v1::Job done = wait_until_ended(manager, id);
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  for (int i = 0; i < 3; ++i) {
    const v1::Job job = manager.get(kLocal, id);
    EXPECT_TRUE(MessageDifferencer::Equals(job.scene(), response.validated_scene()))
        << differences(job.scene(), response.validated_scene());
  }
  manager.list(kLocal, {});
  v1::JobEvent event;
  manager.subscribe(kLocal, id, 0, [&](const v1::JobEvent& e) { event = e; });  // WatchJob's first event
  EXPECT_EQ(event.job().id(), id);

  // The worker ran the admitted scene as it was, and nothing parsed the
  // stored text or prepared the scene again: not the run, not GetJob,
  // ListJobs or WatchJob.
  const auto after = io::codec_counts();
  EXPECT_EQ(after.preparations, before.preparations + 1);
  EXPECT_EQ(after.json_parses, before.json_parses);
  EXPECT_EQ(manager.scene_cache().parses(), 0u);

  // The result file carries that scene too.
  const v1::Scene in_file = io::parse_scene_json(io::Hdf5ResultReader(dir.path / done.result_file()).scene_json());
  EXPECT_TRUE(MessageDifferencer::Equals(in_file, response.validated_scene()))
      << differences(in_file, response.validated_scene());
}

TEST(JobManagerScenes, ASweepIsPreparedOnceAtSubmitAndItsParentReadWithoutAParse) {
  test_support::TempDir dir("sonodem-canonical");
  v1::Sweep sweep;
  auto* p = sweep.add_parameters();
  p->set_field("drive.harmonic.amplitude_pa");
  p->add_values(1e5);
  p->add_values(1.5e5);
  service::JobManager manager(options_in(dir.path));
  manager.start();

  const auto before = io::codec_counts();
  const v1::SubmitJobResponse response = submit(manager, short_bubble(), sweep);
  const auto admitted = io::codec_counts();
  const std::string parent = response.job().id();
  ASSERT_EQ(response.job().child_job_ids_size(), 2);
  // The base scene and each child, once each.
  EXPECT_EQ(admitted.preparations, before.preparations + 3);

  const v1::Job done = wait_until_ended(manager, parent);
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  EXPECT_EQ(done.sweep().parameters_size(), 1);
  EXPECT_EQ(done.sweep_summary().rows_size(), 2);
  const v1::ListJobsResponse listed = manager.list(kLocal, {});
  for (const auto& row : listed.jobs()) {
    if (row.id() == parent) EXPECT_EQ(row.sweep().parameters_size(), 1);  // from the parent's stored scene
  }
  for (const auto& child : done.child_job_ids()) {
    const v1::Job job = manager.get(kLocal, child);
    EXPECT_EQ(job.state(), v1::SUCCEEDED);
    ASSERT_EQ(job.sweep_point_size(), 1);
    EXPECT_EQ(job.scene().drive().harmonic().amplitude_pa(), job.sweep_point(0).value());
  }
  const auto after = io::codec_counts();
  EXPECT_EQ(after.preparations, admitted.preparations);
  EXPECT_EQ(after.json_parses, admitted.json_parses);
  EXPECT_EQ(manager.scene_cache().parses(), 0u);
}

TEST(JobManagerScenes, AReopenedStoreKeepsItsJobsReadableParsingEachSceneOnce) {
  test_support::TempDir dir("sonodem-canonical");
  v1::SubmitJobResponse response;
  {
    service::JobManager manager(options_in(dir.path));
    manager.start();
    response = submit(manager, short_bubble());
    ASSERT_EQ(wait_until_ended(manager, response.job().id()).state(), v1::SUCCEEDED);
  }
  // A new process over the same store (no workers: nothing to run).
  service::JobManager reopened(options_in(dir.path));
  const auto before = io::codec_counts();
  for (int i = 0; i < 3; ++i) {
    const v1::Job job = reopened.get(kLocal, response.job().id());
    EXPECT_EQ(job.state(), v1::SUCCEEDED);
    EXPECT_TRUE(MessageDifferencer::Equals(job.scene(), response.validated_scene()))
        << differences(job.scene(), response.validated_scene());
  }
  EXPECT_EQ(reopened.scene_cache().parses(), 1u);
  EXPECT_EQ(io::codec_counts().json_parses, before.json_parses + 1);
  EXPECT_EQ(io::codec_counts().preparations, before.preparations);
}

TEST(JobManagerScenes, AStoredSceneThatDoesNotDecodeFailsItsJobAloneWithTheReason) {
  test_support::TempDir dir("sonodem-canonical");
  const io::PreparedScene good = io::prepare(short_bubble());
  ASSERT_TRUE(good.violations.empty());
  v1::Scene invalid = good.validated;  // decodes, but is no valid scene
  invalid.mutable_melt()->set_density_kg_m3(-5);
  std::string corrupt_id, invalid_id, good_id;
  {
    // Rows as a damaged or hand-edited store holds them, queued before
    // the manager starts.
    store::JobStore store(dir.path / "jobs.sqlite");
    corrupt_id = store.insert_queued({"corrupt", "", R"({"end_time_s": 1e-4, "melt": {"density)", 1}).job.id;
    invalid_id = store.insert_queued({"invalid", "", io::scene_to_json(invalid, false), 2}).job.id;
    good_id = store.insert_queued({"good", "", good.canonical_json, 3}).job.id;
  }
  service::JobManager manager(options_in(dir.path));
  manager.start();

  const v1::Job corrupt = wait_until_ended(manager, corrupt_id);
  EXPECT_EQ(corrupt.state(), v1::FAILED);
  EXPECT_EQ(corrupt.error().code(), static_cast<int>(service::ErrorCode::kDataLoss));
  EXPECT_NE(corrupt.error().message().find("could not be decoded"), std::string::npos) << corrupt.error().message();
  EXPECT_NE(corrupt.error().message().find(corrupt_id), std::string::npos) << corrupt.error().message();
  EXPECT_NE(corrupt.error().message().find("scene JSON"), std::string::npos) << corrupt.error().message();
  EXPECT_FALSE(corrupt.has_scene());

  const v1::Job refused = wait_until_ended(manager, invalid_id);
  EXPECT_EQ(refused.state(), v1::FAILED);
  EXPECT_NE(refused.error().message().find("melt.density_kg_m3"), std::string::npos) << refused.error().message();

  EXPECT_EQ(wait_until_ended(manager, good_id).state(), v1::SUCCEEDED);
  // And the manager goes on taking and running jobs.
  const auto next = submit(manager, short_bubble());
  EXPECT_EQ(wait_until_ended(manager, next.job().id()).state(), v1::SUCCEEDED);
}

}  // namespace
}  // namespace sonodem
