// The job manager's subscription registry alone: the current event first,
// then only newer revisions, each sample once, per subscriber; a handle's
// destruction waits for a delivery in progress; concurrent publishers never
// reorder or repeat what a subscriber sees.
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "service/job_subscriptions.hpp"
#include "service/service_error.hpp"

namespace sonodem::service {
namespace {

using namespace std::chrono_literals;

// A job whose progress samples carry revisions 1..revision, as the manager
// keeps them; the event for `since` has the samples after it.
struct FakeJob {
  std::atomic<std::int64_t> revision{1};
  std::atomic<int> source_calls{0};

  JobSubscriptions::EventSource source() {
    return [this](std::int64_t since) {
      ++source_calls;
      const std::int64_t now = revision.load();
      v1::JobEvent event;
      event.mutable_job()->set_id("job-000001");
      event.mutable_job()->set_revision(now);
      for (std::int64_t r = std::max<std::int64_t>(since, 0) + 1; r <= now; ++r) event.add_samples()->set_revision(r);
      return event;
    };
  }
};

struct Recorder {
  std::mutex mutex;
  std::vector<std::int64_t> revisions;
  std::vector<std::int64_t> samples;

  JobEventCallback callback() {
    return [this](const v1::JobEvent& event) {
      std::lock_guard lock(mutex);
      revisions.push_back(event.job().revision());
      for (const auto& s : event.samples()) samples.push_back(s.revision());
    };
  }
};

TEST(JobSubscriptions, TheCurrentEventComesFirstThenOnlyNewerRevisionsEachSampleOnce) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  job.revision = 3;
  Recorder seen;
  const auto handle = hub->subscribe("job-000001", 1, seen.callback(), job.source());
  EXPECT_EQ(seen.revisions, (std::vector<std::int64_t>{3}));
  EXPECT_EQ(seen.samples, (std::vector<std::int64_t>{2, 3}));  // after since_revision 1

  hub->publish("job-000001", job.source());  // nothing changed: revision 3 again
  job.revision = 5;
  hub->publish("job-000001", job.source());
  job.revision = 6;
  hub->publish("job-000001", job.source());
  EXPECT_EQ(seen.revisions, (std::vector<std::int64_t>{3, 5, 6}));
  EXPECT_EQ(seen.samples, (std::vector<std::int64_t>{2, 3, 4, 5, 6}));
}

TEST(JobSubscriptions, EachSubscriberGetsTheSamplesItHasNotHad) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  job.revision = 4;
  Recorder early, late;
  const auto a = hub->subscribe("job-000001", 0, early.callback(), job.source());
  job.revision = 6;
  hub->publish("job-000001", job.source());
  const auto b = hub->subscribe("job-000001", 5, late.callback(), job.source());
  job.revision = 7;
  hub->publish("job-000001", job.source());
  EXPECT_EQ(early.samples, (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(late.samples, (std::vector<std::int64_t>{6, 7}));
  EXPECT_EQ(late.revisions, (std::vector<std::int64_t>{6, 7}));
}

TEST(JobSubscriptions, AFailedSubscribeRegistersNothingAndPublishingToNobodyAsksNothing) {
  auto hub = JobSubscriptions::create();
  Recorder seen;
  const auto unknown = [](std::int64_t) -> v1::JobEvent {
    throw ServiceError(ErrorCode::kNotFound, "no job 'job-000009'");
  };
  EXPECT_THROW(hub->subscribe("job-000009", 0, seen.callback(), unknown), ServiceError);
  FakeJob job;
  hub->publish("job-000009", job.source());
  hub->publish("job-000001", job.source());
  EXPECT_EQ(job.source_calls, 0);
  EXPECT_TRUE(seen.revisions.empty());
}

TEST(JobSubscriptions, AfterTheHandleIsGoneNothingIsDelivered) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  Recorder seen;
  auto handle = hub->subscribe("job-000001", 0, seen.callback(), job.source());
  handle.reset();
  job.revision = 2;
  hub->publish("job-000001", job.source());
  EXPECT_EQ(seen.revisions, (std::vector<std::int64_t>{1}));
  EXPECT_EQ(job.source_calls, 1);  // only subscribe's own
}

TEST(JobSubscriptions, DestroyingTheHandleWaitsForADeliveryInProgress) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  std::promise<void> entered, release;
  std::atomic<bool> callback_done{false};
  std::atomic<int> calls{0};
  auto handle = hub->subscribe(
      "job-000001", 0,
      [&](const v1::JobEvent&) {
        if (++calls == 1) return;  // subscribe's own first event
        entered.set_value();
        release.get_future().wait();
        callback_done = true;
      },
      job.source());
  job.revision = 2;
  std::thread publisher([&] { hub->publish("job-000001", job.source()); });
  entered.get_future().wait();
  bool done_when_destroyed = false;
  std::thread destroyer([&] {
    handle.reset();
    done_when_destroyed = callback_done.load();
  });
  release.set_value();
  destroyer.join();
  publisher.join();
  EXPECT_TRUE(done_when_destroyed) << "the handle returned while its callback still ran";
}

TEST(JobSubscriptions, AHandleDestroyedInsideItsOwnCallbackEndsTheDeliveries) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  std::unique_ptr<Subscription> handle;
  int calls = 0;
  handle = hub->subscribe(
      "job-000001", 0,
      [&](const v1::JobEvent& event) {
        ++calls;
        if (event.job().revision() == 2) handle.reset();  // would deadlock if it waited for itself
      },
      job.source());
  job.revision = 2;
  hub->publish("job-000001", job.source());
  job.revision = 3;
  hub->publish("job-000001", job.source());
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(handle, nullptr);
}

TEST(JobSubscriptions, ConcurrentPublishersNeverReorderRepeatOrLoseWhatASubscriberSees) {
  auto hub = JobSubscriptions::create();
  FakeJob job;
  Recorder seen;
  const auto handle = hub->subscribe("job-000001", 0, seen.callback(), job.source());
  constexpr int kThreads = 4, kChangesEach = 20000;
  std::vector<std::thread> publishers;
  for (int t = 0; t < kThreads; ++t) {
    publishers.emplace_back([&] {
      for (int i = 0; i < kChangesEach; ++i) {
        ++job.revision;  // the change, then its publication, as the manager does
        hub->publish("job-000001", job.source());
      }
    });
  }
  for (auto& t : publishers) t.join();
  const std::int64_t last = 1 + kThreads * kChangesEach;
  ASSERT_FALSE(seen.revisions.empty());
  EXPECT_EQ(seen.revisions.back(), last);  // the last change reaches it
  for (std::size_t i = 1; i < seen.revisions.size(); ++i) {
    ASSERT_LT(seen.revisions[i - 1], seen.revisions[i]) << "at " << i;
  }
  std::vector<std::int64_t> expected(last);
  for (std::int64_t r = 1; r <= last; ++r) expected[r - 1] = r;
  EXPECT_EQ(seen.samples, expected);  // every sample once, in order
}

}  // namespace
}  // namespace sonodem::service
