#pragma once

#include <thread>

namespace sonodem::test_support {

template <class Pred>
v1::Job wait_for_job(v1::SimulationService::Stub& stub, const std::string& id, Pred predicate,
                     std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  v1::Job job = get_job(stub, id);
  while (!predicate(job) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    job = get_job(stub, id);
  }
  return job;
}

}  // namespace sonodem::test_support
