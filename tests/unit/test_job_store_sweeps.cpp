// The job store's sweeps (schema 2): the migration from schema 1, the
// parent and its children inserted together, and the parent's state
// derived from its children in every path that changes a child (claim,
// transition, cancel, recovery after a crash).
#include "store/job_store.hpp"
#include "support/raw_job_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sonodem::store {
namespace {

using test_support::raw_exec;
using test_support::kSchemaVersion1;

namespace fs = std::filesystem;
using namespace std::string_literals;

const std::string kPointBlob0 = "\x0a\x05gamma\x11\x00\x00"s;  // binary, with NULs
const std::string kPointBlob1 = "\x0a\x05gamma\x11\x01\x00"s;
const std::string kPointBlob2 = "\x0a\x05gamma\x11\x02\x00"s;

// Column names of the jobs table, through a separate connection.
std::set<std::string> columns(const fs::path& db_path) {
  std::set<std::string> out;
  sqlite3* db = nullptr;
  if (sqlite3_open(db_path.c_str(), &db) != SQLITE_OK) return out;
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, "SELECT name FROM pragma_table_info('jobs')", -1, &stmt, nullptr);
  while (sqlite3_step(stmt) == SQLITE_ROW) out.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)));
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

NewJob new_job(std::string name, std::string request_id = "", std::int64_t now_ms = 1000) {
  NewJob job;
  job.name = std::move(name);
  job.request_id = std::move(request_id);
  job.scene_json = R"({"name":"scene"})";
  job.now_ms = now_ms;
  return job;
}

std::vector<NewSweepChild> three_children() {
  std::vector<NewSweepChild> out;
  for (const auto& blob : {kPointBlob0, kPointBlob1, kPointBlob2}) {
    NewSweepChild c;
    c.job = new_job("child");
    c.job.scene_json = R"({"name":"child","gamma":)" + std::to_string(out.size()) + "}";
    c.sweep_point_blob = blob;
    out.push_back(std::move(c));
  }
  return out;
}

class JobStoreSweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("sonodem-job-store-sweeps-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_path_ = dir_ / "jobs.db";
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  JobState state_of(JobStore& store, const std::string& id) { return store.get(id)->state; }

  fs::path dir_;
  fs::path db_path_;
};

TEST_F(JobStoreSweepTest, MigratesASchemaOneDatabaseKeepingEveryJob) {
  raw_exec(db_path_, kSchemaVersion1);
  raw_exec(db_path_,
           "INSERT INTO jobs (id, state, revision, request_id, name, scene_json, create_time_ms, attempts, "
           "result_file) VALUES ('job-000001', 4, 5, 'old-key', 'old done', '{}', 11, 1, 'job-000001.h5'), "
           "('job-000002', 1, 1, NULL, 'old queued', '{}', 12, 0, 'job-000002.h5')");
  {
    JobStore store(db_path_);
    // Through every later step too (schema 3: owners; test_job_store_owners.cpp).
    EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
    const std::set<std::string> cols = columns(db_path_);
    for (const char* c : {"is_sweep", "parent_job_id", "sweep_index", "sweep_point"}) EXPECT_TRUE(cols.count(c)) << c;

    // The old jobs are plain jobs: no parent, not a sweep.
    const auto done = store.get("job-000001");
    ASSERT_TRUE(done);
    EXPECT_EQ(done->state, JobState::kSucceeded);
    EXPECT_EQ(done->revision, 5);
    EXPECT_EQ(done->request_id, "old-key");
    EXPECT_FALSE(done->is_sweep);
    EXPECT_EQ(done->parent_job_id, "");
    EXPECT_EQ(done->sweep_index, 0);
    EXPECT_TRUE(done->sweep_point_blob.empty());
    EXPECT_TRUE(store.children("job-000001").empty());

    // The old queue still works, and a sweep goes in after the old ids.
    const auto claimed = store.claim_next(100);
    ASSERT_TRUE(claimed);
    EXPECT_EQ(claimed->id, "job-000002");
    const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
    EXPECT_EQ(sweep.parent.id, "job-000003");
    ASSERT_EQ(sweep.children.size(), 3u);
    EXPECT_EQ(sweep.children[2].id, "job-000006");
  }
  // Reopening does not run the 1 -> 2 step again (ALTER TABLE ADD COLUMN
  // would fail on the existing column).
  JobStore reopened(db_path_);
  EXPECT_EQ(reopened.schema_version(), JobStore::kSchemaVersion);
  EXPECT_EQ(reopened.children("job-000003").size(), 3u);
}

