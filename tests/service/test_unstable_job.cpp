// A job that passes validation and goes numerically unstable in the run
// (issue 6), through a real sonodem-server on loopback: it must end FAILED
// with the reason and the simulated time where it happened, and the results
// it wrote before the failure must stay readable (ListResults, ReadSeries,
// DownloadResults), finite, and none of them after the failure.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

// The single bubble (R0 = 10 um in liquid Al) driven at 0.3 MPa collapses
// inertially about 40 us in; a Runge-Kutta-Merson step floor of 1e-9 s
// (the largest min_step_s the validation allows) cannot follow that
// collapse, so the run stops there with a SolverError. Until then the
// bubble oscillates gently and hundreds of samples are written.
constexpr const char* kUnstableScene = R"({
  "name": "unstable-collapse",
  "end_time_s": 1e-4,
  "drive": {"harmonic": {"amplitude_pa": 3e5, "frequency_hz": 17700}},
  "numerics": {"bubble": {"min_step_s": 1e-9, "initial_step_s": 1e-9}}
})";

TEST(UnstableJob, FailsWithTheReasonAndSimTimeAndKeepsItsPartialResults) {
  ServerProcess server;
  auto stub = server.stub();

  // It passes validation: the submit is accepted and queued.
  v1::SubmitJobRequest request;
  *request.mutable_scene() = io::parse_scene_json(kUnstableScene);
  v1::SubmitJobResponse submitted;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub->SubmitJob(ctx.get(), request, &submitted);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const std::string id = submitted.job().id();
  ASSERT_FALSE(id.empty());

  const v1::Job job = wait_for_job(*stub, id, [](const v1::Job& j) { return is_terminal(j.state()); }, 60s);
  ASSERT_EQ(job.state(), v1::FAILED) << v1::JobState_Name(job.state()) << ": " << job.error().message();
  EXPECT_EQ(job.attempts(), 1);  // a numerical failure is final, not retried

  // The reason and the simulated time, in the message and as a field.
  const std::string& message = job.error().message();
  EXPECT_EQ(job.error().code(), static_cast<int>(grpc::StatusCode::ABORTED)) << message;
  EXPECT_NE(message.find("min_step_s"), std::string::npos) << message;
  EXPECT_NE(message.find("bubble stage"), std::string::npos) << message;
  ASSERT_TRUE(job.error().has_sim_time_s()) << message;
  const double failed_at = job.error().sim_time_s();
  EXPECT_GT(failed_at, 0.0);
  EXPECT_LT(failed_at, 1e-4);  // during the run, not at its start or end
  const auto at = message.find("t = ");
  ASSERT_NE(at, std::string::npos) << message;
  // The message prints the time with 10 significant digits: it is the same
  // time as the field to 1e-9 relative.
  EXPECT_NEAR(std::stod(message.substr(at + 4)), failed_at, 1e-9 * failed_at) << message;

  // ListResults: the partial file is there with the bubble's series.
  v1::ListResultsRequest list_request;
  list_request.set_job_id(id);
  v1::ListResultsResponse listing;
  ctx = context_with_deadline();
  const grpc::Status listed = stub->ListResults(ctx.get(), list_request, &listing);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  const std::set<std::string> series(listing.series().begin(), listing.series().end());
  for (const char* name : {"bubble/radius", "bubble/wall_velocity", "bubble/gas_pressure"}) {
    EXPECT_TRUE(series.count(name)) << name;
  }
  EXPECT_GT(listing.file_size_bytes(), 0u);

  // ReadSeries: samples from t = 0 up to (not past) the failure, all finite,
  // the radius positive and starting at R0.
  v1::ReadSeriesRequest read;
  read.set_job_id(id);
  read.set_name("bubble/radius");
  v1::Series radius;
  ctx = context_with_deadline();
  const grpc::Status got = stub->ReadSeries(ctx.get(), read, &radius);
  ASSERT_TRUE(got.ok()) << got.error_message();
  ASSERT_GE(radius.value_size(), 1) << "no sample before the failure is readable";
  ASSERT_EQ(radius.time_s_size(), radius.value_size());
  EXPECT_EQ(radius.total_samples(), static_cast<std::uint64_t>(radius.value_size()));
  EXPECT_EQ(radius.time_s(0), 0.0);
  EXPECT_DOUBLE_EQ(radius.value(0), 10e-6);
  EXPECT_LE(radius.time_s(radius.time_s_size() - 1), failed_at);
  // With 40 samples per natural period (3.1 us) hundreds precede a failure
  // tens of microseconds in.
  EXPECT_GT(radius.value_size(), 100);
  // The failed job still says what ran (as its result file does).
  EXPECT_GT(job.effects_size(), 0);
  std::printf("  FAILED at t = %.6g s with %d samples readable (Job: %d effects, %d summary entries): %s\n",
              failed_at, radius.value_size(), job.effects_size(), static_cast<int>(job.summary_size()),
              message.c_str());
  for (int i = 0; i < radius.value_size(); ++i) {
    ASSERT_TRUE(std::isfinite(radius.value(i)) && radius.value(i) > 0.0) << "sample " << i;
    ASSERT_TRUE(std::isfinite(radius.time_s(i))) << "sample " << i;
  }

  // DownloadResults: the whole file, which says it failed and why.
  grpc::ClientContext dctx;
  dctx.set_deadline(std::chrono::system_clock::now() + 30s);
  v1::DownloadResultsRequest download;
  download.set_job_id(id);
  auto reader = stub->DownloadResults(&dctx, download);
  std::string bytes;
  v1::FileChunk chunk;
  while (reader->Read(&chunk)) bytes += chunk.data();
  const grpc::Status downloaded = reader->Finish();
  ASSERT_TRUE(downloaded.ok()) << downloaded.error_message();
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
  const auto local = std::filesystem::temp_directory_path() / ("sonodem-unstable-" + std::to_string(getpid()) + ".h5");
  std::ofstream(local, std::ios::binary) << bytes;
  {
    io::Hdf5ResultReader file(local);
    const auto info = file.run_info();
    EXPECT_EQ(info.at("status"), "failed");
    EXPECT_EQ(info.at("error"), message);
    const auto data = file.read_series("bubble/radius");
    EXPECT_EQ(data.value.size(), static_cast<std::size_t>(radius.value_size()));
  }
  std::filesystem::remove(local);

  // The server is fine afterwards: a healthy job still succeeds.
  v1::SubmitJobRequest healthy;
  *healthy.mutable_scene() = single_bubble_scene(1e-5);
  ctx = context_with_deadline();
  ASSERT_TRUE(stub->SubmitJob(ctx.get(), healthy, &submitted).ok());
  const v1::Job next = wait_for_job(*stub, submitted.job().id(), [](const v1::Job& j) { return is_terminal(j.state()); }, 60s);
  EXPECT_EQ(next.state(), v1::SUCCEEDED) << next.error().message();
}

}  // namespace
}  // namespace sonodem::test_support
