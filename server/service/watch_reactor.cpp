#include "service/watch_reactor.hpp"

#include "service/error_hygiene.hpp"

#include <utility>

#include "service/status_mapping.hpp"

namespace sonodem::service {
namespace {

// Merged samples kept while a write is in flight. A client that reads
// nothing for hours must not make the server hold an ever-growing event;
// beyond this the oldest go (the job keeps its newest samples, and a watch
// resumed with since_revision gets those).
constexpr int kMaxPendingSamples = 4096;

bool is_terminal(v1::JobState s) { return s == v1::SUCCEEDED || s == v1::FAILED || s == v1::CANCELLED; }

void merge_into(v1::JobEvent& pending, const v1::JobEvent& newer) {
  *pending.mutable_job() = newer.job();
  for (const auto& s : newer.samples()) *pending.add_samples() = s;
  if (const int excess = pending.samples_size() - kMaxPendingSamples; excess > 0) {
    pending.mutable_samples()->DeleteSubrange(0, excess);
  }
}

grpc::Status shutting_down() {
  return to_status(ServiceError(ErrorCode::kUnavailable, "the server is shutting down"));
}

// The client is gone; nobody reads this status.
grpc::Status client_left() { return grpc::Status(grpc::StatusCode::CANCELLED, "the client left the watch"); }

}  // namespace

// ---- WatchStreams --------------------------------------------------------

void WatchStreams::stop_all() {
  std::lock_guard lock(mutex_);
  stopped_ = true;
  for (WatchReactor* reactor : open_) reactor->stop();
}

bool WatchStreams::add(WatchReactor* reactor) {
  std::lock_guard lock(mutex_);
  if (stopped_) return false;
  open_.insert(reactor);
  return true;
}

void WatchStreams::remove(WatchReactor* reactor) {
  std::lock_guard lock(mutex_);
  open_.erase(reactor);
}

// ---- WatchReactor --------------------------------------------------------

WatchReactor* WatchReactor::start(JobBackend& jobs, WatchStreams& streams, const Caller& caller,
                                  const v1::WatchJobRequest& request) {
  auto* reactor = new WatchReactor(streams);
  // Registered before subscribing, so that a shutdown from here on reaches it.
  const bool open = streams.add(reactor);
  // The first event arrives inside subscribe(); gRPC holds a write started
  // before this handler returns until the stream is set up.
  const grpc::Status status = guarded([&] {
    require_job_id(request.job_id());
    auto subscription = jobs.subscribe(caller, request.job_id(), request.since_revision(),
                                       [reactor](const v1::JobEvent& event) { reactor->on_event(event); });
    std::lock_guard lock(reactor->mutex_);
    reactor->subscription_ = std::move(subscription);
  });
  if (!status.ok()) {
    std::lock_guard lock(reactor->mutex_);
    reactor->finish_locked(status);
  } else if (!open) {
    reactor->stop();
  }
  return reactor;
}

void WatchReactor::on_event(const v1::JobEvent& event) {
  std::lock_guard lock(mutex_);
  if (finished_ || cancelled_ || terminal_seen_) return;
  terminal_seen_ = is_terminal(event.job().state());
  if (!writing_) {
    write_locked(event);
  } else if (next_) {
    merge_into(*next_, event);
  } else {
    next_ = event;
  }
}

void WatchReactor::stop() {
  std::lock_guard lock(mutex_);
  stopping_ = true;
  if (!writing_ && !finished_) finish_locked(shutting_down());
}

void WatchReactor::OnWriteDone(bool ok) {
  std::lock_guard lock(mutex_);
  writing_ = false;
  if (!ok || cancelled_) return finish_locked(client_left());
  if (is_terminal(in_flight_.job().state())) return finish_locked(grpc::Status::OK);
  // At shutdown only a pending terminal event is still worth writing.
  if (next_ && (!stopping_ || is_terminal(next_->job().state()))) {
    v1::JobEvent event = std::move(*next_);
    next_.reset();
    return write_locked(std::move(event));
  }
  if (stopping_) finish_locked(shutting_down());
}

void WatchReactor::OnCancel() {
  // Only the subscription ends; the job is not touched.
  take_subscription().reset();
  std::lock_guard lock(mutex_);
  cancelled_ = true;
  if (!writing_ && !finished_) finish_locked(client_left());
}

void WatchReactor::OnDone() {
  streams_.remove(this);
  // Waits for a delivery in progress, so no callback can reach a deleted
  // reactor.
  take_subscription().reset();
  delete this;
}

void WatchReactor::write_locked(v1::JobEvent event) {
  make_public(*event.mutable_job());  // the job's error reads as every other error
  in_flight_ = std::move(event);
  writing_ = true;
  StartWrite(&in_flight_);
}

void WatchReactor::finish_locked(const grpc::Status& status) {
  if (finished_) return;
  finished_ = true;
  next_.reset();
  Finish(status);
}

// Taken under the lock, destroyed by the caller outside it: unsubscribing
// waits for a callback in progress, which takes the lock.
std::unique_ptr<Subscription> WatchReactor::take_subscription() {
  std::lock_guard lock(mutex_);
  return std::move(subscription_);
}

}  // namespace sonodem::service
