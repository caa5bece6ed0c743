// The canonical scene through a real sonodem-server: GetJob shows exactly
// the validated scene SubmitJob returned (also after a restart, read back
// from the store), and a store row whose scene does not decode, whether
// damaged before the server started or changed under a running server
// after its job was admitted, fails that job with the reason while the
// server goes on serving and running the others.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>

#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"
#include "store/job_store.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using google::protobuf::util::MessageDifferencer;
using namespace std::chrono_literals;

constexpr int kDataLoss = 15;  // grpc's DATA_LOSS, the job's error code for an undecodable row

v1::Job wait_until_ended(v1::SimulationService::Stub& stub, const std::string& id) {
  return wait_for_job(stub, id, [](const v1::Job& j) { return is_terminal(j.state()); });
}

std::string differences(const v1::Scene& a, const v1::Scene& b) {
  std::string out;
  MessageDifferencer d;
  d.ReportDifferencesToString(&out);
  d.Compare(a, b);
  return out;
}

// A scene with most defaults left out, so that the validated scene differs
// from the submitted one.
v1::Scene sparse_scene() {
  v1::Scene scene;
  scene.set_name("sparse");
  scene.set_end_time_s(1e-4);
  scene.mutable_drive()->mutable_harmonic()->set_amplitude_pa(1e5);
  return scene;
}

void set_stored_scene(const std::filesystem::path& db_path, const std::string& id, const std::string& text) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  sqlite3_busy_timeout(db, 5000);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE jobs SET scene_json = ? WHERE id = ?", -1, &stmt, nullptr), SQLITE_OK);
  sqlite3_bind_text(stmt, 1, text.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(stmt, 2, id.c_str(), -1, SQLITE_TRANSIENT);
  EXPECT_EQ(sqlite3_step(stmt), SQLITE_DONE) << sqlite3_errmsg(db);
  EXPECT_EQ(sqlite3_changes(db), 1);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
}

TEST(CanonicalSceneService, GetJobShowsTheValidatedSceneOfSubmitJobAlsoAfterARestart) {
  test_support::TempDir dir("sonodem-canonical");
  auto server = std::make_unique<ServerProcess>(dir.path, std::vector<std::string>{"--workers", "1"});
  auto stub = server->stub();
  const v1::SubmitJobResponse response = submit_job(*stub, sparse_scene());
  const v1::Scene& validated = response.validated_scene();
  ASSERT_TRUE(validated.numerics().bubble().has_max_step_s());  // defaults explicit
  EXPECT_TRUE(MessageDifferencer::Equals(response.job().scene(), validated))
      << differences(response.job().scene(), validated);
  const std::string id = response.job().id();

  const v1::Job done = wait_until_ended(*stub, id);
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  EXPECT_TRUE(MessageDifferencer::Equals(done.scene(), validated)) << differences(done.scene(), validated);
  // The run used that scene: the result file carries it.
  const v1::Scene in_file =
      io::parse_scene_json(io::Hdf5ResultReader(dir.path / done.result_file()).scene_json());
  EXPECT_TRUE(MessageDifferencer::Equals(in_file, validated)) << differences(in_file, validated);

  ASSERT_EQ(server->stop(SIGTERM), 0);
  server = std::make_unique<ServerProcess>(dir.path, std::vector<std::string>{"--workers", "1"});
  stub = server->stub();
  for (int i = 0; i < 2; ++i) {
    const v1::Job again = get_job(*stub, id);
    EXPECT_EQ(again.state(), v1::SUCCEEDED);
    EXPECT_TRUE(MessageDifferencer::Equals(again.scene(), validated)) << differences(again.scene(), validated);
  }
}

TEST(CanonicalSceneService, ACorruptStoredSceneFailsThatJobAndTheServerKeepsServing) {
  test_support::TempDir dir("sonodem-canonical");
  const io::PreparedScene good = io::prepare(single_bubble_scene(1e-4));
  ASSERT_TRUE(good.violations.empty());
  std::string damaged, healthy;
  {
    // A store left with a damaged row: queued before the server starts.
    store::JobStore store(dir.path / "jobs.sqlite");
    damaged = store.insert_queued({"damaged", "", R"({"end_time_s": 1e-4, "melt": {"dens)", 1}).job.id;
    healthy = store.insert_queued({"healthy", "", good.canonical_json, 2}).job.id;
  }
  ServerProcess server(dir.path, {"--workers", "1"});
  auto stub = server.stub();

  const v1::Job failed = wait_until_ended(*stub, damaged);
  EXPECT_EQ(failed.state(), v1::FAILED);
  EXPECT_EQ(failed.error().code(), kDataLoss);
  EXPECT_NE(failed.error().message().find("could not be decoded"), std::string::npos) << failed.error().message();
  EXPECT_NE(failed.error().message().find(damaged), std::string::npos) << failed.error().message();
  EXPECT_EQ(wait_until_ended(*stub, healthy).state(), v1::SUCCEEDED);

  // A row changed under the running server after its job was admitted:
  // the worker reads the row as it is now, not the scene admitted earlier.
  const std::string busy = submit_job(*stub, long_running_scene()).job().id();
  wait_for_state(*stub, busy, v1::RUNNING);
  const std::string changed = submit_job(*stub, single_bubble_scene(1e-4)).job().id();
  set_stored_scene(dir.path / "jobs.sqlite", changed, "{not json");
  v1::CancelJobRequest cancel;
  cancel.set_job_id(busy);
  v1::Job cancelled;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->CancelJob(ctx.get(), cancel, &cancelled).ok());
  const v1::Job refused = wait_until_ended(*stub, changed);
  EXPECT_EQ(refused.state(), v1::FAILED);
  EXPECT_EQ(refused.error().code(), kDataLoss);
  EXPECT_NE(refused.error().message().find("could not be decoded"), std::string::npos) << refused.error().message();

  // Still serving: ListJobs lists them all, a new job runs.
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  auto list_ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListJobs(list_ctx.get(), list, &listed).ok());
  EXPECT_EQ(listed.jobs_size(), 4);
  const std::string next = submit_job(*stub, single_bubble_scene(1e-4)).job().id();
  EXPECT_EQ(wait_until_ended(*stub, next).state(), v1::SUCCEEDED);
  EXPECT_TRUE(server.running());
}

}  // namespace
}  // namespace sonodem::test_support
