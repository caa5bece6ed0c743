// Sweeps through a real sonodem-server on loopback: a parent job whose
// children run on the worker pool, the table comparing them, bad sweeps,
// cancelling, a crash in the middle, and the CLI's submit/list/status.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "io/example_scenes.hpp"
#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

const std::string kCli = SONODEM_CLI_BIN;
const char* kGamma = "particles.surface_energy_j_m2";

// The paper's cluster under a 20 m/s pulse for 2 us: gamma 0.2 breaks and
// gamma 2.0 holds (as tests/physics DemDynamics checks on the solver), in
// a fraction of a second per child.
v1::Scene pulse_scene() {
  v1::Scene scene = io::parse_scene_json(io::find_example_scene("pulse")->json);
  scene.set_end_time_s(2e-6);
  scene.mutable_pulse()->set_constant_velocity_m_s(20);
  scene.mutable_outputs()->clear_snapshot_times_s();
  return scene;
}

v1::Sweep sweep_of(const std::string& field, std::vector<double> values) {
  v1::Sweep sweep;
  auto* p = sweep.add_parameters();
  p->set_field(field);
  for (double v : values) p->add_values(v);
  return sweep;
}

grpc::Status submit(v1::SimulationService::Stub& stub, const v1::Scene& scene, const v1::Sweep& sweep,
                    v1::SubmitJobResponse* response, const std::string& request_id = "",
                    bool validate_only = false) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  *request.mutable_sweep() = sweep;
  request.set_request_id(request_id);
  request.set_validate_only(validate_only);
  auto ctx = context_with_deadline();
  return stub.SubmitJob(ctx.get(), request, response);
}

std::vector<v1::Job> list_all(v1::SimulationService::Stub& stub) {
  v1::ListJobsRequest request;
  request.set_page_size(1000);
  v1::ListJobsResponse response;
  auto ctx = context_with_deadline();
  EXPECT_TRUE(stub.ListJobs(ctx.get(), request, &response).ok());
  return {response.jobs().begin(), response.jobs().end()};
}

v1::Job wait_until_ended(v1::SimulationService::Stub& stub, const std::string& id,
                         std::chrono::milliseconds timeout = 120s) {
  return wait_for_job(stub, id, [](const v1::Job& j) { return is_terminal(j.state()); }, timeout);
}

std::map<std::string, v1::FieldViolation> violations_of(const grpc::Status& status) {
  v1::ErrorDetails details;
  EXPECT_TRUE(details.ParseFromString(status.error_details()));
  std::map<std::string, v1::FieldViolation> by_field;
  for (const auto& v : details.field_violations()) by_field[v.field()] = v;
  return by_field;
}

