// A data dir on a small tmpfs filled to the last byte: the server stays up,
// calls that need to write fail with the reason, the store stays intact,
// and work goes on once there is space again. Skipped where no tmpfs can be
// mounted (not root).
#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "service/server_process.hpp"
#include "store/job_store.hpp"
#include "support/temp_dir.hpp"
#include "support/tmpfs_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;
using Health = grpc::health::v1::HealthCheckResponse;

grpc::Status submit(v1::SimulationService::Stub& stub, const v1::Scene& scene, std::string* id = nullptr) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  const auto status = stub.SubmitJob(ctx.get(), request, &response);
  if (id) *id = response.job().id();
  return status;
}

Health::ServingStatus health(const ServerProcess& server) {
  auto stub = grpc::health::v1::Health::NewStub(server.channel());
  grpc::health::v1::HealthCheckRequest request;
  Health response;
  auto ctx = context_with_deadline();
  if (!stub->Check(ctx.get(), request, &response).ok()) return Health::UNKNOWN;
  return response.status();
}

// Health follows the workers' checks: polled, not sampled once.
Health::ServingStatus wait_for_health(const ServerProcess& server, Health::ServingStatus want) {
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  Health::ServingStatus now = health(server);
  while (now != want && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
    now = health(server);
  }
  return now;
}

v1::Job wait_ended(v1::SimulationService::Stub& stub, const std::string& id) {
  return wait_for_job(stub, id, [](const v1::Job& j) { return is_terminal(j.state()); }, 120s);
}

int list_size(v1::SimulationService::Stub& stub, grpc::Status* status) {
  v1::ListJobsRequest request;
  v1::ListJobsResponse response;
  auto ctx = context_with_deadline();
  *status = stub.ListJobs(ctx.get(), request, &response);
  return response.jobs_size();
}

std::string quick_check(const std::filesystem::path& data_dir) {
  store::JobStore store(data_dir / "jobs.sqlite");
  return store.quick_check();
}

#define MOUNT_OR_SKIP(tmpfs) \
  if (!(tmpfs).mounted()) GTEST_SKIP() << "no tmpfs for a full disk: " << (tmpfs).why_not()

TEST(FullDisk, AStoreWriteThatFailsFailsThatCallAloneAndTheServerStaysUp) {
  TmpfsDir disk(16);
  MOUNT_OR_SKIP(disk);
  TempDir aux;
  const auto data = disk.path() / "data";
  // No free-space floor: the store's own write is what fails.
  ServerProcess server(data, {"--workers", "1", "--min-free-disk-gib", "0", "--acoustic-cache-gib", "0"}, aux.path);
  auto stub = server.stub();
  std::string first;
  ASSERT_TRUE(submit(*stub, single_bubble_scene(), &first).ok());
  ASSERT_EQ(wait_ended(*stub, first).state(), v1::SUCCEEDED);

  disk.fill();
  const grpc::Status refused = submit(*stub, single_bubble_scene());
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("disk full"), std::string::npos) << refused.error_message();
  EXPECT_EQ(wait_for_health(server, Health::NOT_SERVING), Health::NOT_SERVING);
  // Reads go on.
  grpc::Status listed;
  EXPECT_EQ(list_size(*stub, &listed), 1);
  EXPECT_TRUE(listed.ok()) << listed.error_message();
  EXPECT_EQ(get_job(*stub, first).state(), v1::SUCCEEDED);
  EXPECT_TRUE(server.running());

  disk.unfill();
  EXPECT_EQ(quick_check(data), "ok");
  std::string second;
  ASSERT_TRUE(submit(*stub, single_bubble_scene(), &second).ok());
  EXPECT_EQ(wait_ended(*stub, second).state(), v1::SUCCEEDED);
  EXPECT_EQ(wait_for_health(server, Health::SERVING), Health::SERVING);
}

