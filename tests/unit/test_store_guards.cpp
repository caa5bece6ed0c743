// The store's guards for one data dir: the id floor and its high-water
// mark, the data-dir lock, quick_check, write health, attempt file names.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "io/attempt_file.hpp"
#include "service/store_health.hpp"
#include "store/data_dir_lock.hpp"
#include "store/id_high_water.hpp"
#include "store/job_store.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::store {
namespace {

using test_support::TempDir;

NewJob job(const std::string& name) { return {name, "", R"({"name":"scene"})", 1000}; }

TEST(StoreGuards, ARaisedIdFloorMakesTheNextIdFollowItAndIsNeverLowered) {
  TempDir dir;
  JobStore store(dir.path / "jobs.sqlite");
  EXPECT_EQ(store.highest_seq(), 0);
  store.raise_id_floor(41);  // a fresh store: no sqlite_sequence row yet
  EXPECT_EQ(store.insert_queued(job("a")).job.id, "job-000042");
  store.raise_id_floor(10);
  EXPECT_EQ(store.insert_queued(job("b")).job.id, "job-000043");
  store.raise_id_floor(99);  // a store that has its row already
  EXPECT_EQ(store.insert_queued(job("c")).job.id, "job-000100");
  EXPECT_EQ(store.highest_seq(), 100);
}

TEST(StoreGuards, TheIdReservationSeesEveryInsertBeforeItsCommitAndCanRefuseIt) {
  TempDir dir;
  JobStore store(dir.path / "jobs.sqlite");
  std::vector<std::int64_t> seen;
  bool refuse = true;
  store.set_id_reservation([&](std::int64_t seq) {
    seen.push_back(seq);
    if (refuse) throw StoreError("no space for the mark", StoreError::Kind::kDiskFull);
  });
  EXPECT_THROW(store.insert_queued(job("refused")), StoreError);
  EXPECT_EQ(store.count({}), 0);  // rolled back
  refuse = false;
  EXPECT_EQ(store.insert_queued(job("taken")).job.seq, 1);  // the rolled-back seq, handed out once
  const auto sweep = store.insert_sweep(job("sweep"), {{job("c0"), ""}, {job("c1"), ""}});
  EXPECT_EQ(seen, (std::vector<std::int64_t>{1, 1, sweep.children.back().seq}));
}

TEST(StoreGuards, TheWriteListenerHearsOfCommitsThatWroteAndOfStorageFailures) {
  TempDir dir;
  JobStore store(dir.path / "jobs.sqlite");
  std::vector<std::string> heard;
  store.set_write_listener([&](const std::string& error) { heard.push_back(error); });
  EXPECT_FALSE(store.claim_next(1));  // wrote nothing: proves nothing
  EXPECT_TRUE(heard.empty());
  store.insert_queued(job("a"));
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0], "");
  store.set_id_reservation([](std::int64_t) { throw StoreError("disk full", StoreError::Kind::kDiskFull); });
  EXPECT_THROW(store.insert_queued(job("b")), StoreError);
  ASSERT_EQ(heard.size(), 2u);
  EXPECT_NE(heard[1].find("disk full"), std::string::npos);
  store.probe_write();
  EXPECT_EQ(heard.back(), "");
}

TEST(StoreGuards, QuickCheckSaysOkForASoundStoreAndNamesTheDamageOfAnother) {
  TempDir dir;
  const auto path = dir.path / "jobs.sqlite";
  {
    JobStore store(path);
    for (int i = 0; i < 50; ++i) store.insert_queued(job(std::string(200, 'x')));
    EXPECT_EQ(store.quick_check(), "ok");
  }
  // Page 2 onwards (the jobs table) overwritten; the header (page 1) intact.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4096 + 16);
    const std::string junk(3000, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  std::string result;
  try {
    JobStore store(path);
    result = store.quick_check();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreError::Kind::kDamaged) << e.what();
    result = e.what();
  }
  EXPECT_NE(result, "ok");
}

TEST(StoreGuards, TheHighWaterMarkRoundTripsAndAFileThatIsNotANumberIsRefused) {
  TempDir dir;
  EXPECT_EQ(read_id_high_water(dir.path), 0);
  write_id_high_water(dir.path, 1234);
  EXPECT_EQ(read_id_high_water(dir.path), 1234);
  std::ofstream(dir.path / "job-ids.high-water") << "12a\n";
  EXPECT_THROW(read_id_high_water(dir.path), StoreError);
}

TEST(StoreGuards, TheHighestResultFileIdCountsAttemptsAndSidecarsAndNothingElse) {
  TempDir dir;
  EXPECT_EQ(highest_result_file_seq(dir.path), 0);
  for (const char* name : {"job-000007.h5", "job-000009.attempt-2.h5.partial", "job-000003.h5.xdmf",
                           "job-ids.high-water", "jobs.sqlite", "job-.h5"}) {
    std::ofstream(dir.path / name) << "x";
  }
  EXPECT_EQ(highest_result_file_seq(dir.path), 9);
}

TEST(StoreGuards, ASecondLockOnTheSameDataDirIsRefusedNamingTheHoldersPid) {
  TempDir dir;
  auto first = std::make_unique<DataDirLock>(dir.path);
  try {
    DataDirLock second(dir.path);
    ADD_FAILURE() << "a second lock was granted";
  } catch (const DataDirInUse& e) {
    EXPECT_EQ(std::string(e.what()),
              "data dir " + dir.path.string() + " is in use by sonodem-server pid " + std::to_string(getpid()));
  }
  first.reset();
  EXPECT_NO_THROW(DataDirLock again(dir.path));
}

TEST(StoreGuards, AnAttemptFileIsNamedAfterItsJobAndNeverLikeAResultFile) {
  EXPECT_EQ(io::attempt_path("/d/job-000007.h5", 2), std::filesystem::path("/d/job-000007.attempt-2.h5.partial"));
}

TEST(StoreHealthTest, TheListenerHearsTheStateAtOnceAndEveryChangeWithTheReasons) {
  service::StoreHealth health;
  std::vector<std::pair<bool, std::string>> heard;
  health.set_listener([&](bool serving, const std::string& reason) { heard.emplace_back(serving, reason); });
  health.set(service::StoreHealth::Condition::kDiskLow, "disk full: 1 MiB free");
  health.set(service::StoreHealth::Condition::kDiskLow, "disk full: 1 MiB free");  // no change: not told
  health.set(service::StoreHealth::Condition::kDiskLow, "");
  ASSERT_EQ(heard.size(), 3u);
  EXPECT_EQ(heard[0], (std::pair<bool, std::string>{true, ""}));
  EXPECT_EQ(heard[1], (std::pair<bool, std::string>{false, "disk full: 1 MiB free"}));
  EXPECT_EQ(heard[2], (std::pair<bool, std::string>{true, ""}));
  EXPECT_TRUE(health.serving());
}

}  // namespace
}  // namespace sonodem::store
