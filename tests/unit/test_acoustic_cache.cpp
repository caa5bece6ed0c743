// Reuse of the acoustic stage between jobs (issue 5): a record stored by
// the key of the scene's acoustic part replays into exactly the results of
// recomputing it, the key ignores what the stage does not depend on and
// sees what it does, concurrent runs of one key compute it once, and an
// unreadable record is a miss, not a failure.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>

#include "io/acoustic_cache.hpp"
#include "io/scene_codec.hpp"
#include "run/simulation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

namespace fs = std::filesystem;

// Two clusters on the axis under the tip, 10 us of the coupled model on a
// coarse grid: seconds, with both stages doing real work. The pressure-
// gradient force makes the DEM read the traces' step-mean acceleration, so
// a replay that lost it would not match bit for bit.
const char* kCoupledScene = R"({
  "end_time_s": 1e-5,
  "sonotrode": { "amplitude_m": 5e-6 },
  "bubbles": { "equilibrium_radius_m": 1e-5, "number_density_per_m3": 1e9 },
  "effects": { "acoustic": "linear", "bubbles": "rayleigh_plesset", "dem": "on",
               "normal_contact": "jkr", "fluid_forces": ["drag", "pressure_gradient", "acoustic_flow"] },
  "particles": { "surface_energy_j_m2": 0.2 },
  "clusters": { "particle_count": 13, "grid": { "rows": 2, "columns": 1, "first_row_y_m": -0.03 } },
  "numerics": { "acoustic": { "grid_spacing_m": 0.002 } },
  "outputs": { "field_snapshot_times_s": [5e-6], "snapshot_times_s": [5e-6] }
})";

io::PreparedScene prepared(const std::string& json) {
  io::PreparedScene p = io::prepare(io::parse_scene_json(json));
  if (!p.violations.empty()) throw std::runtime_error(io::describe(p.violations));
  return p;
}

std::string with(std::string json, const std::string& from, const std::string& to) {
  const auto at = json.find(from);
  if (at == std::string::npos) throw std::logic_error("no " + from);
  return json.replace(at, from.size(), to);
}

struct RunOutcome {
  test_support::MemorySink sink;
  RunReport report;
};

void run(const std::string& json, AcousticStageCache* cache, RunOutcome& out) {
  const io::PreparedScene p = prepared(json);
  RunControl control;
  control.threads = 1;
  AcousticReuse reuse;
  if (cache != nullptr) reuse = {cache, io::acoustic_stage_key(p.validated)};
  out.report = run_simulation(p.resolved, out.sink, control, reuse);
}

void expect_same_results(const test_support::MemorySink& a, const test_support::MemorySink& b) {
  ASSERT_EQ(a.all_series().size(), b.all_series().size());
  for (std::size_t k = 0; k < a.all_series().size(); ++k) {
    const auto& x = a.all_series()[k];
    const auto& y = b.all_series()[k];
    const std::string key = x.group + "/" + x.name;
    EXPECT_EQ(key, y.group + "/" + y.name);
    EXPECT_EQ(x.unit, y.unit) << key;
    EXPECT_EQ(x.time_s, y.time_s) << key;
    EXPECT_EQ(x.value, y.value) << key;  // bitwise: a replay, not an approximation
  }
  ASSERT_EQ(a.all_frames().size(), b.all_frames().size());
  for (std::size_t k = 0; k < a.all_frames().size(); ++k) {
    const auto& x = a.all_frames()[k];
    const auto& y = b.all_frames()[k];
    EXPECT_EQ(x.group + "/" + x.name, y.group + "/" + y.name);
    EXPECT_EQ(x.steps, y.steps) << x.name;
    EXPECT_EQ(x.times, y.times) << x.name;
    EXPECT_EQ(x.values, y.values) << x.name;
  }
  EXPECT_EQ(a.grid_r(), b.grid_r());
  EXPECT_EQ(a.grid_z(), b.grid_z());
  EXPECT_EQ(a.effects(), b.effects());
}

class AcousticCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sonodem-acoustic-cache-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AcousticCache, ReplayedStageGivesTheSameResultsAsRecomputingIt) {
  io::AcousticCacheDirectory cache(dir_);
  RunOutcome plain, first, second;
  run(kCoupledScene, nullptr, plain);
  run(kCoupledScene, &cache, first);
  run(kCoupledScene, &cache, second);
  EXPECT_EQ(plain.report.summary.at("acoustic.reused"), 0);
  EXPECT_EQ(first.report.summary.at("acoustic.reused"), 0);   // computed and stored
  EXPECT_EQ(second.report.summary.at("acoustic.reused"), 1);  // replayed
  EXPECT_TRUE(fs::exists(cache.path_of(io::acoustic_stage_key(prepared(kCoupledScene).validated))));
  // Every series and frame, the acoustic ones and the DEM's, bit for bit.
  expect_same_results(plain.sink, second.sink);
  expect_same_results(first.sink, second.sink);
  EXPECT_EQ(plain.report.warnings, second.report.warnings);
  EXPECT_EQ(plain.report.summary.at("dem.steps"), second.report.summary.at("dem.steps"));
  EXPECT_EQ(plain.report.summary.at("acoustic.steps"), second.report.summary.at("acoustic.steps"));
  EXPECT_EQ(plain.report.sim_time_reached_s, second.report.sim_time_reached_s);
}

TEST_F(AcousticCache, AnotherGammaReusesTheAcousticsAndGetsItsOwnDem) {
  io::AcousticCacheDirectory cache(dir_);
  const std::string strong = with(kCoupledScene, "\"surface_energy_j_m2\": 0.2", "\"surface_energy_j_m2\": 2.0");
  RunOutcome weak, reused, strong_plain;
  run(kCoupledScene, &cache, weak);
  run(strong, &cache, reused);
  run(strong, nullptr, strong_plain);
  EXPECT_EQ(reused.report.summary.at("acoustic.reused"), 1);
  expect_same_results(strong_plain.sink, reused.sink);
  // The DEM did run again, with the other gamma: the traces are the same,
  // the clusters' answers differ.
  EXPECT_EQ(weak.sink.values("cluster_0001/wall_velocity"), reused.sink.values("cluster_0001/wall_velocity"));
  EXPECT_NE(weak.sink.values("cluster_0001/d_agg"), reused.sink.values("cluster_0001/d_agg"));
}

TEST(AcousticStageKey, IgnoresTheParticleSideAndSeesTheAcousticSide) {
  const std::string base = io::acoustic_stage_key(prepared(kCoupledScene).validated);
  auto key_with = [&](const std::string& from, const std::string& to) {
    return io::acoustic_stage_key(prepared(with(kCoupledScene, from, to)).validated);
  };
  // What the acoustic stage does not read.
  EXPECT_EQ(base, key_with("\"surface_energy_j_m2\": 0.2", "\"surface_energy_j_m2\": 2.0"));
  EXPECT_EQ(base, key_with("\"particle_count\": 13", "\"particle_count\": 55"));
  EXPECT_EQ(base, key_with("\"normal_contact\": \"jkr\"", "\"normal_contact\": \"dmt\""));
  EXPECT_EQ(base, key_with("\"snapshot_times_s\": [5e-6]", "\"snapshot_times_s\": [6e-6]"));
  EXPECT_EQ(base, key_with("\"end_time_s\": 1e-5,", "\"name\": \"renamed\", \"end_time_s\": 1e-5,"));
  // What it does.
  EXPECT_NE(base, key_with("\"amplitude_m\": 5e-6", "\"amplitude_m\": 6e-6"));
  EXPECT_NE(base, key_with("\"end_time_s\": 1e-5", "\"end_time_s\": 2e-5"));
  EXPECT_NE(base, key_with("\"grid_spacing_m\": 0.002", "\"grid_spacing_m\": 0.0025"));
  EXPECT_NE(base, key_with("\"rows\": 2", "\"rows\": 3"));  // other trace points
  EXPECT_NE(base, key_with("\"number_density_per_m3\": 1e9", "\"number_density_per_m3\": 2e9"));
  EXPECT_NE(base, key_with("\"field_snapshot_times_s\": [5e-6]", "\"field_snapshot_times_s\": [6e-6]"));
  EXPECT_NE(base, key_with("\"bubbles\": \"rayleigh_plesset\"", "\"bubbles\": \"keller_miksis\""));
  EXPECT_EQ(io::acoustic_stage_key_hash(base).size(), 16u);
}

