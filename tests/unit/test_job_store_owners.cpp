// The job store's owners (schema 3): the migration from schema 2 keeps
// every job (owned by 'local', request ids kept), request_id is unique per
// owner, sweep children inherit the owner, listing and counting by owner,
// and claim_next's per-owner limit of running jobs.
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "store/job_store.hpp"
#include "support/raw_job_store.hpp"

namespace sonodem::store {
namespace {

using test_support::raw_exec;
using test_support::kSchemaVersion2;

namespace fs = std::filesystem;

NewJob new_job(const std::string& owner, const std::string& request_id = "", const std::string& scene = "{}") {
  NewJob job;
  job.name = "job";
  job.request_id = request_id;
  job.scene_json = scene;
  job.now_ms = 1000;
  job.owner = owner;
  return job;
}

std::vector<std::string> ids_of(const std::vector<JobRecord>& records) {
  std::vector<std::string> ids;
  for (const auto& r : records) ids.push_back(r.id);
  return ids;
}

class JobStoreOwnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("sonodem-job-store-owners-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_path_ = dir_ / "jobs.db";
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
  fs::path db_path_;
};

TEST_F(JobStoreOwnerTest, MigratesASchemaTwoDatabaseKeepingEveryJobAsLocal) {
  raw_exec(db_path_, kSchemaVersion2);
  raw_exec(db_path_,
           "INSERT INTO jobs (id, state, revision, request_id, name, scene_json, create_time_ms, attempts, "
           "result_file) VALUES ('job-000001', 4, 5, 'old-key', 'old done', '{}', 11, 1, 'job-000001.h5'), "
           "('job-000002', 1, 1, NULL, 'old queued', '{}', 12, 0, 'job-000002.h5'); "
           "INSERT INTO jobs (id, state, scene_json, is_sweep) VALUES ('job-000003', 1, '{}', 1); "
           "INSERT INTO jobs (id, state, scene_json, parent_job_id, result_file) "
           "VALUES ('job-000004', 1, '{}', 'job-000003', 'job-000004.h5')");
  {
    JobStore store(db_path_);
    EXPECT_EQ(store.schema_version(), 3);
    EXPECT_EQ(JobStore::kSchemaVersion, 3);
    const auto done = store.get("job-000001");
    ASSERT_TRUE(done);
    EXPECT_EQ(done->owner, "local");
    EXPECT_EQ(done->request_id, "old-key");  // moved to the per-owner key, not lost
    EXPECT_EQ(done->revision, 5);
    EXPECT_EQ(done->state, JobState::kSucceeded);
    EXPECT_EQ(store.get("job-000004")->parent_job_id, "job-000003");
    EXPECT_EQ(store.children("job-000003").size(), 1u);
    for (const auto& r : store.list({}, 0, 100)) EXPECT_EQ(r.owner, "local") << r.id;

    // The old key still deduplicates for its owner, 'local'...
    const auto again = store.insert_queued(new_job("local", "old-key"));
    EXPECT_FALSE(again.inserted);
    EXPECT_EQ(again.job.id, "job-000001");
    // ...and is free for any other user.
    const auto alices = store.insert_queued(new_job("alice", "old-key"));
    EXPECT_TRUE(alices.inserted);
    EXPECT_EQ(alices.job.id, "job-000005");
    EXPECT_EQ(alices.job.owner, "alice");
  }
  // Reopening runs no step again.
  JobStore reopened(db_path_);
  EXPECT_EQ(reopened.schema_version(), 3);
  EXPECT_EQ(reopened.find_by_request_id("old-key", "alice")->id, "job-000005");
  EXPECT_EQ(reopened.find_by_request_id("old-key")->id, "job-000001");
}

TEST_F(JobStoreOwnerTest, RequestIdIsUniquePerOwner) {
  JobStore store(db_path_);
  const auto a = store.insert_queued(new_job("alice", "k"));
  const auto b = store.insert_queued(new_job("bob", "k"));
  const auto a2 = store.insert_queued(new_job("alice", "k"));
  EXPECT_TRUE(a.inserted);
  EXPECT_TRUE(b.inserted);
  EXPECT_FALSE(a2.inserted);
  EXPECT_EQ(a2.job.id, a.job.id);
  EXPECT_NE(a.job.id, b.job.id);
  EXPECT_EQ(store.find_by_request_id("k", "bob")->id, b.job.id);
  EXPECT_FALSE(store.find_by_request_id("k", "carol"));
}

TEST_F(JobStoreOwnerTest, SweepChildrenInheritTheOwnerAndListingFiltersByOwner) {
  JobStore store(db_path_);
  NewSweepChild child;
  child.job = new_job("someone-else");  // ignored: a child is its sweep's owner's
  const auto sweep = store.insert_sweep(new_job("alice", "s"), {child, child});
  for (const auto& c : sweep.children) EXPECT_EQ(c.owner, "alice");
  const auto bobs = store.insert_queued(new_job("bob"));
  EXPECT_EQ(store.list({}, 0, 100, std::string("bob")).size(), 1u);
  EXPECT_EQ(store.list({}, 0, 100, std::string("alice")).size(), 3u);
  EXPECT_EQ(store.list({}, 0, 100).size(), 4u);
  // Queued places an owner takes: the children, not the parent.
  EXPECT_EQ(store.count({JobState::kQueued}, std::string("alice"), /*runnable_only=*/true), 2);
  EXPECT_EQ(store.count({JobState::kQueued}, std::string("alice")), 3);
  EXPECT_EQ(store.count({JobState::kQueued}, std::string("bob"), true), 1);
  EXPECT_EQ(store.count({JobState::kQueued}), 4);
  EXPECT_EQ(ids_of(store.list({}, 0, 100, std::string("bob"))), std::vector<std::string>{bobs.job.id});
}

TEST_F(JobStoreOwnerTest, ClaimNextSkipsOwnersAtTheirRunningLimit) {
  JobStore store(db_path_);
  const auto a1 = store.insert_queued(new_job("alice")).job;
  const auto a2 = store.insert_queued(new_job("alice")).job;
  const auto b1 = store.insert_queued(new_job("bob")).job;
  EXPECT_EQ(store.claim_next(10, 1)->id, a1.id);
  // Alice runs one: her older a2 waits, bob's b1 is taken.
  EXPECT_EQ(store.claim_next(11, 1)->id, b1.id);
  EXPECT_FALSE(store.claim_next(12, 1));
  // A CANCELLING job still holds its worker: it counts.
  ASSERT_TRUE(store.transition(a1.id, {JobState::kRunning}, JobState::kCancelling));
  EXPECT_FALSE(store.claim_next(13, 1));
  ASSERT_TRUE(store.transition(a1.id, {JobState::kCancelling}, JobState::kCancelled));
  EXPECT_EQ(store.claim_next(14, 1)->id, a2.id);
  // Without a limit, the oldest is taken whoever owns it.
  const auto a3 = store.insert_queued(new_job("alice")).job;
  EXPECT_EQ(store.claim_next(15)->id, a3.id);
}

}  // namespace
}  // namespace sonodem::store