TEST_F(JobStoreSweepTest, InsertSweepStoresTheParentAndItsChildrenInOrder) {
  JobStore store(db_path_);
  const auto before = store.insert_queued(new_job("plain before"));
  const auto result = store.insert_sweep(new_job("sweep", "", 500), three_children());
  ASSERT_TRUE(result.inserted);
  const JobRecord& parent = result.parent;
  EXPECT_EQ(parent.id, "job-000002");
  EXPECT_TRUE(parent.is_sweep);
  EXPECT_EQ(parent.state, JobState::kQueued);
  EXPECT_EQ(parent.result_file, "");  // a parent writes nothing itself
  EXPECT_EQ(parent.parent_job_id, "");
  EXPECT_EQ(parent.create_time_ms, 500);

  ASSERT_EQ(result.children.size(), 3u);
  const std::string blobs[] = {kPointBlob0, kPointBlob1, kPointBlob2};
  for (int k = 0; k < 3; ++k) {
    const JobRecord& c = result.children[k];
    EXPECT_EQ(c.id, "job-00000" + std::to_string(3 + k));
    EXPECT_FALSE(c.is_sweep);
    EXPECT_EQ(c.state, JobState::kQueued);
    EXPECT_EQ(c.parent_job_id, parent.id);
    EXPECT_EQ(c.sweep_index, k);
    EXPECT_EQ(c.sweep_point_blob, blobs[k]);
    EXPECT_EQ(c.result_file, c.id + ".h5");
    EXPECT_EQ(c.request_id, "");
  }
  // children() reads the same, in sweep order; other jobs have none.
  const auto read = store.children(parent.id);
  ASSERT_EQ(read.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(read[k].id, result.children[k].id);
    EXPECT_EQ(read[k].scene_json, R"({"name":"child","gamma":)" + std::to_string(k) + "}");
  }
  EXPECT_TRUE(store.children(before.job.id).empty());
  EXPECT_TRUE(store.children(read[0].id).empty());
  // All of them are jobs like any other in list and count.
  EXPECT_EQ(store.list({}, 0, 100).size(), 5u);
  EXPECT_EQ(store.count({JobState::kQueued}), 5);

  EXPECT_THROW(store.insert_sweep(new_job("empty"), {}), StoreError);
  EXPECT_EQ(store.count({}), 5);
}

TEST_F(JobStoreSweepTest, SameRequestIdReturnsTheSameSweepAndInsertsNothing) {
  JobStore store(db_path_);
  const auto first = store.insert_sweep(new_job("sweep", "study-1"), three_children());
  ASSERT_TRUE(first.inserted);
  const auto again = store.insert_sweep(new_job("sweep", "study-1"), three_children());
  EXPECT_FALSE(again.inserted);
  EXPECT_EQ(again.parent.id, first.parent.id);
  ASSERT_EQ(again.children.size(), 3u);
  EXPECT_EQ(again.children[0].id, first.children[0].id);
  EXPECT_EQ(store.count({}), 4);
  // A plain insert with that key gets the sweep parent back, too.
  EXPECT_EQ(store.insert_queued(new_job("plain", "study-1")).job.id, first.parent.id);
}

TEST_F(JobStoreSweepTest, WorkersClaimChildrenNeverTheParentWhoseStateFollows) {
  JobStore store(db_path_);
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  const std::string& parent = sweep.parent.id;
  std::int64_t revision = sweep.parent.revision;

  const auto a = store.claim_next(2000);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id, sweep.children[0].id);
  auto p = store.get(parent);
  EXPECT_EQ(p->state, JobState::kRunning);
  EXPECT_EQ(p->start_time_ms, 2000);  // its first child's start
  EXPECT_EQ(p->end_time_ms, 0);
  EXPECT_GT(p->revision, revision);
  revision = p->revision;
  EXPECT_EQ(p->attempts, 0);  // never claimed itself

  // The first child succeeds; the others wait: still RUNNING (under way),
  // with a new revision for watchers.
  store::TransitionFields end;
  end.end_time_ms = 3000;
  ASSERT_TRUE(store.transition(a->id, {JobState::kRunning}, JobState::kSucceeded, end));
  p = store.get(parent);
  EXPECT_EQ(p->state, JobState::kRunning);
  EXPECT_GT(p->revision, revision);

  // Its state cannot be set directly: it is derived.
  EXPECT_FALSE(store.transition(parent, {JobState::kRunning}, JobState::kSucceeded));
  EXPECT_EQ(state_of(store, parent), JobState::kRunning);

  const auto b = store.claim_next(4000);
  const auto c = store.claim_next(4100);
  ASSERT_TRUE(b && c);
  EXPECT_EQ(b->id, sweep.children[1].id);
  EXPECT_EQ(c->id, sweep.children[2].id);
  EXPECT_FALSE(store.claim_next(4200)) << "the parent must never be claimed";
  end.end_time_ms = 6000;
  ASSERT_TRUE(store.transition(c->id, {JobState::kRunning}, JobState::kSucceeded, end));
  EXPECT_EQ(state_of(store, parent), JobState::kRunning);
  end.end_time_ms = 5000;
  ASSERT_TRUE(store.transition(b->id, {JobState::kRunning}, JobState::kSucceeded, end));
  p = store.get(parent);
  EXPECT_EQ(p->state, JobState::kSucceeded);
  EXPECT_EQ(p->start_time_ms, 2000);
  EXPECT_EQ(p->end_time_ms, 6000);  // its last child's end
  EXPECT_EQ(store.count({JobState::kSucceeded}), 4);
}

