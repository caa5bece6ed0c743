// One pool of worker threads per run, shared by its stages: the bubble
// field integrates its cells on it at every acoustic step, the DEM runs its
// independent systems on it. Threads are started once, not once per
// acoustic step (an acoustic step of the paper's scene is a few
// milliseconds; starting and joining threads every step cost more than
// the wake-up of a parked worker).
//
// parallel_for(count, task) runs task(0) .. task(count - 1) on the workers
// and returns when all have finished; the caller's thread waits (and may
// report progress meanwhile), so a one-thread pool still lets the caller
// watch a long task. Which worker runs which index is not fixed, so a task
// must depend only on its index: results then do not depend on the thread
// count or the schedule.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sonodem {

class ThreadPool {
 public:
  // threads < 1 counts as 1.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()); }

  // The calling thread's index among its pool's workers (0 .. size() - 1),
  // fixed for the thread's life; -1 on a thread that is no pool's worker.
  // For work that is cheaper where it ran before (a worker keeps finding
  // its share's data in its own core's cache); never for results.
  static int worker_index();

  // Runs every index; rethrows the exception of the lowest index that
  // threw, after all indices have ended. Not reentrant: a task must not
  // call parallel_for on the same pool.
  void parallel_for(std::size_t count, const std::function<void(std::size_t)>& task);
  // The same, calling on_wait() from the caller's thread every `interval`
  // while the tasks run (and not after they ended).
  void parallel_for(std::size_t count, const std::function<void(std::size_t)>& task,
                    std::chrono::milliseconds interval, const std::function<void()>& on_wait);

 private:
  void worker_loop();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable work_done_;
  const std::function<void(std::size_t)>* task_ = nullptr;
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  std::size_t finished_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::size_t error_index_ = 0;
};

}  // namespace sonodem
