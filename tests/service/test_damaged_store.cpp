// A job store that fails PRAGMA quick_check at start: the server comes up,
// says NOT_SERVING, refuses submits with the reason, and a call that reads
// a damaged page fails alone.
#include <gtest/gtest.h>

#include <fstream>

#include "grpc/health/v1/health.grpc.pb.h"
#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

TEST(DamagedStore, AStoreThatFailsItsCheckAtStartLeavesTheServerUpNotServingAndRefusingSubmits) {
  TempDir dir;
  std::string id;
  {
    ServerProcess server(dir.path, {"--workers", "1"});
    auto stub = server.stub();
    for (int i = 0; i < 40; ++i) {
      v1::SubmitJobRequest request;
      *request.mutable_scene() = single_bubble_scene();
      request.mutable_scene()->set_name(std::string(200, 'n'));  // rows spanning several pages
      v1::SubmitJobResponse response;
      auto ctx = context_with_deadline();
      ASSERT_TRUE(stub->SubmitJob(ctx.get(), request, &response).ok());
      id = response.job().id();
    }
    // A clean stop folds the WAL into the file, so the damage below is not
    // simply replayed over.
    ASSERT_EQ(server.stop(SIGTERM), 0);
  }
  {
    // Everything after the first page (the header stays sound) overwritten.
    std::fstream f(dir.path / "jobs.sqlite", std::ios::in | std::ios::out | std::ios::binary);
    ASSERT_TRUE(f.is_open());
    f.seekp(4096 + 16);
    const std::string junk(8000, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  std::filesystem::remove(dir.path / "jobs.sqlite-wal");
  std::filesystem::remove(dir.path / "jobs.sqlite-shm");

  ServerProcess server(dir.path, {"--workers", "1"});
  auto health = grpc::health::v1::Health::NewStub(server.channel());
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hres;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(health->Check(ctx.get(), hreq, &hres).ok());
  EXPECT_EQ(hres.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);

  auto stub = server.stub();
  v1::SubmitJobRequest request;
  *request.mutable_scene() = single_bubble_scene();
  v1::SubmitJobResponse response;
  ctx = context_with_deadline();
  const grpc::Status refused = stub->SubmitJob(ctx.get(), request, &response);
  EXPECT_FALSE(refused.ok());
  EXPECT_TRUE(refused.error_code() == grpc::StatusCode::UNAVAILABLE ||
              refused.error_code() == grpc::StatusCode::DATA_LOSS)
      << refused.error_code() << " " << refused.error_message();
  EXPECT_NE(refused.error_message().find("quick_check"), std::string::npos) << refused.error_message();

  // A read of a damaged page fails that call; the server answers the next.
  v1::ListJobsRequest list;
  v1::ListJobsResponse jobs;
  ctx = context_with_deadline();
  const grpc::Status listed = stub->ListJobs(ctx.get(), list, &jobs);
  if (!listed.ok()) EXPECT_EQ(listed.error_code(), grpc::StatusCode::DATA_LOSS) << listed.error_message();
  EXPECT_TRUE(server.running());
  ctx = context_with_deadline();
  EXPECT_TRUE(health->Check(ctx.get(), hreq, &hres).ok());
}

}  // namespace
}  // namespace sonodem::test_support
