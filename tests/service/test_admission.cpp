// Admission through the real server (issue 11 items 2 and 6): a small
// request that asks for an enormous scene is refused with the field named,
// validate_only and submit alike, before any work; a scene over a per-job
// limit is refused with RESOURCE_EXHAUSTED naming the limit's option; a
// job_trace longer than the table cap is refused before it is read whole;
// and nothing is stored for any refusal (ListJobs stays empty).
#include <gtest/gtest.h>

#include <map>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

struct Reply {
  grpc::Status status;
  std::map<std::string, v1::FieldViolation> by_field;
};

Reply submit(v1::SimulationService::Stub& stub, const v1::Scene& scene, bool validate_only) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  request.set_validate_only(validate_only);
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  Reply reply;
  reply.status = stub.SubmitJob(ctx.get(), request, &response);
  v1::ErrorDetails details;
  if (!reply.status.ok() && details.ParseFromString(reply.status.error_details())) {
    for (const auto& v : details.field_violations()) reply.by_field[v.field()] = v;
  }
  return reply;
}

int listed_jobs(v1::SimulationService::Stub& stub) {
  v1::ListJobsResponse jobs;
  auto ctx = context_with_deadline();
  EXPECT_TRUE(stub.ListJobs(ctx.get(), v1::ListJobsRequest(), &jobs).ok());
  return jobs.jobs_size();
}

v1::Scene paper() { return io::parse_scene_json(io::find_example_scene("paper")->json); }

// The probe's request: 2147483647 columns once cost 12.5 GB and 54 s, or an
// OOM kill under a 2 GiB limit. The server here runs under the test's
// 30 s deadline per call and must answer both calls, then still serve.
TEST(Admission, AnOverflowingClusterGridIsRefusedNamingTheField) {
  ServerProcess server;
  auto stub = server.stub();
  v1::Scene scene = paper();
  scene.mutable_clusters()->mutable_grid()->set_columns(2147483647);
  for (const bool validate_only : {true, false}) {
    const Reply r = submit(*stub, scene, validate_only);
    ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << r.status.error_message();
    ASSERT_EQ(r.by_field.count("clusters.grid.columns"), 1u) << r.status.error_message();
    EXPECT_EQ(r.by_field.at("clusters.grid.columns").value(), "2147483647");
    EXPECT_EQ(r.by_field.at("clusters.grid.columns").valid_range(), "[1, 1000]");
  }
  EXPECT_EQ(listed_jobs(*stub), 0);
  EXPECT_TRUE(submit(*stub, paper(), true).status.ok());
  EXPECT_TRUE(server.running());
}

TEST(Admission, ScenesOverThePerJobLimitsAreRefusedNamingTheOption) {
  ServerProcess server({"--max-job-memory-gib", "4", "--max-job-hours", "0.001", "--max-job-output-gib", "0.05"});
  auto stub = server.stub();

  // 5e7 cells with bubbles: ~8.6 GB (and weeks).
  v1::Scene crucible = paper();
  crucible.mutable_numerics()->mutable_acoustic()->set_grid_spacing_m(1.45e-5);
  crucible.mutable_effects()->set_dem("off");
  crucible.clear_clusters();
  crucible.mutable_outputs()->clear_snapshot_times_s();
  crucible.mutable_outputs()->clear_field_snapshot_times_s();
  crucible.set_end_time_s(1e-6);
  for (const bool validate_only : {true, false}) {
    const Reply r = submit(*stub, crucible, validate_only);
    ASSERT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << r.status.error_message();
    ASSERT_EQ(r.by_field.count("cost_estimate.memory_bytes"), 1u) << r.status.error_message();
    EXPECT_EQ(r.by_field.at("cost_estimate.memory_bytes").valid_range(), "<= 4 GiB (--max-job-memory-gib)");
    EXPECT_NE(r.status.error_message().find("--max-job-memory-gib"), std::string::npos);
  }

  // The paper's scene is predicted at minutes: over 0.001 h (3.6 s).
  {
    const Reply r = submit(*stub, paper(), false);
    ASSERT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << r.status.error_message();
    ASSERT_EQ(r.by_field.count("cost_estimate.total_wall_s"), 1u) << r.status.error_message();
    EXPECT_EQ(r.by_field.at("cost_estimate.total_wall_s").valid_range(), "<= 0.001 h (--max-job-hours)");
  }

  // 1000 field snapshots of the 1 mm crucible with bubbles: 1000 x 10500
  // cells x 3 fields x 8 bytes = 252 MB, over 0.05 GiB; a short run, so
  // only the output is over.
  {
    v1::Scene snapshots = paper();
    snapshots.mutable_effects()->set_dem("off");
    snapshots.clear_clusters();
    snapshots.mutable_outputs()->clear_snapshot_times_s();
    snapshots.mutable_outputs()->clear_field_snapshot_times_s();
    snapshots.set_end_time_s(4e-6);
    for (int i = 0; i < 1000; ++i) snapshots.mutable_outputs()->add_field_snapshot_times_s(i * 4e-9);
    const Reply r = submit(*stub, snapshots, false);
    ASSERT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << r.status.error_message();
    ASSERT_EQ(r.by_field.count("cost_estimate.output_bytes"), 1u) << r.status.error_message();
    EXPECT_EQ(r.by_field.count("cost_estimate.total_wall_s"), 0u) << r.status.error_message();
    EXPECT_EQ(r.by_field.at("cost_estimate.output_bytes").valid_range(), "<= 0.05 GiB (--max-job-output-gib)");
    EXPECT_NE(r.by_field.at("cost_estimate.output_bytes").description().find("outputs.field_snapshot_times_s"),
              std::string::npos);
  }
  EXPECT_EQ(listed_jobs(*stub), 0);
}

