// Wall-clock time for tests that print or bound how long a case took.
#pragma once

#include <chrono>

namespace sonodem::test_support {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace sonodem::test_support
