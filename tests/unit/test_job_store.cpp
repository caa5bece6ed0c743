#include "store/job_store.hpp"
#include "support/raw_job_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace sonodem::store {
namespace {

using test_support::raw_exec;

namespace fs = std::filesystem;
using namespace std::string_literals;

// Bytes with embedded NULs and high bytes: what a serialized protobuf looks
// like, and what a C-string round trip would truncate.
const std::string kProgressBlob = "\x08\x01\x00\x10\xff\x00tail"s;
const std::string kErrorBlob = "\x00\x00\x0a\x05oops\x00"s;
const std::string kReportBlob = "r\x00\x01\x02\x00"s;

NewJob new_job(std::string name, std::string request_id = "", std::int64_t now_ms = 1000) {
  NewJob job;
  job.name = std::move(name);
  job.request_id = std::move(request_id);
  job.scene_json = R"({"name":"scene"})";
  job.now_ms = now_ms;
  return job;
}

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("sonodem-job-store-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_path_ = dir_ / "jobs.db";
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  // Inserts n jobs and returns their ids in insertion order.
  std::vector<std::string> insert_n(JobStore& store, int n) {
    std::vector<std::string> ids;
    for (int i = 0; i < n; ++i) {
      auto result = store.insert_queued(new_job("job " + std::to_string(i), "", 1000 + i));
      ids.push_back(result.job.id);
    }
    return ids;
  }

  fs::path dir_;
  fs::path db_path_;
};

TEST(JobStateTest, TerminalStatesAreExactlyTheEndStates) {
  EXPECT_FALSE(is_terminal(JobState::kQueued));
  EXPECT_FALSE(is_terminal(JobState::kRunning));
  EXPECT_FALSE(is_terminal(JobState::kCancelling));
  EXPECT_TRUE(is_terminal(JobState::kSucceeded));
  EXPECT_TRUE(is_terminal(JobState::kFailed));
  EXPECT_TRUE(is_terminal(JobState::kCancelled));
}

TEST_F(JobStoreTest, FreshDatabaseHasCurrentSchemaAndWal) {
  JobStore store(db_path_);
  EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
  EXPECT_EQ(store.journal_mode(), "wal");
  EXPECT_EQ(store.count({}), 0);
}

TEST_F(JobStoreTest, InsertAndGetRoundTripIncludingBinaryBlobs) {
  JobStore store(db_path_);
  const auto inserted = store.insert_queued(new_job("first", "req-1", 1234));
  ASSERT_TRUE(inserted.inserted);
  const JobRecord& job = inserted.job;
  EXPECT_EQ(job.id, "job-000001");
  EXPECT_EQ(job.seq, 1);
  EXPECT_EQ(job.state, JobState::kQueued);
  EXPECT_EQ(job.revision, 1);
  EXPECT_EQ(job.request_id, "req-1");
  EXPECT_EQ(job.name, "first");
  EXPECT_EQ(job.scene_json, R"({"name":"scene"})");
  EXPECT_EQ(job.create_time_ms, 1234);
  EXPECT_EQ(job.start_time_ms, 0);
  EXPECT_EQ(job.end_time_ms, 0);
  EXPECT_EQ(job.attempts, 0);
  EXPECT_EQ(job.result_file, "job-000001.h5");
  EXPECT_TRUE(job.progress_blob.empty());
  EXPECT_TRUE(job.error_blob.empty());
  EXPECT_TRUE(job.report_blob.empty());

  TransitionFields fields;
  fields.progress_blob = kProgressBlob;
  fields.error_blob = kErrorBlob;
  fields.report_blob = kReportBlob;
  fields.end_time_ms = 5678;
  ASSERT_TRUE(store.transition(job.id, {JobState::kQueued}, JobState::kFailed, fields));

  const auto read = store.get(job.id);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->progress_blob, kProgressBlob);
  EXPECT_EQ(read->progress_blob.size(), kProgressBlob.size());
  EXPECT_EQ(read->error_blob, kErrorBlob);
  EXPECT_EQ(read->report_blob, kReportBlob);
  EXPECT_EQ(read->end_time_ms, 5678);
  EXPECT_EQ(read->name, "first");
  EXPECT_EQ(read->create_time_ms, 1234);

  EXPECT_FALSE(store.get("job-999999"));
  EXPECT_FALSE(store.get(""));
}