TEST_F(AcousticCache, ConcurrentRunsOfOneKeyComputeTheStageOnce) {
  io::AcousticCacheDirectory cache(dir_);
  RunOutcome a, b;
  std::thread ta([&] { run(kCoupledScene, &cache, a); });
  std::thread tb([&] { run(kCoupledScene, &cache, b); });
  ta.join();
  tb.join();
  EXPECT_EQ(a.report.summary.at("acoustic.reused") + b.report.summary.at("acoustic.reused"), 1);
  expect_same_results(a.sink, b.sink);
}

TEST_F(AcousticCache, AnUnreadableRecordIsRecomputedAndReplaced) {
  io::AcousticCacheDirectory cache(dir_);
  const fs::path path = cache.path_of(io::acoustic_stage_key(prepared(kCoupledScene).validated));
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "not an HDF5 file";
  RunOutcome first, second;
  run(kCoupledScene, &cache, first);
  EXPECT_EQ(first.report.summary.at("acoustic.reused"), 0);
  run(kCoupledScene, &cache, second);
  EXPECT_EQ(second.report.summary.at("acoustic.reused"), 1);
  expect_same_results(first.sink, second.sink);
}

TEST_F(AcousticCache, ACancelledStageIsNotStored) {
  io::AcousticCacheDirectory cache(dir_);
  const io::PreparedScene p = prepared(kCoupledScene);
  test_support::MemorySink sink;
  RunControl control;
  control.request_stop();
  const RunReport report = run_simulation(p.resolved, sink, control, {&cache, io::acoustic_stage_key(p.validated)});
  EXPECT_TRUE(report.cancelled);
  EXPECT_FALSE(fs::exists(cache.path_of(io::acoustic_stage_key(p.validated))));
  RunOutcome after;  // and the key was released: this does not wait forever
  run(kCoupledScene, &cache, after);
  EXPECT_EQ(after.report.summary.at("acoustic.reused"), 0);
}

// A job waiting for another job's acoustic stage (same key) is cancelled:
// the wait ends with RunStopped, reserving nothing, and run_simulation
// reports a cancelled run; the holder's reservation is untouched.
TEST_F(AcousticCache, ACancelWhileWaitingForAnotherRunsStageEndsTheWait) {
  io::AcousticCacheDirectory cache(dir_);
  const io::PreparedScene p = prepared(kCoupledScene);
  const std::string key = io::acoustic_stage_key(p.validated);
  ASSERT_FALSE(cache.load(key).has_value());  // this thread now holds the key

  RunControl control;
  control.threads = 1;
  test_support::MemorySink sink;
  std::atomic<bool> waiting_returned{false};
  RunReport report;
  std::thread waiter([&] {
    report = run_simulation(p.resolved, sink, control, {&cache, key});
    waiting_returned = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(waiting_returned.load()) << "the second run must wait while the key is held";
  control.request_stop();
  waiter.join();  // would hang if the wait ignored the stop flag
  EXPECT_TRUE(report.cancelled);
  EXPECT_TRUE(sink.all_series().empty());

  // The first holder still holds it: a third load waits until release.
  std::atomic<bool> third_done{false};
  std::thread third([&] {
    EXPECT_FALSE(cache.load(key).has_value());
    third_done = true;
    cache.release(key);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(third_done.load());
  cache.release(key);
  third.join();
  EXPECT_TRUE(third_done.load());
}

// Reservations hold across processes (the server runs every job in a child
// process) and die with the process that held them: a child holds the key,
// the parent waits, the child is killed without storing, and the parent's
// load then reserves the key itself instead of waiting forever.
TEST_F(AcousticCache, AReservationHoldsAcrossProcessesAndDiesWithItsHolder) {
  const std::string key = io::acoustic_stage_key(prepared(kCoupledScene).validated);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    io::AcousticCacheDirectory cache(dir_);
    const bool missed = !cache.load(key).has_value();
    const char byte = missed ? 'y' : 'n';
    (void)!::write(ready[1], &byte, 1);
    ::pause();  // holds the key until killed
    ::_exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ASSERT_EQ(byte, 'y');

  io::AcousticCacheDirectory cache(dir_);
  std::atomic<int> polls{0};
  // Waits while the child holds the key (polls counts the stop checks).
  std::thread killer([&] {
    while (polls.load() < 5) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(child, SIGKILL);
  });
  const auto record = cache.load(key, [&] {
    ++polls;
    return false;
  });
  killer.join();
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_FALSE(record.has_value());
  EXPECT_GE(polls.load(), 5) << "the load must have waited for the child's reservation";
  cache.release(key);
}

}  // namespace
}  // namespace sonodem
