#include "core/thread_pool.hpp"

#include <algorithm>

namespace sonodem {

namespace {
thread_local int this_worker_index = -1;
}  // namespace

int ThreadPool::worker_index() { return this_worker_index; }

ThreadPool::ThreadPool(int threads) {
  const int n = std::max(1, threads);
  workers_.reserve(static_cast<std::size_t>(n));
  try {
    for (int i = 0; i < n; ++i) {
      workers_.emplace_back([this, i] {
        this_worker_index = i;
        worker_loop();
      });
    }
  } catch (...) {
    // Could not start a thread: stop the ones that started, then report.
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    work_ready_.notify_all();
    for (auto& w : workers_) w.join();
    throw;
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  work_ready_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::worker_loop() {
  std::uint64_t seen = 0;
  std::unique_lock lock(mutex_);
  while (true) {
    work_ready_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    while (next_ < count_) {
      const std::size_t index = next_++;
      const auto* task = task_;
      lock.unlock();
      std::exception_ptr error;
      try {
        (*task)(index);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      if (error && (!error_ || index < error_index_)) {
        error_ = error;
        error_index_ = index;
      }
      if (++finished_ == count_) work_done_.notify_all();
    }
  }
}

void ThreadPool::parallel_for(std::size_t count, const std::function<void(std::size_t)>& task) {
  parallel_for(count, task, std::chrono::milliseconds(0), {});
}

void ThreadPool::parallel_for(std::size_t count, const std::function<void(std::size_t)>& task,
                              std::chrono::milliseconds interval, const std::function<void()>& on_wait) {
  if (count == 0) return;
  std::unique_lock lock(mutex_);
  task_ = &task;
  count_ = count;
  next_ = 0;
  finished_ = 0;
  error_ = nullptr;
  ++generation_;
  work_ready_.notify_all();
  auto all_done = [&] { return finished_ == count_; };
  // The tasks refer to `task`, which lives in the caller's frame: never
  // return (or unwind) before every one has ended, even if on_wait throws.
  std::exception_ptr wait_error;
  if (on_wait && interval.count() > 0) {
    while (!wait_error && !work_done_.wait_for(lock, interval, all_done)) {
      lock.unlock();
      try {
        on_wait();
      } catch (...) {
        wait_error = std::current_exception();
      }
      lock.lock();
    }
  }
  work_done_.wait(lock, all_done);
  task_ = nullptr;
  count_ = 0;
  next_ = 0;
  std::exception_ptr error = error_ ? error_ : wait_error;
  error_ = nullptr;
  if (error) std::rethrow_exception(error);
}

}  // namespace sonodem
