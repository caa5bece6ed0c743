// Whether the server can do its work, for gRPC's health service: SERVING
// unless one of these holds, NOT_SERVING (with the reasons) while any does.
//
//   kStoreDamaged     PRAGMA quick_check failed at start (until a restart)
//   kStoreWrites      the last store write failed (disk full, read-only,
//                     I/O error); cleared by the next write that succeeds
//   kDiskLow          the data dir has less free space than
//                     --min-free-disk-gib: no job is claimed, no submit taken
//   kRecoveryPending  the start's recovery of interrupted jobs could not be
//                     written: read-only until it can be
//   kDraining         SIGTERM: the server is stopping
//
// Knows nothing of gRPC: main.cpp passes a listener that sets the status.
#pragma once

#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace sonodem::service {

class StoreHealth {
 public:
  enum class Condition { kStoreDamaged, kStoreWrites, kDiskLow, kRecoveryPending, kDraining };
  // serving, and when not serving why (the reasons, "; "-separated).
  using Listener = std::function<void(bool serving, const std::string& reason)>;

  // Called at once with the current state, then at every change of
  // `serving` or of the reason, one call at a time.
  void set_listener(Listener listener);
  // reason "" clears the condition.
  void set(Condition condition, const std::string& reason);
  bool holds(Condition condition) const;
  std::string reason(Condition condition) const;  // "" when it does not hold
  bool serving() const;

 private:
  std::string reasons_locked() const;
  void notify_locked();

  mutable std::mutex mutex_;
  std::map<Condition, std::string> conditions_;
  Listener listener_;
  bool reported_ = false;
  bool reported_serving_ = false;
  std::string reported_reason_;
};

}  // namespace sonodem::service
