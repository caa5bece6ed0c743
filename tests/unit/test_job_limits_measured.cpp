// The cost estimate's memory and output bytes (plan/cost_estimate.hpp)
// against measured runs, and the output cap held while a job writes
// (io/output_budget_sink.hpp). The per-job limits refuse scenes by these
// estimates, so an estimate far below the truth would let a job through
// that kills the server: each comparison states its factor.
//
// Memory is the peak resident set of a child process that runs the scene
// (wait4's rusage), less that of a child that only prepares it: the growth
// the run itself causes. Output is the result file's size.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "io/job_execution.hpp"
#include "io/scene_codec.hpp"
#include "plan/cost_estimate.hpp"
#include "support/temp_dir.hpp"

namespace sonodem {
namespace {

// Peak RSS [bytes] of a child that prepares the scene and, with run, runs
// it into `file`; the child exits 0 when the run succeeded.
double child_peak_rss_bytes(const v1::Scene& scene, const std::filesystem::path& file, bool run) {
  const pid_t pid = fork();
  if (pid == 0) {
    const io::PreparedScene prepared = io::prepare(scene);
    if (!prepared.violations.empty()) _exit(3);
    if (run) {
      RunControl control;
      const io::JobOutcome outcome = io::execute_job(prepared, file, control, nullptr);
      _exit(outcome.ending == io::JobOutcome::Ending::kSucceeded ? 0 : 4);
    }
    _exit(0);
  }
  int status = 0;
  rusage usage{};
  EXPECT_EQ(wait4(pid, &status, 0, &usage), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  return static_cast<double>(usage.ru_maxrss) * 1024.0;  // ru_maxrss is in KiB on Linux
}

// The acoustic stage with bubbles on a fine grid for a few steps: its
// state (fields, one bubble a cell) is what the memory estimate counts.
v1::Scene acoustic_scene(double grid_spacing_m, double end_time_s) {
  v1::Scene s;
  s.set_name("measured");
  s.set_end_time_s(end_time_s);
  s.mutable_effects()->set_acoustic("linear");
  s.mutable_effects()->set_bubbles("rayleigh_plesset");
  s.mutable_numerics()->mutable_acoustic()->set_grid_spacing_m(grid_spacing_m);
  return s;
}

double estimate_of(const v1::Scene& scene, double CostEstimate::*what) {
  const io::PreparedScene prepared = io::prepare(scene);
  EXPECT_TRUE(prepared.violations.empty()) << io::describe(prepared.violations);
  return estimate_cost(prepared.resolved).*what;
}

// 600 x 1750 cells (1e-4 m) for 12 acoustic steps: ~250 MB of state
// (measured 245 MB when the bubbles' share was calibrated; the fields
// alone, without bubbles, 55 MB against 67 MB estimated).
TEST(MeasuredCost, PeakMemoryOfARunIsWithinAFactorOfOnePointFiveOfTheEstimate) {
  test_support::TempDir dir;
  const v1::Scene scene = acoustic_scene(1e-4, 1.2e-7);
  const double estimate = estimate_of(scene, &CostEstimate::memory_bytes);
  const double base = child_peak_rss_bytes(scene, dir.path / "none.h5", false);
  const double peak = child_peak_rss_bytes(scene, dir.path / "run.h5", true);
  const double growth = peak - base;
  RecordProperty("estimate_bytes", std::to_string(estimate));
  RecordProperty("measured_growth_bytes", std::to_string(growth));
  EXPECT_GT(estimate, 1e8);
  EXPECT_GT(growth, estimate / 1.5) << "estimate " << estimate << " B, measured " << growth << " B";
  EXPECT_LT(growth, estimate * 1.5) << "estimate " << estimate << " B, measured " << growth << " B";
}

// 120 x 350 cells (5e-4 m) with 20 field snapshots (pressure, radius, void
// fraction) and 3 probes: ~20 MB of data (measured 21.95 MB against 21.54
// MB estimated; the rest is the file's metadata).
TEST(MeasuredCost, ResultFileBytesAreWithinTwentyPercentOfTheEstimate) {
  test_support::TempDir dir;
  v1::Scene scene = acoustic_scene(5e-4, 2e-6);
  for (int i = 0; i < 20; ++i) scene.mutable_outputs()->add_field_snapshot_times_s(i * 1e-7);
  for (int i = 0; i < 3; ++i) {
    auto* p = scene.mutable_outputs()->add_probes();
    p->set_r_m(0.03);
    p->set_z_m(-0.05 - 0.01 * i);
  }
  const double estimate = estimate_of(scene, &CostEstimate::output_bytes);
  const auto file = dir.path / "run.h5";
  child_peak_rss_bytes(scene, file, true);
  const auto bytes = static_cast<double>(std::filesystem::file_size(file));
  RecordProperty("estimate_bytes", std::to_string(estimate));
  RecordProperty("file_bytes", std::to_string(bytes));
  EXPECT_GT(estimate, 1.5e7);
  EXPECT_GT(bytes, estimate / 1.2) << "estimate " << estimate << " B, file " << bytes << " B";
  EXPECT_LT(bytes, estimate * 1.2) << "estimate " << estimate << " B, file " << bytes << " B";
}

// The run-time cap: a job that writes past its output limit fails, naming
// the limit and the option, before the file grows past it.
TEST(MeasuredCost, AJobThatWritesPastItsOutputLimitFailsNamingTheLimit) {
  test_support::TempDir dir;
  v1::Scene scene = acoustic_scene(5e-4, 2e-6);
  for (int i = 0; i < 20; ++i) scene.mutable_outputs()->add_field_snapshot_times_s(i * 1e-7);
  const io::PreparedScene prepared = io::prepare(scene);
  ASSERT_TRUE(prepared.violations.empty()) << io::describe(prepared.violations);
  RunControl control;
  const double limit = 4e6;  // bytes; the 20 snapshots are ~20 MB
  const io::JobOutcome outcome =
      io::execute_job(prepared, dir.path / "capped.h5", control, nullptr, JobLimit{limit, "--max-job-output-gib"});
  ASSERT_EQ(outcome.ending, io::JobOutcome::Ending::kSolverFailed) << outcome.error;
  EXPECT_NE(outcome.error.find("per-job output limit"), std::string::npos) << outcome.error;
  EXPECT_NE(outcome.error.find("--max-job-output-gib"), std::string::npos) << outcome.error;
  EXPECT_LT(static_cast<double>(std::filesystem::file_size(dir.path / "capped.h5")), limit + 2e6);

  // Without the limit the same job succeeds.
  const io::JobOutcome free = io::execute_job(prepared, dir.path / "free.h5", control, nullptr);
  EXPECT_EQ(free.ending, io::JobOutcome::Ending::kSucceeded) << free.error;
}

}  // namespace
}  // namespace sonodem
