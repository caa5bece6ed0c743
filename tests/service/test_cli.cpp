// The `sonodem` command as a user runs it: embedded and against a real
// server, checking output and the documented exit codes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <fstream>
#include <thread>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "io/hdf5_result_reader.hpp"
#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

const std::string kCli = SONODEM_CLI_BIN;

using test_support::is_png;

// Each test's own temporary directory.
struct TempDir : test_support::TempDir {
  TempDir() : test_support::TempDir("sonodem-cli") {}
};

TEST(Cli, EmbeddedRunWritesResultsAndPlots) {
  TempDir dir;
  ASSERT_EQ(run_command(kCli + " scene example single-bubble > " + dir / "scene.json"), 0);
  std::string out;
  EXPECT_EQ(run_command(kCli + " validate " + dir / "scene.json" + " 2>/dev/null", &out), 0);
  EXPECT_NE(out.find("\"max_step_s\""), std::string::npos);  // defaults made explicit
  ASSERT_EQ(run_command(kCli + " run " + dir / "scene.json" + " --out " + dir / "r.h5" + " 2>/dev/null", &out), 0);
  EXPECT_NE(out.find("bubble.radius_max_m"), std::string::npos);
  io::Hdf5ResultReader reader(dir / "r.h5");
  EXPECT_EQ(reader.run_info().at("status"), "succeeded");
  EXPECT_GT(reader.read_series("bubble/radius").value.size(), 1000u);
  ASSERT_EQ(run_command(kCli + " plot " + dir / "r.h5" + " -o " + dir / "r.png" + " 2>/dev/null"), 0);
  EXPECT_TRUE(is_png(dir / "r.png"));
}

TEST(Cli, ClusterGridRunsEmbeddedAndPlotsDaggOverlay) {
  TempDir dir;
  ASSERT_EQ(run_command(kCli + " scene example cluster-grid > " + dir / "grid.json"), 0);
  // Shortened, so the test stays quick; the scene is otherwise the example.
  ASSERT_EQ(run_command("sed -i 's/\"end_time_s\": 3e-06/\"end_time_s\": 2e-07/; s/\"snapshot_times_s\": \\[0, 3e-06\\]/\"snapshot_times_s\": [0, 2e-07]/' " +
                        dir / "grid.json"),
            0);
  std::string out;
  ASSERT_EQ(run_command(kCli + " -o json run " + dir / "grid.json" + " --out " + dir / "g.h5" + " 2>/dev/null", &out), 0) << out;
  EXPECT_NE(out.find("\"dem.systems\": 54"), std::string::npos) << out;  // 54 independent clusters
  io::Hdf5ResultReader reader(dir / "g.h5");
  EXPECT_EQ(reader.read_series("cluster_0054/d_agg").value.size(), reader.read_series("cluster_0001/d_agg").value.size());
  ASSERT_EQ(run_command(kCli + " -o json plot " + dir / "g.h5" + " -o " + dir / "g.png" + " --series d_agg", &out), 0);
  EXPECT_TRUE(is_png(dir / "g.png"));
  EXPECT_NE(out.find("\"series\": 54"), std::string::npos) << out;  // one line per cluster
  // Without a selection, also the picture of the whole cluster matrix.
  ASSERT_EQ(run_command(kCli + " -o json plot " + dir / "g.h5" + " -o " + dir / "all.png", &out), 0);
  EXPECT_NE(out.find("all_clusters.png"), std::string::npos) << out;
  EXPECT_TRUE(is_png(dir / "all_clusters.png"));
}

TEST(Cli, CtrlCOnWatchLeavesTheJobRunning) {
  ServerProcess server;
  auto stub = server.stub();
  v1::SubmitJobRequest request;
  *request.mutable_scene() = long_running_scene();
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->SubmitJob(ctx.get(), request, &response).ok());
  const std::string id = response.job().id();
  wait_for_state(*stub, id, v1::RUNNING);
  const std::string address = server.address();
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("SONODEM_SERVER", address.c_str(), 1);
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    dup2(devnull, STDERR_FILENO);
    execl(kCli.c_str(), "sonodem", "watch", id.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the watch is streaming
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);  // interrupted
  EXPECT_EQ(get_job(*stub, id).state(), v1::RUNNING);  // the job goes on
  v1::CancelJobRequest cancel;
  cancel.set_job_id(id);
  v1::Job job;
  ctx = context_with_deadline();
  EXPECT_TRUE(stub->CancelJob(ctx.get(), cancel, &job).ok());
}

