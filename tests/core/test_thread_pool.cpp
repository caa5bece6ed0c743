// The run's shared thread pool: every index runs exactly once whatever the
// pool's size, errors come back from the lowest failing index after all
// tasks ended, and the caller can watch a running task.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/thread_pool.hpp"

namespace sonodem {
namespace {

TEST(ThreadPool, RunsEveryIndexExactlyOnceAndCanBeReused) {
  for (int threads : {0, 1, 2, 3}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), std::max(threads, 1));
    for (std::size_t count : {0u, 1u, 7u, 1000u}) {
      std::vector<std::atomic<int>> runs(count);
      pool.parallel_for(count, [&](std::size_t i) { runs[i].fetch_add(1); });
      for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(runs[i].load(), 1) << threads << " threads, index " << i;
    }
  }
}

// Each worker knows its fixed index in its pool (the bubble field keeps a
// worker on the same cells with it); a thread that is no worker gets -1.
TEST(ThreadPool, EachWorkerKnowsItsOwnFixedIndex) {
  EXPECT_EQ(ThreadPool::worker_index(), -1);
  ThreadPool pool(3);
  std::mutex m;
  std::vector<std::thread::id> thread_of(3);
  std::vector<int> seen(3, 0);
  for (int round = 0; round < 50; ++round) {
    pool.parallel_for(30, [&](std::size_t) {
      const int w = ThreadPool::worker_index();
      std::lock_guard lock(m);
      ASSERT_GE(w, 0);
      ASSERT_LT(w, 3);
      if (seen[w]++ == 0) thread_of[w] = std::this_thread::get_id();
      // The same index is always the same thread.
      ASSERT_EQ(thread_of[w], std::this_thread::get_id()) << "worker " << w;
    });
  }
  EXPECT_EQ(seen[0] + seen[1] + seen[2], 50 * 30);
  EXPECT_EQ(ThreadPool::worker_index(), -1);
}

TEST(ThreadPool, RethrowsTheLowestFailingIndexAfterEveryTaskEnded) {
  ThreadPool pool(2);
  std::atomic<int> ended{0};
  try {
    pool.parallel_for(50, [&](std::size_t i) {
      ended.fetch_add(1);
      if (i == 31 || i == 7 || i == 40) throw std::runtime_error("task " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 7");
  }
  EXPECT_EQ(ended.load(), 50);
  // The pool is whole after a failure.
  std::atomic<int> again{0};
  pool.parallel_for(10, [&](std::size_t) { again.fetch_add(1); });
  EXPECT_EQ(again.load(), 10);
}

TEST(ThreadPool, TheCallerWatchesWhileATaskRuns) {
  // The task ends only once on_wait has run: it is called while the task
  // runs, from the caller's thread, even on a one-thread pool.
  ThreadPool pool(1);
  std::mutex m;
  std::condition_variable cv;
  bool watched = false;
  const auto caller = std::this_thread::get_id();
  std::thread::id watcher;
  bool released = false;
  pool.parallel_for(
      1,
      [&](std::size_t) {
        std::unique_lock lock(m);
        released = cv.wait_for(lock, std::chrono::seconds(20), [&] { return watched; });
      },
      std::chrono::milliseconds(1), [&] {
        std::lock_guard lock(m);
        watched = true;
        watcher = std::this_thread::get_id();
        cv.notify_all();
      });
  EXPECT_TRUE(released);
  EXPECT_EQ(watcher, caller);
}

TEST(ThreadPool, AWatcherThatThrowsWaitsForTheTasksFirst) {
  ThreadPool pool(2);
  std::atomic<bool> stop{false};
  std::atomic<int> ended{0};
  EXPECT_THROW(pool.parallel_for(
                   2,
                   [&](std::size_t) {
                     // Runs until the watcher has thrown (bounded).
                     const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
                     while (!stop.load() && std::chrono::steady_clock::now() < until) std::this_thread::yield();
                     ended.fetch_add(1);
                   },
                   std::chrono::milliseconds(1),
                   [&] {
                     stop.store(true);
                     throw std::logic_error("watcher");
                   }),
               std::logic_error);
  EXPECT_EQ(ended.load(), 2);
}

}  // namespace
}  // namespace sonodem
