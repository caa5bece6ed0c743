// A watcher's hold on one job's events: the callback it registered runs on
// every change of the job until the handle is destroyed.
#pragma once

#include <functional>

#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

// Called with the job as it is now and the progress samples since the
// previous call. Runs on the thread that made the change (a worker, a
// request's thread), so it must be quick and must not block.
using JobEventCallback = std::function<void(const v1::JobEvent&)>;

// Destroying the handle unsubscribes: once the destructor has returned, the
// callback is not running and never runs again (except when the handle is
// destroyed from inside its own callback; then that call is the last).
class Subscription {
 public:
  virtual ~Subscription() = default;
};

}  // namespace sonodem::service
