// The watchers of each job and the delivery of its changes to them: the
// job manager publishes after every revision change, and each subscriber
// gets an event with the job and the samples it has not had yet.
//
// Delivery happens on the publishing thread, with none of the manager's
// locks held. Each subscriber is called once at a time and only with
// revisions newer than the last it got, so two threads publishing the same
// job at once cannot reorder its events (the older one is skipped; its
// samples ride with the newer one).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "service/subscription.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

class JobSubscriptions : public std::enable_shared_from_this<JobSubscriptions> {
 public:
  // The job's event now, with the samples after since_revision. Throws
  // (e.g. ServiceError NOT_FOUND) when there is no such job.
  using EventSource = std::function<v1::JobEvent(std::int64_t since_revision)>;

  // Made through make_shared: a handle keeps the registry alive, so it may
  // outlive the manager that published into it.
  static std::shared_ptr<JobSubscriptions> create();

  // Registers `callback` for job_id and calls it with source(since_revision)
  // before returning, whatever that event's revision; later calls bring
  // only revisions above it. What the source throws is passed on, and then
  // nothing stays registered.
  std::unique_ptr<Subscription> subscribe(const std::string& job_id, std::int64_t since_revision,
                                          JobEventCallback callback, const EventSource& source);

  // Tells job_id's subscribers about a change. Asks the source only when
  // there is a subscriber; a source that throws is reported on stderr (the
  // change itself has happened, and the next one will be told).
  void publish(const std::string& job_id, const EventSource& source);

 private:
  struct Subscriber;
  class Handle;
  JobSubscriptions() = default;
  static void deliver(Subscriber& subscriber, const v1::JobEvent& event);
  void remove(const std::string& job_id, const std::shared_ptr<Subscriber>& subscriber);

  std::mutex mutex_;  // guards subscribers_ only; never held while calling out
  std::map<std::string, std::vector<std::shared_ptr<Subscriber>>> subscribers_;
};

}  // namespace sonodem::service
