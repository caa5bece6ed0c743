// WatchJob's stream: the job's current event first, then one event per
// change, until the job ends. Fed by the backend's subscription, so no
// thread waits per watcher and nothing polls.
//
// One write is in flight at a time. Events that arrive meanwhile are
// merged into one pending event: the newest job state, with every progress
// sample of the merged events in order. A slow client thus gets fewer
// events, never the same sample twice, and always the terminal state,
// after which the stream ends OK.
//
// A client that leaves (cancel, deadline, lost connection) unsubscribes and
// nothing else: the job runs on. At shutdown, WatchStreams::stop_all ends
// every open stream with UNAVAILABLE (a terminal event already pending is
// still written, and the stream then ends OK).
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <mutex>
#include <optional>
#include <set>

#include "service/job_backend.hpp"
#include "service/subscription.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

class WatchReactor;

// The open watch streams, for shutdown.
class WatchStreams {
 public:
  // Ends every open stream with UNAVAILABLE, and every stream opened
  // afterwards after its first event.
  void stop_all();

 private:
  friend class WatchReactor;
  bool add(WatchReactor* reactor);  // false once stopped
  void remove(WatchReactor* reactor);

  std::mutex mutex_;  // taken before a reactor's own lock, never after
  std::set<WatchReactor*> open_;
  bool stopped_ = false;
};

class WatchReactor final : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  // Subscribes and starts the stream; a failure (no such job, an empty id)
  // finishes it with that status. gRPC owns the reactor; it deletes itself
  // in OnDone.
  static WatchReactor* start(JobBackend& jobs, WatchStreams& streams, const Caller& caller,
                             const v1::WatchJobRequest& request);

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  friend class WatchStreams;
  explicit WatchReactor(WatchStreams& streams) : streams_(streams) {}
  void on_event(const v1::JobEvent& event);  // from the subscription, on any thread
  void stop();                               // the server is shutting down
  // With mutex_ held: writes `event` now (no write is in flight).
  void write_locked(v1::JobEvent event);
  void finish_locked(const grpc::Status& status);
  std::unique_ptr<Subscription> take_subscription();

  WatchStreams& streams_;
  std::mutex mutex_;
  std::unique_ptr<Subscription> subscription_;
  v1::JobEvent in_flight_;             // gRPC reads it until OnWriteDone
  bool writing_ = false;
  std::optional<v1::JobEvent> next_;   // merged events waiting for the write in flight
  bool terminal_seen_ = false;         // the terminal event is written or pending: nothing follows
  bool stopping_ = false;              // finish with UNAVAILABLE once the write in flight is done
  bool cancelled_ = false;             // the client left: finish once the write in flight is done
  bool finished_ = false;
};

}  // namespace sonodem::service
