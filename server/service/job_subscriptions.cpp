#include "service/job_subscriptions.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace sonodem::service {

struct JobSubscriptions::Subscriber {
  Subscriber(JobEventCallback cb, std::int64_t since)
      : callback(std::move(cb)), delivered(since), delivered_hint(since) {}

  const JobEventCallback callback;
  // Held for the whole of a delivery: one call at a time, in revision order.
  std::mutex delivery;
  std::int64_t delivered;  // revision of the last event delivered (under delivery)
  bool active = true;      // false once unsubscribed (under delivery)
  // Read without the delivery lock: publish's lower bound on the samples it
  // must fetch, and the thread inside the callback (so that a handle
  // destroyed from its own callback does not wait for itself).
  std::atomic<std::int64_t> delivered_hint;
  std::atomic<std::thread::id> delivering{};
};

class JobSubscriptions::Handle final : public Subscription {
 public:
  Handle(std::shared_ptr<JobSubscriptions> owner, std::string job_id, std::shared_ptr<Subscriber> subscriber)
      : owner_(std::move(owner)), job_id_(std::move(job_id)), subscriber_(std::move(subscriber)) {}
  ~Handle() override { owner_->remove(job_id_, subscriber_); }

 private:
  std::shared_ptr<JobSubscriptions> owner_;
  std::string job_id_;
  std::shared_ptr<Subscriber> subscriber_;
};

std::shared_ptr<JobSubscriptions> JobSubscriptions::create() {
  return std::shared_ptr<JobSubscriptions>(new JobSubscriptions());
}

// With subscriber.delivery held.
void JobSubscriptions::deliver(Subscriber& subscriber, const v1::JobEvent& event) {
  subscriber.delivered = event.job().revision();
  subscriber.delivered_hint.store(subscriber.delivered);
  subscriber.delivering.store(std::this_thread::get_id());
  try {
    subscriber.callback(event);
  } catch (const std::exception& e) {
    // The publisher is a worker or another client's request: a watcher's
    // failure must not become theirs.
    fmt::print(stderr, "sonodem-server: a watcher of {} failed: {}\n", event.job().id(), e.what());
  }
  subscriber.delivering.store(std::thread::id{});
}

std::unique_ptr<Subscription> JobSubscriptions::subscribe(const std::string& job_id, std::int64_t since_revision,
                                                          JobEventCallback callback, const EventSource& source) {
  auto subscriber = std::make_shared<Subscriber>(std::move(callback), since_revision);
  // Held until the first event is delivered: a change published meanwhile
  // waits, then comes after it, or is skipped for being in it already.
  std::unique_lock delivery(subscriber->delivery);
  {
    std::lock_guard lock(mutex_);
    subscribers_[job_id].push_back(subscriber);
  }
  try {
    deliver(*subscriber, source(since_revision));
  } catch (...) {
    subscriber->active = false;
    delivery.unlock();
    remove(job_id, subscriber);
    throw;
  }
  delivery.unlock();
  return std::make_unique<Handle>(shared_from_this(), job_id, std::move(subscriber));
}

void JobSubscriptions::publish(const std::string& job_id, const EventSource& source) {
  std::vector<std::shared_ptr<Subscriber>> targets;
  std::int64_t since = std::numeric_limits<std::int64_t>::max();
  {
    std::lock_guard lock(mutex_);
    const auto it = subscribers_.find(job_id);
    if (it == subscribers_.end()) return;
    targets = it->second;
  }
  for (const auto& t : targets) since = std::min(since, t->delivered_hint.load());
  v1::JobEvent event;
  try {
    event = source(since);
  } catch (const std::exception& e) {
    fmt::print(stderr, "sonodem-server: watchers of {} not told of a change: {}\n", job_id, e.what());
    return;
  }
  for (const auto& t : targets) {
    std::lock_guard delivery(t->delivery);
    if (!t->active || event.job().revision() <= t->delivered) continue;
    // Samples are oldest first: when the first is new to this subscriber,
    // all are, and the event goes as it is.
    if (event.samples_size() == 0 || event.samples(0).revision() > t->delivered) {
      deliver(*t, event);
      continue;
    }
    v1::JobEvent own;
    *own.mutable_job() = event.job();
    for (const auto& s : event.samples()) {
      if (s.revision() > t->delivered) *own.add_samples() = s;
    }
    deliver(*t, own);
  }
}

void JobSubscriptions::remove(const std::string& job_id, const std::shared_ptr<Subscriber>& subscriber) {
  {
    std::lock_guard lock(mutex_);
    if (const auto it = subscribers_.find(job_id); it != subscribers_.end()) {
      auto& list = it->second;
      list.erase(std::remove(list.begin(), list.end(), subscriber), list.end());
      if (list.empty()) subscribers_.erase(it);
    }
  }
  if (subscriber->delivering.load() == std::this_thread::get_id()) {
    // Called from inside the callback: this thread holds the delivery lock.
    subscriber->active = false;
    return;
  }
  // Waits for a delivery in progress on another thread to end.
  std::lock_guard delivery(subscriber->delivery);
  subscriber->active = false;
}

}  // namespace sonodem::service