TEST(Cli, ExitCodesForBadInput) {
  TempDir dir;
  std::ofstream(dir / "bad.json") << R"({"end_time_s": 1e-4, "melt": {"density_kg_m3": 0}, "drive": {"harmonic": {}}})";
  std::ofstream(dir / "typo.json") << R"({"end_time_s": 1e-4, "melt": {"densty": 2375}})";
  std::string err;
  EXPECT_EQ(run_command(kCli + " validate " + dir / "bad.json" + " 2>&1", &err), 4);
  EXPECT_NE(err.find("melt.density_kg_m3 = 0"), std::string::npos) << err;
  EXPECT_NE(err.find("[1, 30000]"), std::string::npos) << err;
  EXPECT_EQ(run_command(kCli + " validate " + dir / "typo.json" + " 2>&1", &err), 4);
  EXPECT_NE(err.find("densty"), std::string::npos) << err;
  EXPECT_EQ(run_command(kCli + " scene example no-such-scene 2>/dev/null"), 5);
  EXPECT_EQ(run_command(kCli + " frobnicate 2>/dev/null"), 2);
  // Nothing listens on port 1.
  EXPECT_EQ(run_command(kCli + " --server 127.0.0.1:1 list 2>/dev/null"), 3);
}

TEST(Cli, SceneListOffersPaperPlusAndItValidatesWithAddedMass) {
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_command(kCli + " scene list", &out), 0);
  EXPECT_NE(out.find("paper-plus "), std::string::npos) << out;
  ASSERT_EQ(run_command(kCli + " scene example paper-plus > " + dir / "plus.json"), 0);
  ASSERT_EQ(run_command(kCli + " validate " + dir / "plus.json" + " 2>/dev/null", &out), 0) << out;
  EXPECT_NE(out.find("\"added_mass\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"keller_miksis\""), std::string::npos) << out;
}

// `bench dem -o json`: one record per workload and thread count, whose
// counts are the workload's own (checked against what the scenes are, not
// against a stored output), so a bench that miscounts its work fails here.
TEST(Cli, BenchDemJsonCountsEachWorkloadsWork) {
  std::string out;
  ASSERT_EQ(run_command(kCli + " -o json bench dem --workload dense --workload broken --threads 1 --threads 2 "
                               "--repeats 1 --dense-steps 40 2>&1",
                        &out),
            0)
      << out;
  google::protobuf::ListValue records;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out, &records).ok()) << out;
  // dense at 1 and 2 threads; broken is one system, so only 1 thread.
  ASSERT_EQ(records.values_size(), 3) << out;
  auto field = [&](int k, const char* name) { return records.values(k).struct_value().fields().at(name); };
  for (int k : {0, 1}) {
    EXPECT_EQ(field(k, "workload").string_value(), "dense");
    EXPECT_EQ(field(k, "threads").number_value(), k + 1);
    EXPECT_EQ(field(k, "systems").number_value(), 54);
    EXPECT_EQ(field(k, "particles").number_value(), 54 * 55);
    // At rest every bond of the 55-particle FCC cluster holds: 216 each.
    EXPECT_EQ(field(k, "contacts").number_value(), 54 * 216);
    EXPECT_EQ(field(k, "steps").number_value(), 40);
    const double wall = field(k, "wall_s").number_value();
    ASSERT_GT(wall, 0);
    EXPECT_NEAR(field(k, "particle_steps_per_s").number_value() * wall, 54 * 55 * 40, 1e-6 * 54 * 55 * 40);
    EXPECT_NEAR(field(k, "contact_steps_per_s").number_value() * wall, 54 * 216 * 41, 1e-6 * 54 * 216 * 41);
  }
  EXPECT_EQ(field(2, "workload").string_value(), "broken");
  EXPECT_EQ(field(2, "particles").number_value(), 55);
  // The 100 m/s pulse shatters the cluster: far fewer contacts than 216 on average.
  EXPECT_LT(field(2, "contacts").number_value(), 50);
  EXPECT_GT(field(2, "contacts").number_value(), 0);
  EXPECT_EQ(run_command(kCli + " bench dem --workload nonsense 2>/dev/null"), 2);
}