// A sweep is judged child by child: one child over a limit refuses the
// whole sweep, and neither the parent nor any child is stored.
TEST(Admission, ASweepWithOneChildOverALimitIsRefusedWhole) {
  ServerProcess server({"--max-job-memory-gib", "1"});
  auto stub = server.stub();
  v1::Scene crucible = paper();
  crucible.mutable_effects()->set_dem("off");
  crucible.clear_clusters();
  crucible.mutable_outputs()->clear_snapshot_times_s();
  crucible.mutable_outputs()->clear_field_snapshot_times_s();
  crucible.set_end_time_s(1e-6);
  v1::SubmitJobRequest request;
  *request.mutable_scene() = crucible;
  auto* p = request.mutable_sweep()->add_parameters();
  p->set_field("numerics.acoustic.grid_spacing_m");
  p->add_values(1e-3);    // 10300 cells: small
  p->add_values(5e-5);    // 4.2e6 cells with bubbles: ~0.9 GB
  p->add_values(2.5e-5);  // 1.7e7 cells: ~3.5 GB, over 1 GiB
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub->SubmitJob(ctx.get(), request, &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_NE(status.error_message().find("sweep child 3"), std::string::npos) << status.error_message();
  EXPECT_NE(status.error_message().find("--max-job-memory-gib"), std::string::npos) << status.error_message();
  EXPECT_EQ(listed_jobs(*stub), 0);
}

TEST(Admission, ProbeNamesWithSlashesOrDuplicatesAndHugeFieldsAreRefused) {
  ServerProcess server;
  auto stub = server.stub();
  v1::Scene base = paper();
  base.mutable_effects()->set_dem("off");
  base.clear_clusters();

  v1::Scene slash = base;
  auto* p = slash.mutable_outputs()->add_probes();
  p->set_name("a/b");
  p->set_r_m(0.03);
  p->set_z_m(-0.1);
  Reply r = submit(*stub, slash, false);
  ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r.by_field.count("outputs.probes[0].name"), 1u) << r.status.error_message();

  v1::Scene twice = base;
  for (int i = 0; i < 2; ++i) {
    auto* q = twice.mutable_outputs()->add_probes();
    q->set_name("inlet");
    q->set_r_m(0.03);
    q->set_z_m(-0.1);
  }
  r = submit(*stub, twice, false);
  ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r.by_field.count("outputs.probes[1].name"), 1u) << r.status.error_message();

  v1::Scene many = base;
  for (int i = 0; i < 1'000'000; ++i) many.mutable_outputs()->add_probes()->set_r_m(0.03);
  r = submit(*stub, many, true);
  ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_EQ(r.by_field.count("outputs.probes"), 1u) << r.status.error_message();
  EXPECT_EQ(r.by_field.at("outputs.probes").valid_range(), "<= 1000 probes");

  v1::Scene named = base;
  named.set_name(std::string(50'000'000, 'n'));
  r = submit(*stub, named, false);
  ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_EQ(r.by_field.count("name"), 1u);
  EXPECT_EQ(r.by_field.at("name").valid_range(), "<= 256 characters");
  EXPECT_EQ(listed_jobs(*stub), 0);
}

// A job_trace naming a series longer than the table cap is refused from
// its length (one sample read), and nothing is stored for it.
TEST(Admission, AJobTraceLongerThanTheTableCapIsRefusedAndNothingStored) {
  ServerProcess server;
  auto stub = server.stub();
  // One bubble sampled every 5e-10 s over 5.65e-5 s: 113001 samples.
  v1::Scene bubble = single_bubble_scene();
  bubble.mutable_outputs()->set_sample_interval_s(5e-10);
  v1::SubmitJobRequest request;
  *request.mutable_scene() = bubble;
  v1::SubmitJobResponse response;
  {
    auto ctx = context_with_deadline();
    ASSERT_TRUE(stub->SubmitJob(ctx.get(), request, &response).ok());
  }
  const v1::Job done = wait_for_state(*stub, response.job().id(), v1::SUCCEEDED);

  v1::Scene traced = io::parse_scene_json(io::find_example_scene("pulse")->json);
  traced.mutable_pulse()->mutable_job_trace()->set_job_id(done.id());
  traced.mutable_pulse()->mutable_job_trace()->set_series("bubble/wall_velocity");
  for (const bool validate_only : {true, false}) {
    const Reply r = submit(*stub, traced, validate_only);
    ASSERT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << r.status.error_message();
    ASSERT_EQ(r.by_field.count("pulse.job_trace.series"), 1u) << r.status.error_message();
    EXPECT_EQ(r.by_field.at("pulse.job_trace.series").valid_range(), "at most 100000 samples");
  }
  EXPECT_EQ(listed_jobs(*stub), 1);  // the bubble job alone
}

}  // namespace
}  // namespace sonodem::test_support
