#include "service/scene_cache.hpp"

#include <utility>

#include "io/scene_codec.hpp"

namespace sonodem::service {
namespace {

// A rough size of an entry: its text, the parsed message and the map's and
// list's nodes. Only the budget needs it, so rough is enough.
std::size_t estimate_bytes(const std::string& text, const SceneCache::Entry& entry) {
  constexpr std::size_t kOverhead = 256;
  std::size_t n = kOverhead + text.size() + entry.error.size();
  if (entry.scene) n += entry.scene->SpaceUsedLong();
  return n;
}

}  // namespace

SceneCache::SceneCache(std::size_t byte_budget) : byte_budget_(byte_budget) {}

void SceneCache::put(const std::string& canonical_json, v1::Scene scene) {
  Entry entry{std::make_shared<const v1::Scene>(std::move(scene)), {}};
  std::lock_guard lock(mutex_);
  insert_locked(canonical_json, std::move(entry));
}

SceneCache::Entry SceneCache::get(const std::string& stored_json) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = slots_.find(stored_json); it != slots_.end()) {
      recency_.splice(recency_.begin(), recency_, it->second.recency);
      return it->second.entry;
    }
  }
  // Parsed without the lock held; two readers of one new text may both
  // parse it, and the second insert replaces the first with its equal.
  Entry entry;
  try {
    entry.scene = std::make_shared<const v1::Scene>(io::parse_scene_json(stored_json));
  } catch (const std::exception& e) {
    entry.error = e.what();
  }
  std::lock_guard lock(mutex_);
  ++parses_;
  insert_locked(stored_json, entry);
  return entry;
}

void SceneCache::insert_locked(const std::string& text, Entry entry) {
  const std::size_t bytes = estimate_bytes(text, entry);
  if (auto it = slots_.find(text); it != slots_.end()) {
    bytes_ -= it->second.bytes;
    recency_.erase(it->second.recency);
    slots_.erase(it);
  }
  if (bytes > byte_budget_) return;  // larger than the whole budget: not kept
  const auto it = slots_.emplace(text, Slot{std::move(entry), bytes, {}}).first;
  recency_.push_front(&it->first);  // map keys stay put while their node lives
  it->second.recency = recency_.begin();
  bytes_ += bytes;
  evict_locked();
}

void SceneCache::evict_locked() {
  while (bytes_ > byte_budget_ && !recency_.empty()) {
    const auto it = slots_.find(*recency_.back());
    bytes_ -= it->second.bytes;
    slots_.erase(it);
    recency_.pop_back();
  }
}

std::size_t SceneCache::size() const {
  std::lock_guard lock(mutex_);
  return slots_.size();
}

std::size_t SceneCache::bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

std::uint64_t SceneCache::parses() const {
  std::lock_guard lock(mutex_);
  return parses_;
}

}  // namespace sonodem::service