TEST(Sweeps, GammaSweepRunsTwoChildrenAndTheParentComparesThem) {
  ServerProcess server({"--workers", "2"});
  auto stub = server.stub();
  v1::SubmitJobResponse response;
  ASSERT_TRUE(submit(*stub, pulse_scene(), sweep_of(kGamma, {0.2, 2.0}), &response).ok());
  const v1::Job& submitted = response.job();
  const std::string parent = submitted.id();
  ASSERT_EQ(submitted.child_job_ids_size(), 2);
  EXPECT_EQ(submitted.parent_job_id(), "");
  EXPECT_EQ(submitted.sweep().parameters(0).field(), kGamma);
  EXPECT_TRUE(submitted.result_file().empty());
  // The validated scene carries the sweep, so it reproduces the whole study.
  EXPECT_EQ(response.validated_scene().sweep().parameters_size(), 1);
  EXPECT_EQ(submitted.scene().sweep().parameters(0).values_size(), 2);
  const std::string child_a = submitted.child_job_ids(0), child_b = submitted.child_job_ids(1);

  // The children are jobs in the list like any other, with their parent.
  const auto listed = list_all(*stub);
  ASSERT_EQ(listed.size(), 3u);
  std::map<std::string, v1::Job> by_id;
  for (const auto& j : listed) by_id[j.id()] = j;
  ASSERT_TRUE(by_id.count(child_a) && by_id.count(child_b) && by_id.count(parent));
  EXPECT_EQ(by_id[child_a].parent_job_id(), parent);
  EXPECT_EQ(by_id[child_b].parent_job_id(), parent);
  ASSERT_EQ(by_id[child_a].sweep_point_size(), 1);
  EXPECT_EQ(by_id[child_a].sweep_point(0).field(), kGamma);
  EXPECT_EQ(by_id[child_a].sweep_point(0).value(), 0.2);
  EXPECT_EQ(by_id[child_b].sweep_point(0).value(), 2.0);
  EXPECT_EQ(by_id[parent].child_job_ids_size(), 2);
  EXPECT_FALSE(by_id[parent].has_sweep_summary()) << "ListJobs leaves the table out; GetJob has it";

  const v1::Job done = wait_until_ended(*stub, parent);
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  EXPECT_EQ(done.progress().fraction(), 1.0);
  EXPECT_GT(done.end_time().seconds() + done.end_time().nanos(), 0);
  // Each child ran on its own, with its own gamma in its scene.
  for (const auto& [id, gamma] : {std::pair{child_a, 0.2}, std::pair{child_b, 2.0}}) {
    const v1::Job child = get_job(*stub, id);
    EXPECT_EQ(child.state(), v1::SUCCEEDED);
    EXPECT_EQ(child.attempts(), 1);
    EXPECT_EQ(child.scene().particles().surface_energy_j_m2(), gamma);
    EXPECT_FALSE(child.scene().has_sweep());
    EXPECT_TRUE(std::filesystem::exists(server.data_dir() / child.result_file()));
  }

  const v1::SweepSummary& table = done.sweep_summary();
  ASSERT_EQ(table.fields_size(), 1);
  EXPECT_EQ(table.fields(0), kGamma);
  ASSERT_EQ(table.rows_size(), 2);
  const v1::SweepRow& weak = table.rows(0);
  const v1::SweepRow& strong = table.rows(1);
  EXPECT_EQ(weak.job_id(), child_a);
  EXPECT_EQ(strong.job_id(), child_b);
  ASSERT_EQ(weak.values_size(), 1);
  EXPECT_EQ(weak.values(0), 0.2);
  EXPECT_EQ(strong.values(0), 2.0);
  EXPECT_EQ(weak.state(), v1::SUCCEEDED);
  EXPECT_EQ(strong.state(), v1::SUCCEEDED);
  std::vector<std::string> keys(table.keys().begin(), table.keys().end());
  for (const char* key : {"dem.d_agg_final_mean", "dem.clusters_broken", "dem.max_overlap_ratio"}) {
    EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
    EXPECT_TRUE(weak.summary().count(key)) << key;
    EXPECT_TRUE(strong.summary().count(key)) << key;
  }
  // Only comparable numbers: no step counts or time steps.
  EXPECT_EQ(std::find(keys.begin(), keys.end(), "dem.steps"), keys.end());
  // The physics: the weak bonds break under this pulse, the strong ones
  // hold, so the weak cluster disperses further; stronger adhesion pulls
  // the contacts deeper (the JKR overlap grows with gamma).
  EXPECT_EQ(weak.summary().at("dem.clusters_broken"), 1);
  EXPECT_EQ(strong.summary().at("dem.clusters_broken"), 0);
  EXPECT_GT(weak.summary().at("dem.d_agg_final_mean"), strong.summary().at("dem.d_agg_final_mean"));
  EXPECT_GT(strong.summary().at("dem.max_overlap_ratio"), weak.summary().at("dem.max_overlap_ratio"));
  ASSERT_TRUE(weak.summary().count("dem.breakup_time_first_s"));
  EXPECT_GT(weak.summary().at("dem.breakup_time_first_s"), 0);
  EXPECT_LT(weak.summary().at("dem.breakup_time_first_s"), 2e-6);
  EXPECT_FALSE(strong.summary().count("dem.breakup_time_first_s")) << "it never broke";

  // A parent has no result file of its own; the error names its children.
  v1::ListResultsRequest results;
  results.set_job_id(parent);
  v1::ListResultsResponse listing;
  auto ctx = context_with_deadline();
  const auto status = stub->ListResults(ctx.get(), results, &listing);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(status.error_message().find(child_a), std::string::npos) << status.error_message();
  // An ended sweep cannot be cancelled, like any ended job.
  EXPECT_EQ(cancel_job(*stub, parent).error_code(), grpc::StatusCode::FAILED_PRECONDITION);

  // The CLI: list shows the parent as a sweep with its children under it,
  // status prints the table, and -o json has it too.
  const std::string cli = "SONODEM_SERVER=" + server.address() + " " + kCli;
  std::string out;
  ASSERT_EQ(run_command(cli + " list", &out), 0);
  const auto parent_line = out.find(parent);
  ASSERT_NE(parent_line, std::string::npos) << out;
  EXPECT_NE(out.find("sweep(2)"), std::string::npos) << out;
  EXPECT_NE(out.find("  " + child_a), std::string::npos) << out;  // indented under it
  EXPECT_GT(out.find("  " + child_a), parent_line) << out;
  EXPECT_NE(out.find(std::string(kGamma) + "=0.2"), std::string::npos) << out;
  ASSERT_EQ(run_command(cli + " status " + parent, &out), 0);
  EXPECT_NE(out.find("dem.d_agg_final_mean"), std::string::npos) << out;
  EXPECT_NE(out.find(child_a), std::string::npos) << out;
  EXPECT_NE(out.find(child_b), std::string::npos) << out;
  ASSERT_EQ(run_command(cli + " status " + parent + " -o json", &out), 0);
  EXPECT_NE(out.find("\"sweep_summary\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"job_id\": \"" + child_b + "\""), std::string::npos) << out;
  ASSERT_EQ(run_command(cli + " status " + child_a, &out), 0);
  EXPECT_NE(out.find("child of " + parent), std::string::npos) << out;
}