TEST_F(JobStoreTest, JobWithoutRequestIdReadsBackEmpty) {
  JobStore store(db_path_);
  const auto a = store.insert_queued(new_job("a"));
  const auto b = store.insert_queued(new_job("b"));
  // Empty request_ids are "no key": they never collide with each other.
  EXPECT_TRUE(a.inserted);
  EXPECT_TRUE(b.inserted);
  EXPECT_NE(a.job.id, b.job.id);
  EXPECT_EQ(store.get(a.job.id)->request_id, "");
  EXPECT_FALSE(store.find_by_request_id(""));
}

TEST_F(JobStoreTest, IdsAreSequentialAndNeverReused) {
  JobStore store(db_path_);
  const auto ids = insert_n(store, 3);
  EXPECT_EQ(ids, (std::vector<std::string>{"job-000001", "job-000002", "job-000003"}));

  // Without AUTOINCREMENT SQLite would hand the deleted top rowid out again.
  raw_exec(db_path_, "DELETE FROM jobs WHERE seq = 3");
  EXPECT_FALSE(store.get("job-000003"));
  const auto next = store.insert_queued(new_job("after delete"));
  EXPECT_EQ(next.job.id, "job-000004");
  EXPECT_EQ(next.job.seq, 4);
  EXPECT_EQ(next.job.result_file, "job-000004.h5");
}

TEST_F(JobStoreTest, RequestIdDeduplicates) {
  JobStore store(db_path_);
  const auto first = store.insert_queued(new_job("first", "same-key", 100));
  ASSERT_TRUE(first.inserted);
  auto second_job = new_job("second", "same-key", 200);
  second_job.scene_json = R"({"name":"other"})";
  const auto second = store.insert_queued(second_job);

  EXPECT_FALSE(second.inserted);
  EXPECT_EQ(second.job.id, first.job.id);
  EXPECT_EQ(second.job.name, "first");
  EXPECT_EQ(second.job.scene_json, R"({"name":"scene"})");
  EXPECT_EQ(second.job.create_time_ms, 100);
  EXPECT_EQ(store.count({}), 1);

  const auto found = store.find_by_request_id("same-key");
  ASSERT_TRUE(found);
  EXPECT_EQ(found->id, first.job.id);
  EXPECT_FALSE(store.find_by_request_id("other-key"));

  // The failed insert must not have burnt a sequence number.
  EXPECT_EQ(store.insert_queued(new_job("third", "other-key")).job.id, "job-000002");
}

TEST_F(JobStoreTest, ClaimNextTakesOldestFirstAndCountsAttempts) {
  JobStore store(db_path_);
  const auto ids = insert_n(store, 3);

  const auto first = store.claim_next(5000);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->id, ids[0]);
  EXPECT_EQ(first->state, JobState::kRunning);
  EXPECT_EQ(first->attempts, 1);
  EXPECT_EQ(first->start_time_ms, 5000);
  EXPECT_EQ(first->revision, 2);
  EXPECT_EQ(store.get(ids[0])->state, JobState::kRunning);  // persisted, not just returned

  const auto second = store.claim_next(6000);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->id, ids[1]);

  // A drain hands the job back: it is the oldest queued again, and its
  // attempt counter continues from what the store holds.
  TransitionFields hand_back;
  hand_back.attempts = 0;
  ASSERT_TRUE(store.transition(ids[0], {JobState::kRunning}, JobState::kQueued, hand_back));
  const auto again = store.claim_next(7000);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->id, ids[0]);
  EXPECT_EQ(again->attempts, 1);
  EXPECT_EQ(again->start_time_ms, 7000);

  ASSERT_TRUE(store.claim_next(8000));  // ids[2]
  EXPECT_FALSE(store.claim_next(9000));
  EXPECT_EQ(store.count({JobState::kRunning}), 3);
}

TEST_F(JobStoreTest, ClaimNextOnEmptyStoreReturnsNothing) {
  JobStore store(db_path_);
  EXPECT_FALSE(store.claim_next(1));
}

