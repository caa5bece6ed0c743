// One owner of a data dir, ids that never come back, and result files that
// only ever appear whole: through real server processes on one data dir.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "io/hdf5_result_reader.hpp"
#include "service/server_process.hpp"
#include "store/job_store.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

ino_t inode_of(const std::filesystem::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? st.st_ino : 0;
}

v1::Job wait_ended(v1::SimulationService::Stub& stub, const std::string& id) {
  return wait_for_job(stub, id, [](const v1::Job& j) { return is_terminal(j.state()); }, 120s);
}

TEST(DataDir, ASecondServerOnTheSameDataDirRefusesToStartNamingTheFirstsPid) {
  TempDir dir;
  auto first = std::make_unique<ServerProcess>(dir.path, std::vector<std::string>{});
  std::string out;
  const int rc = run_command(
      fmt::format("{} --listen 127.0.0.1:0 --data-dir {} 2>&1", SONODEM_SERVER_BIN, dir.path.string()), &out);
  EXPECT_NE(rc, 0) << out;
  EXPECT_NE(out.find(fmt::format("data dir {} is in use by sonodem-server pid {}", dir.path.string(), first->pid())),
            std::string::npos)
      << out;

  // The first one serves on, untouched.
  auto stub = first->stub();
  const std::string id = submit_job(*stub, single_bubble_scene()).job().id();
  EXPECT_EQ(wait_ended(*stub, id).state(), v1::SUCCEEDED);

  // The lock dies with its holder (even kill -9): the next server starts.
  first->stop(SIGKILL);
  first.reset();
  ServerProcess next(dir.path, {});
  EXPECT_EQ(get_job(*next.stub(), id).state(), v1::SUCCEEDED);
}

TEST(DataDir, ACreatedAgainJobStoreLeavesFinishedFilesAloneAndIdsContinue) {
  TempDir dir;
  std::string first_id, first_bytes;
  {
    ServerProcess server(dir.path, {"--workers", "1"});
    auto stub = server.stub();
    first_id = submit_job(*stub, single_bubble_scene()).job().id();
    const v1::Job done = wait_ended(*stub, first_id);
    ASSERT_EQ(done.state(), v1::SUCCEEDED);
    first_bytes = read_bytes(dir.path / done.result_file());
    ASSERT_FALSE(first_bytes.empty());
    ASSERT_EQ(server.stop(SIGTERM), 0);
  }
  for (const char* name : {"jobs.sqlite", "jobs.sqlite-wal", "jobs.sqlite-shm"}) {
    std::filesystem::remove(dir.path / name);
  }

  // With the high-water mark: the next id follows the old ones.
  {
    ServerProcess server(dir.path, {"--workers", "1"});
    auto stub = server.stub();
    const std::string second = submit_job(*stub, single_bubble_scene()).job().id();
    EXPECT_EQ(first_id, "job-000001");
    EXPECT_EQ(second, "job-000002");
    EXPECT_EQ(wait_ended(*stub, second).state(), v1::SUCCEEDED);
    EXPECT_EQ(read_bytes(dir.path / (first_id + ".h5")), first_bytes);
    ASSERT_EQ(server.stop(SIGTERM), 0);
  }

  // Without it too (removed as well): the result files alone keep the ids.
  for (const char* name : {"jobs.sqlite", "jobs.sqlite-wal", "jobs.sqlite-shm", "job-ids.high-water"}) {
    std::filesystem::remove(dir.path / name);
  }
  ServerProcess server(dir.path, {"--workers", "1"});
  auto stub = server.stub();
  const std::string third = submit_job(*stub, single_bubble_scene()).job().id();
  EXPECT_EQ(third, "job-000003");
  EXPECT_EQ(wait_ended(*stub, third).state(), v1::SUCCEEDED);
  EXPECT_EQ(read_bytes(dir.path / (first_id + ".h5")), first_bytes);
}