TEST_F(JobStoreSweepTest, ParentStaysQueuedUntilAChildStarts) {
  JobStore store(db_path_);
  const auto plain = store.insert_queued(new_job("plain first"));
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  ASSERT_EQ(store.claim_next(10)->id, plain.job.id);
  EXPECT_EQ(state_of(store, sweep.parent.id), JobState::kQueued);
  EXPECT_EQ(store.list({JobState::kQueued}, 0, 10).size(), 4u);
}

TEST_F(JobStoreSweepTest, AFailedChildFailsTheParentOnceEveryChildHasEnded) {
  JobStore store(db_path_);
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  const std::string& parent = sweep.parent.id;
  ASSERT_TRUE(store.claim_next(1));
  ASSERT_TRUE(store.transition(sweep.children[0].id, {JobState::kRunning}, JobState::kFailed));
  // The others still run or wait: the sweep is not over.
  EXPECT_EQ(state_of(store, parent), JobState::kRunning);
  ASSERT_TRUE(store.claim_next(2));
  ASSERT_TRUE(store.transition(sweep.children[1].id, {JobState::kRunning}, JobState::kSucceeded));
  EXPECT_EQ(state_of(store, parent), JobState::kRunning);
  // A child cancelled on its own, too: FAILED still wins over CANCELLED.
  ASSERT_TRUE(store.transition(sweep.children[2].id, {JobState::kQueued}, JobState::kCancelled));
  EXPECT_EQ(state_of(store, parent), JobState::kFailed);
  // Ended is ended: nothing moves it again.
  const auto ended = store.get(parent);
  EXPECT_FALSE(store.transition(sweep.children[1].id, {JobState::kRunning}, JobState::kQueued));
  EXPECT_EQ(store.get(parent)->revision, ended->revision);
}

TEST_F(JobStoreSweepTest, AChildCancelledOnItsOwnEndsTheSweepCancelled) {
  JobStore store(db_path_);
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  ASSERT_TRUE(store.transition(sweep.children[1].id, {JobState::kQueued}, JobState::kCancelled));
  for (int k : {0, 2}) {
    ASSERT_EQ(store.claim_next(1)->id, sweep.children[k].id);
    ASSERT_TRUE(store.transition(sweep.children[k].id, {JobState::kRunning}, JobState::kSucceeded));
  }
  EXPECT_EQ(state_of(store, sweep.parent.id), JobState::kCancelled);
}

