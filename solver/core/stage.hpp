// The one interface run/ drives every stage through. A stage is built from
// the scene and its effect plan (only when the plan names it), declares
// its outputs before the sink begins, and runs once. What a stage reports
// goes into the context's report (its own, merged into the run's by the
// orchestrator, also when it throws).
#pragma once

#include <string_view>

#include "core/result_sink.hpp"
#include "core/run_control.hpp"
#include "core/thread_pool.hpp"

namespace sonodem {

struct StageContext {
  ResultSink& sink;
  RunControl& control;  // progress arrives already mapped into the stage's share of the run
  RunReport& report;
  ThreadPool& pool;     // the run's threads, shared by its stages
};

class Stage {
 public:
  virtual ~Stage() = default;
  // As in the report's stage_wall_time_s and the progress samples.
  virtual std::string_view name() const = 0;
  // Before sink.begin().
  virtual void declare_outputs(ResultSink& sink) = 0;
  // After sink.begin(). A stop request returns with report.cancelled set;
  // a numerical failure throws SolverError.
  virtual void run(StageContext& context) = 0;
};

}  // namespace sonodem
