// An acoustic-stage cache that lives in this process's memory: runs in one
// process that share their acoustic settings (the accuracy study's DEM-step
// and gamma ladders, `sonodem bench dem`'s thread counts) compute the stage
// once and replay it. Keys are the caller's; nothing is evicted, so it is
// for a bounded set of runs, not a server (which has the on-disk cache).
#pragma once

#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "acoustic_stage/acoustic_stage_record.hpp"

namespace sonodem {

class InMemoryAcousticStageCache final : public AcousticStageCache {
 public:
  std::optional<AcousticStageRecord> load(const std::string& key, const StopRequested& = {}) override {
    std::lock_guard lock(mutex_);
    const auto it = records_.find(key);
    if (it == records_.end()) return std::nullopt;
    return it->second;
  }
  void store(const std::string& key, const AcousticStageRecord& record) override {
    std::lock_guard lock(mutex_);
    records_[key] = record;
  }
  void release(const std::string&) override {}

 private:
  std::mutex mutex_;
  std::map<std::string, AcousticStageRecord> records_;
};

}  // namespace sonodem