// `bench acoustic -o json`: the paper scene's acoustic stage rows count the
// scene's cells and steps (10,300 melt cells of 1 mm; 2 us at the stage's
// step) and at least one bubble sub-step per cell and step.
TEST(Cli, BenchAcousticTimesThePaperScenesOwnStage) {
  std::string out;
  ASSERT_EQ(run_command(kCli + " -o json bench acoustic --steps 2 --paper-window-s 2e-6 2>&1", &out), 0) << out;
  google::protobuf::Struct record;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out, &record).ok()) << out;
  EXPECT_EQ(record.fields().at("paper_window_s").number_value(), 2e-6);
  const auto& rows = record.fields().at("paper_stage").list_value();
  ASSERT_EQ(rows.values_size(), 2) << out;
  for (int k = 0; k < 2; ++k) {
    const auto& row = rows.values(k).struct_value().fields();
    EXPECT_EQ(row.at("threads").number_value(), k + 1);
    EXPECT_EQ(row.at("cells").number_value(), 10300);
    // The stage's step is 6.19e-8 s (CFL 0.9 of order 6 on 1 mm).
    EXPECT_EQ(row.at("steps").number_value(), std::ceil(2e-6 / 6.19002e-8));
    const double wall = row.at("wall_s").number_value();
    ASSERT_GT(wall, 0);
    EXPECT_NEAR(row.at("cell_updates_per_s").number_value() * wall, 10300 * row.at("steps").number_value(), 1e-3);
    EXPECT_GE(row.at("substeps_per_cell_step").number_value(), 1.0);
  }
  EXPECT_NE(run_command(kCli + " bench acoustic --paper-window-s 1 2>/dev/null"), 0);
}

TEST(Cli, SubmitWaitStatusResultsDownloadPlotAgainstServer) {
  ServerProcess server;
  TempDir dir;
  const std::string cli = "SONODEM_SERVER=" + server.address() + " " + kCli;
  ASSERT_EQ(run_command(kCli + " scene example single-bubble > " + dir / "scene.json"), 0);
  std::string out;
  ASSERT_EQ(run_command(cli + " -o json submit " + dir / "scene.json" + " --wait", &out), 0) << out;
  EXPECT_NE(out.find("\"state\": \"SUCCEEDED\""), std::string::npos) << out;
  const std::string id = "job-000001";
  ASSERT_EQ(run_command(cli + " status " + id + " -o json", &out), 0);
  EXPECT_NE(out.find("\"id\": \"" + id + "\""), std::string::npos);
  ASSERT_EQ(run_command(cli + " results " + id + " --series bubble/radius --format csv", &out), 0);
  EXPECT_EQ(out.substr(0, out.find('\n')), "time_s,bubble/radius [m]");
  EXPECT_NE(out.find("\n0,1e-05\n"), std::string::npos);
  ASSERT_EQ(run_command(cli + " download " + id + " -o " + dir / "d.h5" + " 2>/dev/null"), 0);
  EXPECT_EQ(io::Hdf5ResultReader(dir / "d.h5").run_info().at("status"), "succeeded");
  ASSERT_EQ(run_command(cli + " plot " + id + " -o " + dir / "p.png" + " 2>/dev/null"), 0);
  EXPECT_TRUE(is_png(dir / "p.png"));
  ASSERT_EQ(run_command(cli + " list", &out), 0);
  EXPECT_NE(out.find(id), std::string::npos);
  EXPECT_EQ(run_command(cli + " status job-999999 2>/dev/null"), 5);
  EXPECT_EQ(run_command(cli + " cancel " + id + " 2>/dev/null"), 6);  // already ended

  // A job that fails gives exit code 1: a step floor it cannot honour.
  std::ofstream(dir / "fails.json") << R"({"end_time_s": 1e-4, "drive": {"harmonic": {"amplitude_pa": 3e5}},
    "numerics": {"bubble": {"min_step_s": 1e-9, "initial_step_s": 1e-9}}})";
  ASSERT_EQ(run_command(cli + " submit " + dir / "fails.json" + " --wait 2>/dev/null", &out), 1) << out;
  EXPECT_NE(out.find("FAILED"), std::string::npos) << out;
}

}  // namespace
}  // namespace sonodem::test_support
