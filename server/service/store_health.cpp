#include "service/store_health.hpp"

namespace sonodem::service {

void StoreHealth::set_listener(Listener listener) {
  std::lock_guard lock(mutex_);
  listener_ = std::move(listener);
  reported_ = false;
  notify_locked();
}

void StoreHealth::set(Condition condition, const std::string& reason) {
  std::lock_guard lock(mutex_);
  if (reason.empty()) {
    conditions_.erase(condition);
  } else {
    conditions_[condition] = reason;
  }
  notify_locked();
}

bool StoreHealth::holds(Condition condition) const {
  std::lock_guard lock(mutex_);
  return conditions_.contains(condition);
}

std::string StoreHealth::reason(Condition condition) const {
  std::lock_guard lock(mutex_);
  const auto it = conditions_.find(condition);
  return it == conditions_.end() ? std::string() : it->second;
}

bool StoreHealth::serving() const {
  std::lock_guard lock(mutex_);
  return conditions_.empty();
}

std::string StoreHealth::reasons_locked() const {
  std::string out;
  for (const auto& [condition, reason] : conditions_) out += (out.empty() ? "" : "; ") + reason;
  return out;
}

void StoreHealth::notify_locked() {
  // Under the lock, so two changes can never reach the listener out of
  // order; the listener only sets gRPC's status and logs.
  const bool serving = conditions_.empty();
  const std::string reason = reasons_locked();
  if (reported_ && serving == reported_serving_ && reason == reported_reason_) return;
  reported_ = true;
  reported_serving_ = serving;
  reported_reason_ = reason;
  if (listener_) listener_(serving, reason);
}

}  // namespace sonodem::service
