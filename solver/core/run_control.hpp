// How a caller steers a run from outside: a cooperative stop flag that the
// solver polls between steps, and a progress callback.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace sonodem {

struct ProgressSample {
  double fraction = 0.0;  // 0 .. 1 of the whole run
  std::string stage;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double eta_s = 0.0;
  std::vector<std::pair<std::string, double>> observables;
};

class RunControl {
 public:
  // Set from any thread; the run returns (cancelled) within a fraction of a
  // second of wall time.
  void request_stop() { stop_.store(true, std::memory_order_relaxed); }
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

  // Called from the run's thread, at most every progress_interval_s of wall
  // time (and once at the end).
  std::function<void(const ProgressSample&)> on_progress;
  double progress_interval_s = 0.1;

  // Threads the run may use (independent particle systems run in
  // parallel); results do not depend on it.
  int threads = 1;

 private:
  std::atomic<bool> stop_{false};
};

}  // namespace sonodem