TEST_F(JobStoreSweepTest, CancelSweepCancelsQueuedChildrenAndStopsRunningOnes) {
  JobStore store(db_path_);
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  const std::string& parent = sweep.parent.id;
  ASSERT_TRUE(store.claim_next(10));  // child 0 runs; 1 and 2 wait

  const std::string child_blob = "child\x00cancelled"s, parent_blob = "parent\x00cancelled"s;
  const auto result = store.cancel_sweep(parent, 777, child_blob, parent_blob);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->stopping, (std::vector<std::string>{sweep.children[0].id}));
  EXPECT_EQ(result->parent.state, JobState::kCancelling);  // a child is still stopping
  EXPECT_EQ(result->parent.error_blob, parent_blob);
  EXPECT_EQ(state_of(store, sweep.children[0].id), JobState::kCancelling);
  for (int k : {1, 2}) {
    const auto c = store.get(sweep.children[k].id);
    EXPECT_EQ(c->state, JobState::kCancelled);
    EXPECT_EQ(c->end_time_ms, 777);
    EXPECT_EQ(c->error_blob, child_blob);
    EXPECT_EQ(c->attempts, 0);
  }
  EXPECT_FALSE(store.claim_next(20)) << "nothing of a cancelled sweep runs";

  // The worker stops the running child: the parent is CANCELLED with it.
  store::TransitionFields end;
  end.end_time_ms = 900;
  ASSERT_TRUE(store.transition(sweep.children[0].id, {JobState::kCancelling}, JobState::kCancelled, end));
  const auto p = store.get(parent);
  EXPECT_EQ(p->state, JobState::kCancelled);
  EXPECT_EQ(p->end_time_ms, 900);
  EXPECT_EQ(p->error_blob, parent_blob);

  // Again: idempotent, the parent as it is.
  const auto again = store.cancel_sweep(parent, 1000, child_blob, parent_blob);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->parent.state, JobState::kCancelled);
  EXPECT_EQ(again->parent.revision, p->revision);
  EXPECT_TRUE(again->stopping.empty());
  // Not a sweep, or no job at all: nothing.
  EXPECT_FALSE(store.cancel_sweep(sweep.children[0].id, 1, "", ""));
  EXPECT_FALSE(store.cancel_sweep("job-424242", 1, "", ""));
}

TEST_F(JobStoreSweepTest, CancelSweepWithNothingRunningEndsAtOnce) {
  JobStore store(db_path_);
  const auto sweep = store.insert_sweep(new_job("sweep"), three_children());
  const auto result = store.cancel_sweep(sweep.parent.id, 50, "c", "p");
  ASSERT_TRUE(result);
  EXPECT_TRUE(result->stopping.empty());
  EXPECT_EQ(result->parent.state, JobState::kCancelled);
  EXPECT_EQ(result->parent.end_time_ms, 50);
  EXPECT_EQ(store.count({JobState::kCancelled}), 4);
}

TEST_F(JobStoreSweepTest, RecoveryRequeuesChildrenAndDerivesEveryOpenParentAgain) {
  JobStore store(db_path_);
  // s: child 0 done, child 1 RUNNING at the "crash", child 2 waiting.
  const auto s = store.insert_sweep(new_job("s"), three_children());
  ASSERT_TRUE(store.claim_next(1));
  ASSERT_TRUE(store.transition(s.children[0].id, {JobState::kRunning}, JobState::kSucceeded));
  ASSERT_TRUE(store.claim_next(2));
  // t: cancelled while its child 0 was still stopping.
  const auto t = store.insert_sweep(new_job("t"), three_children());
  // Set RUNNING directly: claim_next would take s's waiting child first.
  ASSERT_TRUE(store.transition(t.children[0].id, {JobState::kQueued}, JobState::kRunning));
  ASSERT_TRUE(store.cancel_sweep(t.parent.id, 4, "c", "p"));
  ASSERT_EQ(store.get(t.parent.id)->state, JobState::kCancelling);
  ASSERT_EQ(store.get(t.children[0].id)->state, JobState::kCancelling);
  // u: a parent whose stored state went stale (written by hand here; this
  // store never leaves one so) is corrected too.
  const auto u = store.insert_sweep(new_job("u"), three_children());
  raw_exec(db_path_, "UPDATE jobs SET state = 2 WHERE id = '" + u.parent.id + "'");
  ASSERT_EQ(store.get(u.parent.id)->state, JobState::kRunning);

  const auto report = store.recover_interrupted(3, 9000, "failed", "cancelled");
  EXPECT_EQ(report.requeued, (std::vector<std::string>{s.children[1].id}));
  EXPECT_EQ(report.cancelled, (std::vector<std::string>{t.children[0].id}));
  EXPECT_TRUE(report.failed.empty());
  // s: one child done, two waiting: under way, so RUNNING; the re-queued
  // child runs first (oldest first).
  EXPECT_EQ(store.get(s.parent.id)->state, JobState::kRunning);
  EXPECT_EQ(store.get(s.children[1].id)->state, JobState::kQueued);
  EXPECT_EQ(store.get(s.children[1].id)->attempts, 1);
  // t: its last running child is now CANCELLED, so the sweep is.
  EXPECT_EQ(store.get(t.parent.id)->state, JobState::kCancelled);
  EXPECT_EQ(store.get(t.parent.id)->end_time_ms, 9000);
  // u: nothing started: QUEUED again.
  EXPECT_EQ(store.get(u.parent.id)->state, JobState::kQueued);
  EXPECT_EQ(store.claim_next(10)->id, s.children[1].id);
}

}  // namespace
}  // namespace sonodem::store