TEST(FullDisk, AJobThatRunsOutOfDiskFailsWithDiskFullAndTheNextWaitsForSpace) {
  TmpfsDir disk(32);
  MOUNT_OR_SKIP(disk);
  TempDir aux;
  const auto data = disk.path() / "data";
  // A floor of 4 MiB: more than the running job has written when the disk
  // fills, so removing its file does not let the next job start.
  ServerProcess server(data,
                       {"--workers", "1", "--min-free-disk-gib", "0.004", "--acoustic-cache-gib", "0",
                        "--max-job-output-gib", "1"},
                       aux.path);
  auto stub = server.stub();
  std::string running, next;
  ASSERT_TRUE(submit(*stub, long_running_scene(), &running).ok());
  ASSERT_TRUE(submit(*stub, single_bubble_scene(), &next).ok());
  ASSERT_EQ(wait_for_job(*stub, running, [](const v1::Job& j) { return j.progress().fraction() > 0; }).state(),
            v1::RUNNING);

  disk.fill();
  const v1::Job failed = wait_ended(*stub, running);
  EXPECT_EQ(failed.state(), v1::FAILED);
  EXPECT_EQ(failed.error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  EXPECT_NE(failed.error().message().find("disk full"), std::string::npos) << failed.error().message();
  // Its unreadable attempt is gone, and no result file claims to be one.
  EXPECT_FALSE(std::filesystem::exists(data / (running + ".h5")));
  EXPECT_FALSE(std::filesystem::exists(data / (running + ".attempt-1.h5.partial")));

  // Below the floor: nothing is started, nothing is taken, with the reason.
  ASSERT_LT(std::filesystem::space(data).available, std::uintmax_t{4} << 20)
      << "the failed attempt's file freed more than the floor; the rest of the test would prove nothing";
  EXPECT_EQ(get_job(*stub, next).state(), v1::QUEUED);
  const grpc::Status refused = submit(*stub, single_bubble_scene());
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("--min-free-disk-gib"), std::string::npos) << refused.error_message();
  EXPECT_EQ(wait_for_health(server, Health::NOT_SERVING), Health::NOT_SERVING);
  EXPECT_EQ(get_job(*stub, next).state(), v1::QUEUED);

  disk.unfill();
  EXPECT_EQ(wait_ended(*stub, next).state(), v1::SUCCEEDED);
  EXPECT_EQ(wait_for_health(server, Health::SERVING), Health::SERVING);
  EXPECT_EQ(quick_check(data), "ok");
}

TEST(FullDisk, AServerStartedOnAFullDiskComesUpReadOnly) {
  TmpfsDir disk(16);
  MOUNT_OR_SKIP(disk);
  TempDir aux;
  const auto data = disk.path() / "data";
  // The long job's estimated output is more than admission allows by
  // default on so small a disk; it never gets to write that much here.
  const std::vector<std::string> args = {"--workers", "1", "--min-free-disk-gib", "0.001", "--acoustic-cache-gib",
                                         "0", "--max-job-output-gib", "1"};
  std::string done, interrupted, queued;
  {
    ServerProcess server(data, args, aux.path);
    auto stub = server.stub();
    ASSERT_TRUE(submit(*stub, single_bubble_scene(), &done).ok());
    ASSERT_EQ(wait_ended(*stub, done).state(), v1::SUCCEEDED);
    const grpc::Status long_submit = submit(*stub, long_running_scene(), &interrupted);
    ASSERT_TRUE(long_submit.ok()) << long_submit.error_message();
    ASSERT_TRUE(submit(*stub, single_bubble_scene(), &queued).ok());
    ASSERT_EQ(wait_for_state(*stub, interrupted, v1::RUNNING).state(), v1::RUNNING);
    server.stop(SIGKILL);  // recovery will have something to write
  }
  // Removed here, not by the server: it would free the space recovery needs.
  std::filesystem::remove(data / (interrupted + ".attempt-1.h5.partial"));
  disk.fill();

  ServerProcess server(data, args, aux.path);
  auto stub = server.stub();
  EXPECT_EQ(wait_for_health(server, Health::NOT_SERVING), Health::NOT_SERVING);
  grpc::Status listed;
  EXPECT_EQ(list_size(*stub, &listed), 3);
  EXPECT_TRUE(listed.ok()) << listed.error_message();
  EXPECT_EQ(get_job(*stub, done).state(), v1::SUCCEEDED);
  EXPECT_EQ(get_job(*stub, queued).state(), v1::QUEUED);  // not claimed
  const grpc::Status refused = submit(*stub, single_bubble_scene());
  EXPECT_TRUE(refused.error_code() == grpc::StatusCode::UNAVAILABLE ||
              refused.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
      << refused.error_code() << " " << refused.error_message();
  EXPECT_NE(refused.error_message().find("read-only"), std::string::npos) << refused.error_message();
  EXPECT_EQ(get_job(*stub, queued).state(), v1::QUEUED);

  // Space again: the recovery is written and work goes on.
  disk.unfill();
  const v1::Job again = wait_for_job(*stub, interrupted, [](const v1::Job& j) { return j.attempts() == 2; });
  EXPECT_EQ(again.attempts(), 2);
  v1::CancelJobRequest cancel;
  cancel.set_job_id(interrupted);
  v1::Job response;
  auto ctx = context_with_deadline();
  EXPECT_TRUE(stub->CancelJob(ctx.get(), cancel, &response).ok());
  EXPECT_EQ(wait_ended(*stub, queued).state(), v1::SUCCEEDED);
  EXPECT_EQ(wait_for_health(server, Health::SERVING), Health::SERVING);
  EXPECT_EQ(quick_check(data), "ok");
}

}  // namespace
}  // namespace sonodem::test_support
