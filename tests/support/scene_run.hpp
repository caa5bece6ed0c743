// A scene through the public path, as the hard-case tests run it:
// run_simulation() into a MemorySink, catching the SolverError the run may
// end with (its message and simulated time kept), timed on the wall clock;
// and the check that such an error is a clear one.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>

#include "core/solver_error.hpp"
#include "run/simulation.hpp"
#include "support/memory_sink.hpp"
#include "support/wall_clock.hpp"

namespace sonodem::test_support {

struct SceneRun {
  MemorySink sink;
  RunReport report;
  std::optional<std::string> error;  // SolverError message
  double error_time_s = 0.0;
  double wall_s = 0.0;
};

// The scene must have passed prepare_scene().
inline std::unique_ptr<SceneRun> run_scene(const Scene& scene, int threads = 1) {
  auto out = std::make_unique<SceneRun>();
  RunControl control;
  control.threads = threads;
  const auto start = Clock::now();
  try {
    out->report = run_simulation(scene, out->sink, control);
  } catch (const SolverError& e) {
    out->error = e.what();
    out->error_time_s = e.sim_time_s();
    out->report = out->sink.final_report();  // what the run reported with the error
  }
  out->wall_s = seconds_since(start);
  return out;
}

// A SolverError must say when (the simulated time, "t = ..."), the sink must
// have been finished with that error (partial results stay readable), and
// the time must lie inside the run.
inline void expect_clear_solver_error(const SceneRun& r, double end_time_s, const std::string& label) {
  ASSERT_TRUE(r.error) << label;
  EXPECT_NE(r.error->find("t = "), std::string::npos) << label << ": " << *r.error;
  EXPECT_GE(r.error_time_s, 0.0) << label;
  EXPECT_LE(r.error_time_s, end_time_s * (1 + 1e-12)) << label;
  EXPECT_TRUE(r.sink.finished()) << label;
  EXPECT_EQ(r.sink.error(), *r.error) << label;
}

}  // namespace sonodem::test_support
