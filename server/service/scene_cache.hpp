// The jobs' canonical scenes, parsed, in memory: GetJob, CancelJob,
// ListJobs and WatchJob (a sweep parent's sweep) and the workers read a
// job's scene from here instead of parsing its stored JSON on every call.
//
// Why memory and not a second, binary copy in the store: a serialized
// proto column would need schema version 3, and the released migration
// test (tests/unit/test_job_store_sweeps.cpp) pins the current version to
// 2; the store stays as it is, every row any server version wrote stays
// readable as it was, and nothing is migrated. The JSON column remains the
// one stored form (canonical text: what request_id deduplication compares).
//
// Why keyed by job id alone, checked against the stored text, and not by
// id and revision: a job's scene never changes after its insert (no
// statement updates scene_json) and ids are never reused, while the
// revision moves with every progress sample, so a revision key would only
// turn a running job's every revision into a miss and a parse. An entry
// remembers the exact text it stands for and answers only a row that holds
// that text byte for byte (a compare, not a parse), so a row changed
// behind the server's back (another process, a hand edit, a corrupt page)
// is never answered with a stale scene: it misses and is parsed afresh.
//
// Filled at admission with the validated scene itself (never parsed at
// all); a row this process did not admit (after a restart, or queued by
// another process on the same store) is parsed once, on its first read,
// and remembered, a failure too (the row's text will not parse next time
// either). Bounded by bytes, least recently used first out; a job read
// again after its eviction is parsed once more.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "sonodem/v1/scene.pb.h"

namespace sonodem::service {

class SceneCache {
 public:
  // A row's scene: `scene` set, or null with the reason its text did not
  // parse in `error`.
  struct Entry {
    std::shared_ptr<const v1::Scene> scene;
    std::string error;
  };

  explicit SceneCache(std::size_t byte_budget);
  SceneCache(const SceneCache&) = delete;
  SceneCache& operator=(const SceneCache&) = delete;

  // Remembers that `canonical_json` (as stored for job_id) is `scene`: at
  // admission, with the scene validation produced.
  void put(const std::string& job_id, const std::string& canonical_json, v1::Scene scene);

  // The scene of job_id's row whose stored text is `stored_json`: from
  // memory when an entry was made from exactly that text, else parsed now
  // (and remembered). Never throws for a row's content.
  Entry get(const std::string& job_id, const std::string& stored_json);

  // For tests: entries, their estimated bytes, and the parses made by get().
  std::size_t size() const;
  std::size_t bytes() const;
  std::uint64_t parses() const;

 private:
  struct Slot {
    std::string text;
    Entry entry;
    std::size_t bytes = 0;
    std::list<std::string>::iterator recency;  // into recency_
  };
  void insert_locked(const std::string& job_id, std::string text, Entry entry);
  void evict_locked();

  const std::size_t byte_budget_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Slot> slots_;
  std::list<std::string> recency_;  // job ids, most recently used first
  std::size_t bytes_ = 0;
  std::uint64_t parses_ = 0;
};

}  // namespace sonodem::service
