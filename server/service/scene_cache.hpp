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
// Why keyed by the stored text itself, not by job id and revision: the
// canonical text is the scene's identity (equal text, equal scene; prepare()
// prints it deterministically), and a job's text never changes after its
// insert while its revision moves with every progress sample. So an entry
// can be made before the row exists (no moment in which a worker claims a
// job whose admission has not cached it yet), jobs with the same scene share
// one entry, and a row changed behind the server's back (another process,
// a hand edit, a damaged page) can never be answered with a stale scene: its
// new text finds no entry, or the entry of exactly what it now says. A
// lookup hashes and compares the text (a few kB), never parses it.
//
// Filled at admission with the validated scene itself (never parsed at
// all); a text this process did not admit (after a restart, or queued by
// another process on the same store) is parsed once, on its first read,
// and remembered, a failure too (that text will not parse next time
// either). Bounded by bytes, least recently used first out; a scene read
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

  // Remembers that `canonical_json` is `scene`: at admission, before the
  // row is inserted, with the scene validation produced.
  void put(const std::string& canonical_json, v1::Scene scene);

  // The scene a row whose stored text is `stored_json` holds: from memory
  // when an entry was made from exactly that text, else parsed now (and
  // remembered). Never throws for a row's content.
  Entry get(const std::string& stored_json);

  // For tests: entries, their estimated bytes, and the parses made by get().
  std::size_t size() const;
  std::size_t bytes() const;
  std::uint64_t parses() const;

 private:
  struct Slot {
    Entry entry;
    std::size_t bytes = 0;
    std::list<const std::string*>::iterator recency;  // into recency_
  };
  void insert_locked(const std::string& text, Entry entry);
  void evict_locked();

  const std::size_t byte_budget_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Slot> slots_;  // by the stored text
  std::list<const std::string*> recency_;        // slots_' keys, most recently used first
  std::size_t bytes_ = 0;
  std::uint64_t parses_ = 0;
};

}  // namespace sonodem::service
