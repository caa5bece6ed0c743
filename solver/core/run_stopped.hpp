// Thrown by work that cannot simply return early when the run's stop flag
// is set: building a large random cluster before any stage exists, or
// waiting for another job's acoustic stage. run_simulation turns it into a
// cancelled run (RunReport::cancelled), so a caller sees an ordinary
// cancel, within a fraction of a second of the request, wherever the run was.
#pragma once

#include <functional>
#include <stdexcept>

namespace sonodem {

class RunStopped : public std::runtime_error {
 public:
  RunStopped() : std::runtime_error("the run was stopped before its stages began") {}
};

// Asked by long set-up loops every so often; empty means "never stop".
using StopRequested = std::function<bool()>;

}  // namespace sonodem