TEST_F(JobStoreTest, TransitionIsCompareAndSet) {
  JobStore store(db_path_);
  const auto job = store.insert_queued(new_job("cas")).job;

  // Wrong from-state: nothing applies, nothing changes.
  TransitionFields fields;
  fields.end_time_ms = 42;
  fields.error_blob = kErrorBlob;
  EXPECT_FALSE(store.transition(job.id, {JobState::kRunning, JobState::kCancelling},
                                JobState::kSucceeded, fields));
  const auto unchanged = store.get(job.id);
  ASSERT_TRUE(unchanged);
  EXPECT_EQ(unchanged->state, JobState::kQueued);
  EXPECT_EQ(unchanged->revision, 1);
  EXPECT_EQ(unchanged->end_time_ms, 0);
  EXPECT_TRUE(unchanged->error_blob.empty());

  EXPECT_FALSE(store.transition("job-424242", {JobState::kQueued}, JobState::kCancelled));
  EXPECT_FALSE(store.transition(job.id, {}, JobState::kCancelled));

  // Right from-state (one of several): applies, revision + 1, unset fields
  // are left alone.
  const auto cancelling = store.transition(job.id, {JobState::kRunning, JobState::kQueued},
                                           JobState::kCancelling);
  ASSERT_TRUE(cancelling);
  EXPECT_EQ(cancelling->state, JobState::kCancelling);
  EXPECT_EQ(cancelling->revision, 2);
  EXPECT_EQ(cancelling->end_time_ms, 0);
  EXPECT_EQ(cancelling->create_time_ms, job.create_time_ms);

  TransitionFields done;
  done.end_time_ms = 99;
  done.report_blob = kReportBlob;
  const auto cancelled = store.transition(job.id, {JobState::kCancelling}, JobState::kCancelled, done);
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->revision, 3);
  EXPECT_EQ(cancelled->end_time_ms, 99);
  EXPECT_EQ(cancelled->report_blob, kReportBlob);

  // An explicitly empty blob clears; an unset one keeps.
  TransitionFields clear;
  clear.report_blob = "";
  const auto cleared = store.transition(job.id, {JobState::kCancelled}, JobState::kCancelled, clear);
  ASSERT_TRUE(cleared);
  EXPECT_TRUE(cleared->report_blob.empty());
  EXPECT_EQ(cleared->end_time_ms, 99);
  EXPECT_EQ(cleared->revision, 4);
}

TEST_F(JobStoreTest, UpdateProgressStoresBlobAndRaisesRevisionOnly) {
  JobStore store(db_path_);
  const auto job = store.insert_queued(new_job("progress")).job;

  ASSERT_TRUE(store.update_progress(job.id, 10, kProgressBlob));
  auto read = store.get(job.id);
  EXPECT_EQ(read->progress_blob, kProgressBlob);
  EXPECT_EQ(read->revision, 10);
  EXPECT_EQ(read->state, JobState::kQueued);

  ASSERT_TRUE(store.update_progress(job.id, 5, "newer"));
  read = store.get(job.id);
  EXPECT_EQ(read->progress_blob, "newer");
  EXPECT_EQ(read->revision, 10);  // never lowered

  EXPECT_FALSE(store.update_progress("job-777777", 1, "x"));
}

TEST_F(JobStoreTest, ListIsNewestFirstWithPagingAndStateFilter) {
  JobStore store(db_path_);
  const auto ids = insert_n(store, 5);  // seq 1..5
  ASSERT_TRUE(store.claim_next(1));      // job 1 RUNNING
  ASSERT_TRUE(store.transition(ids[3], {JobState::kQueued}, JobState::kCancelled));  // job 4

  auto ids_of = [](const std::vector<JobRecord>& jobs) {
    std::vector<std::string> out;
    for (const auto& j : jobs) out.push_back(j.id);
    return out;
  };

  EXPECT_EQ(ids_of(store.list({}, 0, 100)), (std::vector<std::string>{ids[4], ids[3], ids[2], ids[1], ids[0]}));
  const auto page1 = store.list({}, 0, 2);
  EXPECT_EQ(ids_of(page1), (std::vector<std::string>{ids[4], ids[3]}));
  const auto page2 = store.list({}, page1.back().seq, 2);
  EXPECT_EQ(ids_of(page2), (std::vector<std::string>{ids[2], ids[1]}));
  const auto page3 = store.list({}, page2.back().seq, 2);
  EXPECT_EQ(ids_of(page3), (std::vector<std::string>{ids[0]}));
  EXPECT_TRUE(store.list({}, page3.back().seq, 2).empty());

  EXPECT_EQ(ids_of(store.list({JobState::kQueued}, 0, 100)),
            (std::vector<std::string>{ids[4], ids[2], ids[1]}));
  EXPECT_EQ(ids_of(store.list({JobState::kQueued}, 5, 1)), (std::vector<std::string>{ids[2]}));
  EXPECT_EQ(ids_of(store.list({JobState::kRunning, JobState::kCancelled}, 0, 100)),
            (std::vector<std::string>{ids[3], ids[0]}));
  EXPECT_TRUE(store.list({JobState::kSucceeded}, 0, 100).empty());
  EXPECT_TRUE(store.list({}, 0, 0).empty());
}

