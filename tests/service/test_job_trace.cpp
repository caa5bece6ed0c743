// Another job's trace as a scene's pulse (issue 5: "a prescribed trace (a
// constant, a table, or another job's probe trace) can replace the acoustic
// stage"): a coupled job's cluster_0001/pulse_velocity (dR/dt at every
// acoustic step) drives a DEM-only job, which then reproduces the coupled
// job's cluster exactly without any acoustics (its pulse_acceleration, the
// bubble model's dU/dt, comes along); bad references are refused naming the
// field.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

const char* kCoupled = R"({
  "end_time_s": 1e-5,
  "bubbles": { "equilibrium_radius_m": 1e-5, "number_density_per_m3": 1e9 },
  "effects": { "acoustic": "linear", "bubbles": "rayleigh_plesset", "dem": "on", "normal_contact": "jkr",
               "fluid_forces": ["drag", "pressure_gradient"] },
  "clusters": { "particle_count": 13, "grid": { "rows": 2, "columns": 1, "first_row_y_m": -0.03 } },
  "numerics": { "acoustic": { "grid_spacing_m": 0.002 } }
})";

// The same cluster, no sound: its pulse is the coupled job's trace.
std::string dem_only(const std::string& job_trace) {
  return std::string(R"({
  "end_time_s": 1e-5,
  "bubbles": { "equilibrium_radius_m": 1e-5 },
  "effects": { "bubbles": "off", "dem": "on", "normal_contact": "jkr",
               "fluid_forces": ["drag", "pressure_gradient"] },
  "clusters": { "particle_count": 13, "centres_m": [ { "x": 0, "y": -0.03, "z": 0 } ] },
  "pulse": { "job_trace": )") + job_trace + "}\n}";
}

struct Submitted {
  grpc::Status status;
  v1::SubmitJobResponse response;
};

Submitted submit(v1::SimulationService::Stub& stub, const std::string& json) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = io::parse_scene_json(json);
  Submitted out;
  auto ctx = context_with_deadline();
  out.status = stub.SubmitJob(ctx.get(), request, &out.response);
  return out;
}

std::vector<double> series(v1::SimulationService::Stub& stub, const std::string& job, const std::string& name) {
  v1::ReadSeriesRequest read;
  read.set_job_id(job);
  read.set_name(name);
  v1::Series out;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub.ReadSeries(ctx.get(), read, &out);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return {out.value().begin(), out.value().end()};
}

TEST(JobTrace, AnotherJobsTraceDrivesTheDemAloneAndReproducesTheCoupledCluster) {
  ServerProcess server;
  auto stub = server.stub();
  const Submitted coupled = submit(*stub, kCoupled);
  ASSERT_TRUE(coupled.status.ok()) << coupled.status.error_message();
  const std::string first = coupled.response.job().id();
  const v1::Job coupled_done =
      wait_for_job(*stub, first, [](const v1::Job& j) { return j.state() >= v1::SUCCEEDED; });
  ASSERT_EQ(coupled_done.state(), v1::SUCCEEDED);

  const Submitted replay =
      submit(*stub, dem_only(R"({ "job_id": ")" + first + R"(", "series": "cluster_0001/pulse_velocity" })"));
  ASSERT_TRUE(replay.status.ok()) << replay.status.error_message();
  // The stored scene holds the table itself, and where it came from.
  const auto& table = replay.response.validated_scene().pulse().table();
  EXPECT_EQ(table.source(), first + ":cluster_0001/pulse_velocity");
  // Every acoustic step of the coupled job, both ends included.
  EXPECT_EQ(table.time_s_size(), coupled_done.summary().at("acoustic.steps") + 1);
  // With the bubble integrator's step-mean acceleration beside it (the
  // pressure-gradient force reads it: without it D_agg below would differ).
  const auto acceleration = series(*stub, first, "cluster_0001/pulse_acceleration");
  ASSERT_EQ(table.acceleration_m_s2_size(), table.time_s_size());
  EXPECT_EQ(std::vector<double>(table.acceleration_m_s2().begin(), table.acceleration_m_s2().end()), acceleration);
  const std::string second = replay.response.job().id();
  const v1::Job done = wait_for_job(*stub, second, [](const v1::Job& j) { return j.state() >= v1::SUCCEEDED; });
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  EXPECT_EQ(std::count(done.effects().begin(), done.effects().end(), "acoustic=off"), 0);
  for (const auto& e : done.effects()) EXPECT_EQ(e.find("bubble_field"), std::string::npos) << e;
  // The same pulse, the same cluster: the same D_agg, bit for bit.
  const auto coupled_d_agg = series(*stub, first, "cluster_0001/d_agg");
  const auto replay_d_agg = series(*stub, second, "cluster_0001/d_agg");
  ASSERT_GT(coupled_d_agg.size(), 10u);
  EXPECT_EQ(coupled_d_agg, replay_d_agg);
}

TEST(JobTrace, BadReferencesAreRefusedNamingTheField) {
  ServerProcess server;
  auto stub = server.stub();
  auto refused_field = [&](const std::string& job_trace) {
    const Submitted s = submit(*stub, dem_only(job_trace));
    EXPECT_EQ(s.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << job_trace;
    return s.status.error_message();
  };
  EXPECT_NE(refused_field(R"({ "job_id": "job-000042" })").find("pulse.job_trace.job_id"), std::string::npos);
  EXPECT_NE(refused_field(R"({ "result_file": "/etc/passwd" })").find("pulse.job_trace.result_file"),
            std::string::npos);
  EXPECT_NE(refused_field(R"({ })").find("pulse.job_trace"), std::string::npos);
  // A job that is not finished, and a series that is not a velocity.
  const Submitted coupled = submit(*stub, kCoupled);
  ASSERT_TRUE(coupled.status.ok());
  const std::string id = coupled.response.job().id();
  wait_for_job(*stub, id, [](const v1::Job& j) { return j.state() >= v1::SUCCEEDED; });
  EXPECT_NE(refused_field(R"({ "job_id": ")" + id + R"(", "series": "cluster_0001/pressure" })").find("m/s"),
            std::string::npos);
  EXPECT_NE(refused_field(R"({ "job_id": ")" + id + R"(", "series": "cluster_0009/pulse_velocity" })")
                .find("pulse.job_trace.series"),
            std::string::npos);
}

}  // namespace
}  // namespace sonodem::test_support
