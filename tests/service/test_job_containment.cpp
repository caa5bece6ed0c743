// Containment (issue 11): every job runs in its own process, so a job that
// runs out of memory, overstays its time or dies ends FAILED with the
// reason while the server and the jobs beside it go on; cancel reaches a
// job wherever it is, waiting for another job's acoustic stage included.
// Through a real server on loopback, like every user.
#include <gtest/gtest.h>

#include <signal.h>

#include <thread>

#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

// The crucible on a 25 um acoustic grid: 16.5 million cells, about 0.9 GB
// allocated as the stage is built, for one time step. Far over the limit
// these tests set, far under what the machine has.
v1::Scene memory_hungry_scene() {
  return io::parse_scene_json(R"({
    "name": "memory-hungry",
    "end_time_s": 1e-8,
    "effects": { "acoustic": "linear", "bubbles": "off" },
    "numerics": { "acoustic": { "grid_spacing_m": 2.5e-5 } }
  })");
}

// Queued under one server's limits, run under another's: a server restarted
// with lower limits runs the jobs it finds in its queue under those (which
// is also how these tests get a job past admission that exceeds a limit at
// run time). The first server has one worker, busy with the first job, so
// the others are still queued when it drains; the drain re-queues the
// first without counting its attempt.
std::vector<std::string> queue_under_defaults(const std::filesystem::path& data_dir,
                                              const std::vector<v1::Scene>& scenes) {
  ServerProcess first(data_dir, {"--workers", "1", "--drain-timeout-s", "0"});
  auto stub = first.stub();
  std::vector<std::string> ids;
  for (const auto& scene : scenes) {
    ids.push_back(submit_job(*stub, scene).job().id());
    if (ids.size() == 1) wait_for_state(*stub, ids[0], v1::RUNNING);
  }
  EXPECT_EQ(first.stop(SIGTERM), 0);
  return ids;
}

std::filesystem::path fresh_data_dir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("sonodem-containment-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(JobContainment, AJobOverItsMemoryLimitFailsAloneWithTheReason) {
  const auto data_dir = fresh_data_dir("memory");
  const auto ids = queue_under_defaults(data_dir, {long_running_scene(), memory_hungry_scene(),
                                                   single_bubble_scene(1e-5)});
  {
    ServerProcess server(data_dir, {"--workers", "2", "--max-job-memory-gib", "0.25"});
    auto stub = server.stub();
    const v1::Job hungry = wait_for_job(*stub, ids[1], [](const v1::Job& j) { return is_terminal(j.state()); });
    const v1::Job small = wait_for_job(*stub, ids[2], [](const v1::Job& j) { return is_terminal(j.state()); });
    EXPECT_EQ(hungry.state(), v1::FAILED);
    EXPECT_NE(hungry.error().message().find("exceeded its memory limit of 0.25 GiB"), std::string::npos)
        << hungry.error().message();
    EXPECT_EQ(hungry.error().code(), 8);  // RESOURCE_EXHAUSTED: a limit, not a fault
    // The jobs beside it ran on: the small one to its end, with nothing
    // charged to it, the long one still going.
    EXPECT_EQ(small.state(), v1::SUCCEEDED) << small.error().message();
    EXPECT_EQ(small.attempts(), 1);
    EXPECT_EQ(get_job(*stub, ids[0]).state(), v1::RUNNING);
    EXPECT_TRUE(server.running());
    ASSERT_TRUE(cancel_job(*stub, ids[0]).ok());
    wait_for_state(*stub, ids[0], v1::CANCELLED, 5s);
  }
  std::filesystem::remove_all(data_dir);
}

TEST(JobContainment, AJobOverItsWallTimeLimitIsStoppedAndFailsWithTheReason) {
  const auto data_dir = fresh_data_dir("wall-time");
  const auto ids = queue_under_defaults(data_dir, {long_running_scene()});
  {
    // 0.0005 h = 1.8 s, against a job of tens of seconds.
    ServerProcess server(data_dir, {"--workers", "1", "--max-job-hours", "0.0005"});
    auto stub = server.stub();
    const v1::Job slow = wait_for_job(*stub, ids[0], [](const v1::Job& j) { return is_terminal(j.state()); });
    EXPECT_EQ(slow.state(), v1::FAILED);
    EXPECT_NE(slow.error().message().find("exceeded its wall-time limit of 0.0005 h"), std::string::npos)
        << slow.error().message();
    EXPECT_EQ(slow.error().code(), 8);
    EXPECT_GT(slow.progress().fraction(), 0.0);
    // Stopped, not killed: what it computed is kept.
    io::Hdf5ResultReader partial(data_dir / slow.result_file());
    EXPECT_GT(partial.read_series("bubble/radius").value.size(), 0u);
    // And the server runs the next job.
    const std::string next = submit_job(*stub, single_bubble_scene(1e-5)).job().id();
    EXPECT_EQ(wait_for_job(*stub, next, [](const v1::Job& j) { return is_terminal(j.state()); }).state(),
              v1::SUCCEEDED);
  }
  std::filesystem::remove_all(data_dir);
}