TEST(Sweeps, BadSweepsAreInvalidArgumentNamingTheFieldAndQueueNothing) {
  ServerProcess server;
  auto stub = server.stub();
  v1::SubmitJobResponse response;

  // An unknown field: named, with the fields that exist there.
  auto status = submit(*stub, pulse_scene(), sweep_of("particles.surface_enrgy_j_m2", {0.2, 2.0}), &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto v = violations_of(status);
  ASSERT_TRUE(v.count("request.sweep.parameters[0].field")) << status.error_message();
  EXPECT_EQ(v["request.sweep.parameters[0].field"].value(), "particles.surface_enrgy_j_m2");
  EXPECT_NE(v["request.sweep.parameters[0].field"].valid_range().find("surface_energy_j_m2"), std::string::npos);
  EXPECT_NE(status.error_message().find("particles.surface_enrgy_j_m2"), std::string::npos);

  // A field that is not a number.
  status = submit(*stub, pulse_scene(), sweep_of("effects.normal_contact", {1, 2}), &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v = violations_of(status);
  ASSERT_TRUE(v.count("request.sweep.parameters[0].field"));
  EXPECT_EQ(v["request.sweep.parameters[0].field"].value(), "effects.normal_contact");
  EXPECT_NE(v["request.sweep.parameters[0].field"].description().find("text"), std::string::npos);

  // No values.
  status = submit(*stub, pulse_scene(), sweep_of(kGamma, {}), &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(violations_of(status).count("request.sweep.parameters[0].values"));

  // Too many children: 5 x 13 = 65.
  v1::Sweep big = sweep_of(kGamma, {0.1, 0.2, 0.3, 0.4, 0.5});
  auto* radius = big.add_parameters();
  radius->set_field("particles.radius_m");
  for (int k = 0; k < 13; ++k) radius->add_values(4e-6 + 1e-7 * k);
  status = submit(*stub, pulse_scene(), big, &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v = violations_of(status);
  ASSERT_TRUE(v.count("sweep"));
  EXPECT_EQ(v["sweep"].value(), "65 children (5 x 13)");
  EXPECT_EQ(v["sweep"].valid_range(), "at most 64 children");

  // A child scene out of range: the scene field, the value and the range,
  // as for any scene, and which child it was.
  status = submit(*stub, pulse_scene(), sweep_of(kGamma, {0.2, -1.0}), &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v = violations_of(status);
  ASSERT_TRUE(v.count(kGamma)) << status.error_message();
  EXPECT_EQ(v[kGamma].value(), "-1");
  EXPECT_EQ(v[kGamma].valid_range(), "[0, 100]");
  EXPECT_NE(v[kGamma].description().find("sweep child 2 of 2"), std::string::npos) << v[kGamma].description();

  // The same field in the scene's own sweep and in the request.
  v1::Scene with_sweep = pulse_scene();
  *with_sweep.mutable_sweep() = sweep_of(kGamma, {0.2});
  status = submit(*stub, with_sweep, sweep_of("particles.surfaceEnergyJM2", {2.0}), &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v = violations_of(status);
  ASSERT_TRUE(v.count("request.sweep.parameters[0].field"));
  EXPECT_NE(v["request.sweep.parameters[0].field"].description().find("swept twice"), std::string::npos);

  EXPECT_TRUE(list_all(*stub).empty()) << "nothing may be queued for a refused sweep";
}

TEST(Sweeps, ValidateOnlyAndTheSameRequestIdReturnTheSameSweep) {
  ServerProcess server;
  auto stub = server.stub();
  // The sweep in the scene (lowerCamelCase, as a scene file may write it)
  // and one more parameter in the request: 2 x 2 children.
  v1::Scene scene = pulse_scene();
  *scene.mutable_sweep() = sweep_of("particles.surfaceEnergyJM2", {0.2, 2.0});
  const v1::Sweep extra = sweep_of("pulse.constant_velocity_m_s", {10, 20});
  v1::SubmitJobResponse checked;
  ASSERT_TRUE(submit(*stub, scene, extra, &checked, "", /*validate_only=*/true).ok());
  EXPECT_FALSE(checked.has_job());
  ASSERT_EQ(checked.validated_scene().sweep().parameters_size(), 2);
  EXPECT_EQ(checked.validated_scene().sweep().parameters(0).field(), kGamma);  // canonical
  EXPECT_EQ(checked.validated_scene().sweep().parameters(1).field(), "pulse.constant_velocity_m_s");
  EXPECT_TRUE(list_all(*stub).empty());

  v1::SubmitJobResponse first, again;
  ASSERT_TRUE(submit(*stub, scene, extra, &first, "study-1").ok());
  ASSERT_EQ(first.job().child_job_ids_size(), 4);
  ASSERT_TRUE(submit(*stub, scene, extra, &again, "study-1").ok());
  EXPECT_TRUE(again.deduplicated());
  EXPECT_EQ(again.job().id(), first.job().id());
  v1::SubmitJobResponse other;
  EXPECT_EQ(submit(*stub, scene, sweep_of("pulse.constant_velocity_m_s", {10, 30}), &other, "study-1").error_code(),
            grpc::StatusCode::ALREADY_EXISTS);
  // First parameter slowest: (0.2, 10), (0.2, 20), (2.0, 10), (2.0, 20).
  const v1::Job done = wait_until_ended(*stub, first.job().id());
  ASSERT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  ASSERT_EQ(done.sweep_summary().rows_size(), 4);
  const double expected[4][2] = {{0.2, 10}, {0.2, 20}, {2.0, 10}, {2.0, 20}};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(done.sweep_summary().rows(k).values(0), expected[k][0]);
    EXPECT_EQ(done.sweep_summary().rows(k).values(1), expected[k][1]);
    const v1::Job child = get_job(*stub, done.sweep_summary().rows(k).job_id());
    EXPECT_EQ(child.scene().pulse().constant_velocity_m_s(), expected[k][1]);
  }
  EXPECT_EQ(list_all(*stub).size(), 5u);
}

TEST(Sweeps, CancellingTheParentCancelsEveryChild) {
  ServerProcess server({"--workers", "1"});
  auto stub = server.stub();
  v1::SubmitJobResponse response;
  ASSERT_TRUE(submit(*stub, long_running_scene(), sweep_of("drive.harmonic.amplitude_pa", {1e5, 1.2e5, 1.4e5}),
                     &response)
                  .ok());
  const std::string parent = response.job().id();
  ASSERT_EQ(response.job().child_job_ids_size(), 3);
  const std::string running = response.job().child_job_ids(0);
  wait_for_job(*stub, running, [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().fraction() > 0; });
  EXPECT_EQ(get_job(*stub, parent).state(), v1::RUNNING);

  const auto asked = std::chrono::steady_clock::now();
  v1::Job job;
  ASSERT_TRUE(cancel_job(*stub, parent, &job).ok());
  EXPECT_TRUE(job.state() == v1::CANCELLING || job.state() == v1::CANCELLED) << v1::JobState_Name(job.state());
  job = wait_for_state(*stub, parent, v1::CANCELLED, 10s);
  EXPECT_EQ(job.state(), v1::CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 5s);
  EXPECT_EQ(job.error().code(), 1);
  for (const auto& id : job.child_job_ids()) {
    const v1::Job child = get_job(*stub, id);
    EXPECT_EQ(child.state(), v1::CANCELLED) << id;
    EXPECT_EQ(child.attempts(), id == running ? 1 : 0) << id;  // the queued ones never started
  }
  ASSERT_EQ(job.sweep_summary().rows_size(), 3);
  for (const auto& row : job.sweep_summary().rows()) EXPECT_EQ(row.state(), v1::CANCELLED);
  ASSERT_TRUE(cancel_job(*stub, parent, &job).ok());  // idempotent
  EXPECT_EQ(job.state(), v1::CANCELLED);
  // The worker is free again.
  v1::SubmitJobResponse next;
  ASSERT_TRUE(submit(*stub, single_bubble_scene(1e-5), {}, &next).ok());
  EXPECT_EQ(wait_until_ended(*stub, next.job().id()).state(), v1::SUCCEEDED);
}

TEST(Sweeps, KillNineMidSweepThenRestartKeepsParentAndChildrenConsistent) {
  auto server = std::make_unique<ServerProcess>(std::vector<std::string>{"--workers", "1"});
  server->keep_data_dir();
  const auto data_dir = server->data_dir();
  auto stub = server->stub();
  v1::SubmitJobResponse response;
  ASSERT_TRUE(submit(*stub, long_running_scene(), sweep_of("drive.harmonic.amplitude_pa", {1e5, 1.2e5}), &response).ok());
  const std::string parent = response.job().id();
  const std::string first = response.job().child_job_ids(0), second = response.job().child_job_ids(1);
  wait_for_job(*stub, first, [](const v1::Job& j) { return j.progress().sim_time_s() > 0; });
  EXPECT_EQ(server->stop(SIGKILL), 128 + SIGKILL);

  server = std::make_unique<ServerProcess>(data_dir, std::vector<std::string>{"--workers", "1"});
  stub = server->stub();
  // The interrupted child is re-queued and started again; the other still
  // waits; the parent is RUNNING with both, as before the crash.
  const auto rerun = wait_for_job(*stub, first, [](const v1::Job& j) {
    return j.state() == v1::RUNNING && j.attempts() == 2;
  });
  EXPECT_EQ(rerun.state(), v1::RUNNING);
  EXPECT_EQ(rerun.parent_job_id(), parent);
  EXPECT_EQ(get_job(*stub, second).state(), v1::QUEUED);
  const v1::Job p = get_job(*stub, parent);
  EXPECT_EQ(p.state(), v1::RUNNING);
  EXPECT_EQ(p.child_job_ids_size(), 2);
  EXPECT_EQ(p.attempts(), 0);
  // And the sweep still cancels as a whole.
  ASSERT_TRUE(cancel_job(*stub, parent).ok());
  EXPECT_EQ(wait_for_state(*stub, parent, v1::CANCELLED, 10s).state(), v1::CANCELLED);
  EXPECT_EQ(get_job(*stub, second).state(), v1::CANCELLED);
  server.reset();
  std::filesystem::remove_all(data_dir);
}

TEST(Sweeps, CliSubmitSweepWaitsForTheParentAndEmbeddedRunRefuses) {
  ServerProcess server;
  const test_support::TempDir dir("sonodem-sweep-cli");
  const std::string scene_file = (dir.path / "pulse.json").string();
  std::ofstream(scene_file) << io::scene_to_json(pulse_scene());
  const std::string cli = "SONODEM_SERVER=" + server.address() + " " + kCli;
  std::string out;
  ASSERT_EQ(run_command(cli + " submit " + scene_file + " --sweep " + kGamma + "=0.2,2.0 --wait 2>/dev/null", &out), 0)
      << out;
  EXPECT_NE(out.find("SUCCEEDED"), std::string::npos) << out;
  EXPECT_NE(out.find("dem.clusters_broken"), std::string::npos) << out;  // the table
  EXPECT_NE(out.find("job-000002"), std::string::npos) << out;
  EXPECT_NE(out.find("job-000003"), std::string::npos) << out;
  // A bad field: the scene is refused (exit 4) with the field named.
  ASSERT_EQ(run_command(cli + " submit " + scene_file + " --sweep particles.surface_enrgy_j_m2=0.2 2>&1", &out), 4);
  EXPECT_NE(out.find("particles.surface_enrgy_j_m2"), std::string::npos) << out;
  // Not a number: a bad command line (exit 2).
  EXPECT_EQ(run_command(cli + " submit " + scene_file + " --sweep " + kGamma + "=abc 2>/dev/null"), 2);
  // The embedded run does not run sweeps and says where they run.
  ASSERT_EQ(run_command(kCli + " run " + scene_file + " --out " + (dir.path / "r.h5").string() + " --sweep " + kGamma +
                            "=0.2,2.0 2>&1",
                        &out),
            2);
  EXPECT_NE(out.find("sonodem submit"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir.path / "r.h5"));
}

}  // namespace
}  // namespace sonodem::test_support
