// SubmitJob returns the job's estimated cost before it runs (issue 6):
// validate_only gives the paper scene's work counts exactly where they
// follow from the scene, and a predicted time; a sweep's estimate is the
// sum over its children; a scene without particles costs no DEM.
#include <gtest/gtest.h>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

v1::SubmitJobResponse validate(v1::SimulationService::Stub& stub, const v1::Scene& scene,
                               const v1::Sweep& sweep = {}) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  *request.mutable_sweep() = sweep;
  request.set_validate_only(true);
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub.SubmitJob(ctx.get(), request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response;
}

TEST(CostEstimate, ValidateOnlyEstimatesThePaperSceneBeforeItRuns) {
  ServerProcess server;
  auto stub = server.stub();
  const v1::Scene paper = io::parse_scene_json(io::find_example_scene("paper")->json);
  const v1::SubmitJobResponse response = validate(*stub, paper);
  EXPECT_FALSE(response.has_job());
  ASSERT_TRUE(response.has_cost_estimate());
  const v1::CostEstimate& e = response.cost_estimate();
  // Exact: 54 clusters of 55 particles; the crucible at 1 mm is 60 x 175
  // cells less the sonotrode's body (10 x 20); 0.25 ms at the acoustic step.
  EXPECT_EQ(e.dem_clusters(), 54);
  EXPECT_EQ(e.dem_particles(), 54 * 55);
  EXPECT_EQ(e.acoustic_cells(), 60 * 175 - 10 * 20);
  EXPECT_EQ(e.bubble_cells(), e.acoustic_cells());
  EXPECT_NEAR(static_cast<double>(e.acoustic_steps()), 2.5e-4 / e.acoustic_time_step_s(), 1.0);
  // The DEM from the clusters' release at 0.12 ms.
  EXPECT_NEAR(static_cast<double>(e.dem_steps()), (2.5e-4 - 1.2e-4) / e.dem_time_step_s(), 1.0);
  EXPECT_GT(e.dem_contacts(), 54 * 100);  // densely packed: over 100 contacts a cluster at t = 0
  EXPECT_GT(e.memory_bytes(), 0);
  EXPECT_GT(e.dem_wall_s(), 0);
  EXPECT_GT(e.total_wall_s(), e.dem_wall_s() * 0.999);
  // The expected error of its numerics, from the accuracy study's tables:
  // the DEM step of the example (0.1 of the Rayleigh time) costs about
  // 1.25e-4 of a Hertz contact time (second order: 0.0125 f^2).
  bool dem_step = false;
  for (const auto& x : e.expected_errors()) {
    if (x.knob() != "numerics.dem.time_step_fraction" || x.measure().find("Hertz") == std::string::npos) continue;
    dem_step = true;
    EXPECT_EQ(x.setting(), "0.1");
    EXPECT_NEAR(x.error(), 1.25e-4, 1e-5);
  }
  EXPECT_TRUE(dem_step);
  // Nothing was queued.
  v1::ListJobsResponse jobs;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListJobs(ctx.get(), v1::ListJobsRequest(), &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 0);
}

TEST(CostEstimate, ASweepCostsItsChildrenAndABubbleAloneCostsNoDem) {
  ServerProcess server;
  auto stub = server.stub();
  const v1::Scene paper = io::parse_scene_json(io::find_example_scene("paper")->json);
  const v1::CostEstimate one = validate(*stub, paper).cost_estimate();
  v1::Sweep sweep;
  auto* p = sweep.add_parameters();
  p->set_field("particles.surface_energy_j_m2");
  p->add_values(0.2);
  p->add_values(2.0);
  const v1::CostEstimate both = validate(*stub, paper, sweep).cost_estimate();
  EXPECT_EQ(both.dem_clusters(), 2 * one.dem_clusters());
  EXPECT_NEAR(both.total_wall_s(), 2 * one.total_wall_s(), 1e-9 * one.total_wall_s());

  const v1::Scene bubble = io::parse_scene_json(io::find_example_scene("single-bubble")->json);
  const v1::CostEstimate alone = validate(*stub, bubble).cost_estimate();
  EXPECT_EQ(alone.dem_particles(), 0);
  EXPECT_EQ(alone.acoustic_cells(), 0);
  EXPECT_EQ(alone.dem_wall_s(), 0);
  EXPECT_GT(alone.single_bubble_steps(), 0);
}

}  // namespace
}  // namespace sonodem::test_support