TEST(DataDir, AKilledAttemptWritesItsOwnFileAndNeverReplacesAFinishedOne) {
  TempDir dir;
  std::string done_id, done_bytes, long_id;
  {
    ServerProcess server(dir.path, {"--workers", "1"});
    auto stub = server.stub();
    done_id = submit_job(*stub, single_bubble_scene()).job().id();
    ASSERT_EQ(wait_ended(*stub, done_id).state(), v1::SUCCEEDED);
    done_bytes = read_bytes(dir.path / (done_id + ".h5"));
    long_id = submit_job(*stub, long_running_scene()).job().id();
    // Running and writing: into its attempt's file, not under the final name.
    const v1::Job running =
        wait_for_job(*stub, long_id, [](const v1::Job& j) { return j.progress().fraction() > 0; });
    ASSERT_EQ(running.state(), v1::RUNNING);
    EXPECT_TRUE(std::filesystem::exists(dir.path / (long_id + ".attempt-1.h5.partial")));
    EXPECT_FALSE(std::filesystem::exists(dir.path / (long_id + ".h5")));
    server.stop(SIGKILL);
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path / (long_id + ".h5")));
  EXPECT_EQ(read_bytes(dir.path / (done_id + ".h5")), done_bytes);

  // The next start drops the killed attempt's file and runs attempt 2.
  ServerProcess server(dir.path, {"--workers", "1"});
  auto stub = server.stub();
  EXPECT_FALSE(std::filesystem::exists(dir.path / (long_id + ".attempt-1.h5.partial")));
  // (The stored progress is attempt 1's until attempt 2 reports: wait for
  // the second attempt's file itself.)
  const auto second_attempt = dir.path / (long_id + ".attempt-2.h5.partial");
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!std::filesystem::exists(second_attempt) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(std::filesystem::exists(second_attempt));
  EXPECT_EQ(get_job(*stub, long_id).attempts(), 2);
  EXPECT_FALSE(std::filesystem::exists(dir.path / (long_id + ".h5")));
  v1::CancelJobRequest cancel;
  cancel.set_job_id(long_id);
  v1::Job cancelled;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->CancelJob(ctx.get(), cancel, &cancelled).ok());
  ASSERT_EQ(wait_ended(*stub, long_id).state(), v1::CANCELLED);
  // The ended attempt is the result file now, whole and readable.
  EXPECT_FALSE(std::filesystem::exists(dir.path / (long_id + ".attempt-2.h5.partial")));
  EXPECT_NO_THROW(io::Hdf5ResultReader(dir.path / (long_id + ".h5")));
  EXPECT_EQ(read_bytes(dir.path / (done_id + ".h5")), done_bytes);
}

TEST(DataDir, ARerunOfAFinishedJobReplacesItsFileWithoutTruncatingIt) {
  TempDir dir;
  std::string id, bytes;
  {
    ServerProcess server(dir.path, {"--workers", "1"});
    auto stub = server.stub();
    id = submit_job(*stub, single_bubble_scene()).job().id();
    ASSERT_EQ(wait_ended(*stub, id).state(), v1::SUCCEEDED);
    bytes = read_bytes(dir.path / (id + ".h5"));
    ASSERT_EQ(server.stop(SIGTERM), 0);
  }
  // As if the server died after the rename but before the store heard the
  // job had ended: the store says RUNNING, the finished file exists.
  {
    store::JobStore store(dir.path / "jobs.sqlite");
    ASSERT_TRUE(store.transition(id, {store::JobState::kSucceeded}, store::JobState::kRunning));
  }
  // A reader holding the finished file open.
  std::ifstream reader(dir.path / (id + ".h5"), std::ios::binary);
  ASSERT_TRUE(reader.is_open());
  const ino_t first_inode = inode_of(dir.path / (id + ".h5"));

  ServerProcess server(dir.path, {"--workers", "1"});
  auto stub = server.stub();
  const v1::Job rerun = wait_for_job(*stub, id, [](const v1::Job& j) {
    return j.attempts() == 2 && is_terminal(j.state());
  }, 120s);
  ASSERT_EQ(rerun.state(), v1::SUCCEEDED);
  // The reader's file was never truncated: it reads the first run whole.
  std::stringstream held;
  held << reader.rdbuf();
  EXPECT_EQ(held.str(), bytes);
  // The name now holds the rerun's own file, put there by a rename.
  EXPECT_NE(inode_of(dir.path / (id + ".h5")), first_inode);
  EXPECT_NO_THROW(io::Hdf5ResultReader(dir.path / (id + ".h5")));
}

}  // namespace
}  // namespace sonodem::test_support
