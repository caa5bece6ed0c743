// A run that cannot go on for a numerical reason (step size below its
// floor, a non-finite value, a step limit) throws this: the job ends FAILED
// with the message and the simulated time where it happened, never with NaN
// in its results.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "core/result_sink.hpp"

namespace sonodem {

class SolverError : public std::runtime_error {
 public:
  SolverError(const std::string& message, double sim_time_s)
      : std::runtime_error(message), sim_time_s_(sim_time_s) {}
  double sim_time_s() const { return sim_time_s_; }
  // run_simulation attaches what the run reported up to the failure
  // (effects, warnings, the finished stages' summaries), so that the caller
  // can keep it with the failed job; empty where nothing was attached.
  void attach_report(const RunReport& report) { report_ = std::make_shared<const RunReport>(report); }
  RunReport partial_report() const { return report_ ? *report_ : RunReport{}; }

 private:
  double sim_time_s_;
  std::shared_ptr<const RunReport> report_;  // shared: exceptions are copied
};

}  // namespace sonodem