// A job's process killed from outside (as the kernel's out-of-memory killer
// does) or crashing: that job FAILS saying so; the server and the job
// running beside it are untouched.
TEST(JobContainment, AKilledOrCrashedJobProcessFailsThatJobAlone) {
  ServerProcess server({"--workers", "2"});
  auto stub = server.stub();
  const std::string neighbour = submit_job(*stub, long_running_scene(0.05)).job().id();
  // RUNNING is published at the claim, before the job's process starts; a
  // progress sample comes from the process itself.
  wait_for_job(*stub, neighbour, [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().fraction() > 0; });
  const auto neighbour_pids = server.child_pids();
  ASSERT_EQ(neighbour_pids.size(), 1u);

  for (const int signal_number : {SIGKILL, SIGSEGV}) {
    const std::string victim = submit_job(*stub, long_running_scene()).job().id();
    wait_for_job(*stub, victim, [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().fraction() > 0; });
    pid_t victim_pid = 0;
    for (const pid_t p : server.child_pids()) {
      if (p != neighbour_pids[0]) victim_pid = p;
    }
    ASSERT_GT(victim_pid, 0);
    ::kill(victim_pid, signal_number);
    const v1::Job job = wait_for_job(*stub, victim, [](const v1::Job& j) { return is_terminal(j.state()); }, 10s);
    EXPECT_EQ(job.state(), v1::FAILED);
    const std::string expected = signal_number == SIGKILL ? "killed (SIGKILL)" : "crashed (Segmentation fault)";
    EXPECT_NE(job.error().message().find(expected), std::string::npos) << job.error().message();
    EXPECT_TRUE(server.running());
  }
  const v1::Job done = wait_for_job(*stub, neighbour, [](const v1::Job& j) { return is_terminal(j.state()); });
  EXPECT_EQ(done.state(), v1::SUCCEEDED) << done.error().message();
  EXPECT_EQ(done.attempts(), 1);
}

// Two jobs with the same acoustic inputs (the second with another gamma):
// the second waits for the first's acoustic stage to replay it. Cancelled
// while it waits, it ends CANCELLED at once, not when the first ends.
TEST(JobContainment, CancelWhileWaitingForAnotherJobsAcousticStageIsPrompt) {
  ServerProcess server({"--workers", "2"});
  auto stub = server.stub();
  const auto coupled = [](double gamma) {
    return io::parse_scene_json(R"({
      "end_time_s": 4e-4,
      "sonotrode": { "amplitude_m": 5e-6 },
      "bubbles": { "equilibrium_radius_m": 1e-5, "number_density_per_m3": 1e9 },
      "effects": { "acoustic": "linear", "bubbles": "rayleigh_plesset", "dem": "on",
                   "normal_contact": "jkr", "fluid_forces": ["drag"] },
      "particles": { "surface_energy_j_m2": )" + std::to_string(gamma) + R"( },
      "clusters": { "particle_count": 13, "grid": { "rows": 1, "columns": 1, "first_row_y_m": -0.03 } },
      "numerics": { "acoustic": { "grid_spacing_m": 0.001 } }
    })");
  };
  const std::string computing = submit_job(*stub, coupled(0.2)).job().id();
  wait_for_job(*stub, computing, [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().fraction() > 0; });
  const std::string waiting = submit_job(*stub, coupled(2.0)).job().id();
  wait_for_state(*stub, waiting, v1::RUNNING);
  std::this_thread::sleep_for(300ms);  // well into the wait: building its one small cluster takes microseconds
  ASSERT_EQ(get_job(*stub, computing).state(), v1::RUNNING) << "the first job must still be computing";
  EXPECT_EQ(get_job(*stub, waiting).progress().fraction(), 0.0) << "the second job must be waiting, not running";

  const auto asked = std::chrono::steady_clock::now();
  ASSERT_TRUE(cancel_job(*stub, waiting).ok());
  const v1::Job cancelled = wait_for_state(*stub, waiting, v1::CANCELLED, 5s);
  EXPECT_EQ(cancelled.state(), v1::CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 1s);
  EXPECT_EQ(get_job(*stub, computing).state(), v1::RUNNING);
  ASSERT_TRUE(cancel_job(*stub, computing).ok());
  wait_for_state(*stub, computing, v1::CANCELLED, 5s);
}

}  // namespace
}  // namespace sonodem::test_support