TEST_F(JobStoreTest, CountHonoursStateFilter) {
  JobStore store(db_path_);
  insert_n(store, 4);
  ASSERT_TRUE(store.claim_next(1));
  EXPECT_EQ(store.count({}), 4);
  EXPECT_EQ(store.count({JobState::kQueued}), 3);
  EXPECT_EQ(store.count({JobState::kRunning}), 1);
  EXPECT_EQ(store.count({JobState::kQueued, JobState::kRunning}), 4);
  EXPECT_EQ(store.count({JobState::kFailed}), 0);
}

TEST_F(JobStoreTest, RecoverInterruptedRequeuesFailsAndCancels) {
  JobStore store(db_path_);
  const auto ids = insert_n(store, 5);
  constexpr int kMaxAttempts = 2;

  // ids[0]: RUNNING after 1 attempt -> requeued.
  ASSERT_TRUE(store.claim_next(10));
  // ids[1]: RUNNING after 2 attempts -> failed.
  ASSERT_TRUE(store.claim_next(20));
  ASSERT_TRUE(store.transition(ids[1], {JobState::kRunning}, JobState::kQueued));
  ASSERT_EQ(store.claim_next(30)->id, ids[1]);
  ASSERT_EQ(store.get(ids[1])->attempts, 2);
  // ids[2]: CANCELLING -> cancelled.
  ASSERT_TRUE(store.claim_next(40));
  ASSERT_TRUE(store.transition(ids[2], {JobState::kRunning}, JobState::kCancelling));
  // ids[3]: QUEUED, ids[4]: SUCCEEDED: untouched.
  ASSERT_TRUE(store.transition(ids[4], {JobState::kQueued}, JobState::kSucceeded));
  const auto succeeded_before = store.get(ids[4]);

  const std::string cancelled_blob = "cancel\x00why"s;
  const auto report = store.recover_interrupted(kMaxAttempts, 9999, kErrorBlob, cancelled_blob);
  EXPECT_EQ(report.requeued, (std::vector<std::string>{ids[0]}));
  EXPECT_EQ(report.failed, (std::vector<std::string>{ids[1]}));
  EXPECT_EQ(report.cancelled, (std::vector<std::string>{ids[2]}));

  const auto requeued = store.get(ids[0]);
  EXPECT_EQ(requeued->state, JobState::kQueued);
  EXPECT_EQ(requeued->attempts, 1);
  EXPECT_EQ(requeued->end_time_ms, 0);
  EXPECT_TRUE(requeued->error_blob.empty());

  const auto failed = store.get(ids[1]);
  EXPECT_EQ(failed->state, JobState::kFailed);
  EXPECT_EQ(failed->end_time_ms, 9999);
  EXPECT_EQ(failed->error_blob, kErrorBlob);

  const auto cancelled = store.get(ids[2]);
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_EQ(cancelled->end_time_ms, 9999);
  EXPECT_EQ(cancelled->error_blob, cancelled_blob);

  EXPECT_EQ(store.get(ids[3])->state, JobState::kQueued);
  EXPECT_EQ(store.get(ids[3])->revision, 1);
  EXPECT_EQ(store.get(ids[4])->revision, succeeded_before->revision);
  EXPECT_EQ(store.get(ids[4])->state, JobState::kSucceeded);

  // Each recovered job changed, so its revision moved.
  EXPECT_GT(requeued->revision, 2);

  // Nothing left to recover the second time.
  const auto again = store.recover_interrupted(kMaxAttempts, 10000, kErrorBlob, cancelled_blob);
  EXPECT_TRUE(again.requeued.empty());
  EXPECT_TRUE(again.failed.empty());
  EXPECT_TRUE(again.cancelled.empty());

  // The requeued job is the oldest queued one again.
  EXPECT_EQ(store.claim_next(11000)->id, ids[0]);
}

TEST_F(JobStoreTest, ReopenKeepsDataAndDoesNotReapplySchema) {
  std::string id;
  {
    JobStore store(db_path_);
    auto result = store.insert_queued(new_job("persisted", "key-1", 77));
    id = result.job.id;
    ASSERT_TRUE(store.update_progress(id, 3, kProgressBlob));
  }
  // Re-running the 0 -> 1 step would fail ("table jobs already exists"), so
  // opening at all shows the version was read and respected.
  JobStore reopened(db_path_);
  EXPECT_EQ(reopened.schema_version(), JobStore::kSchemaVersion);
  EXPECT_EQ(reopened.journal_mode(), "wal");
  const auto job = reopened.get(id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->name, "persisted");
  EXPECT_EQ(job->request_id, "key-1");
  EXPECT_EQ(job->create_time_ms, 77);
  EXPECT_EQ(job->progress_blob, kProgressBlob);
  EXPECT_EQ(job->revision, 3);
  EXPECT_FALSE(reopened.insert_queued(new_job("dupe", "key-1")).inserted);
  EXPECT_EQ(reopened.insert_queued(new_job("next")).job.id, "job-000002");
}

TEST_F(JobStoreTest, RefusesNewerSchemaVersionNamingBoth) {
  raw_exec(db_path_, "PRAGMA user_version = 99");
  try {
    JobStore store(db_path_);
    FAIL() << "a schema version 99 database was opened";
  } catch (const StoreError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("99"), std::string::npos) << message;
    EXPECT_NE(message.find(std::to_string(JobStore::kSchemaVersion)), std::string::npos) << message;
  }
}

TEST_F(JobStoreTest, ConcurrentClaimsTakeEveryJobExactlyOnce) {
  constexpr int kJobs = 200;
  JobStore shared(db_path_);
  JobStore second_connection(db_path_);  // stands in for a second process
  const auto ids = insert_n(shared, kJobs);

  std::mutex claimed_mutex;
  std::map<std::string, int> times_claimed;
  auto worker = [&](JobStore& store) {
    while (auto job = store.claim_next(1)) {
      std::lock_guard lock(claimed_mutex);
      ++times_claimed[job->id];
    }
  };
  std::vector<std::thread> threads;
  threads.emplace_back(worker, std::ref(shared));
  threads.emplace_back(worker, std::ref(shared));
  threads.emplace_back(worker, std::ref(second_connection));
  threads.emplace_back(worker, std::ref(second_connection));
  for (auto& t : threads) t.join();

  EXPECT_EQ(times_claimed.size(), static_cast<std::size_t>(kJobs));
  for (const auto& id : ids) EXPECT_EQ(times_claimed[id], 1) << id;
  EXPECT_EQ(shared.count({JobState::kQueued}), 0);
  EXPECT_EQ(shared.count({JobState::kRunning}), kJobs);
  for (const auto& job : second_connection.list({}, 0, kJobs)) EXPECT_EQ(job.attempts, 1) << job.id;
}

TEST_F(JobStoreTest, ConcurrentInsertsWithSameRequestIdCreateOneJob) {
  JobStore a(db_path_);
  JobStore b(db_path_);
  constexpr int kKeys = 50;
  std::vector<InsertResult> from_a, from_b;
  std::thread ta([&] {
    for (int i = 0; i < kKeys; ++i) from_a.push_back(a.insert_queued(new_job("a", "key-" + std::to_string(i))));
  });
  std::thread tb([&] {
    for (int i = 0; i < kKeys; ++i) from_b.push_back(b.insert_queued(new_job("b", "key-" + std::to_string(i))));
  });
  ta.join();
  tb.join();

  EXPECT_EQ(a.count({}), kKeys);
  for (int i = 0; i < kKeys; ++i) {
    // Exactly one side inserted each key, and both got the same job back.
    EXPECT_NE(from_a[i].inserted, from_b[i].inserted) << i;
    EXPECT_EQ(from_a[i].job.id, from_b[i].job.id) << i;
  }
}

}  // namespace
}  // namespace sonodem::store
