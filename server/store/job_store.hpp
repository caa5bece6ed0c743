// The durable job table: SQLite in WAL mode with a busy timeout, schema
// versioned (PRAGMA user_version) and migrated at open. Knows nothing of
// protobuf or gRPC: the job manager stores its messages as opaque blobs.
//
// Sweeps: a sweep parent (is_sweep) is never claimed by a worker; its
// children are ordinary jobs with parent_job_id set. The parent's state is
// derived from its children's states, in the same transaction as every
// change of a child's state (claim, transition, recovery, cancel), so the
// two can never disagree, not even across a crash.
//
// Thread safety: one JobStore is shared by all threads of the server; every
// method takes an internal mutex (SQLite connections are not to be used
// from two threads at once). Claims and transitions are single UPDATE ...
// RETURNING statements (or BEGIN IMMEDIATE transactions), so they are
// atomic even against another process using the same file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace sonodem::store {

// Numbers match sonodem.v1.JobState.
enum class JobState : int {
  kQueued = 1,
  kRunning = 2,
  kCancelling = 3,
  kSucceeded = 4,
  kFailed = 5,
  kCancelled = 6,
};
bool is_terminal(JobState state);

// The owner of every job of a server without authentication, and of every
// job stored before schema 3.
inline constexpr const char* kLocalOwner = "local";

class StoreError : public std::runtime_error {
 public:
  // What the failure says about the storage, so callers can answer "disk
  // full" or "store unavailable" instead of a bare internal error.
  enum class Kind {
    kOther,        // a logic or consistency error of this code or its input
    kDiskFull,     // SQLITE_FULL, or an I/O error with errno ENOSPC
    kUnwritable,   // read-only file or directory, I/O error, cannot open
    kDamaged,      // SQLITE_CORRUPT / SQLITE_NOTADB: the file is not a sound database
    kBusy,         // another connection held the lock past the busy timeout
  };
  explicit StoreError(const std::string& message, Kind kind = Kind::kOther)
      : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }
  // The storage itself failed (not a logic error): health should know.
  bool storage_failure() const {
    return kind_ == Kind::kDiskFull || kind_ == Kind::kUnwritable || kind_ == Kind::kDamaged;
  }

 private:
  Kind kind_;
};

struct JobRecord {
  std::string id;               // "job-000001", from seq
  std::int64_t seq = 0;         // insertion order, never reused
  JobState state = JobState::kQueued;
  std::int64_t revision = 0;    // +1 on every change (state or progress)
  std::string request_id;       // may be empty
  std::string name;
  std::string scene_json;       // the validated scene, canonical JSON; never changed after the insert
  std::int64_t create_time_ms = 0;  // unix ms; 0 = not set
  std::int64_t start_time_ms = 0;
  std::int64_t end_time_ms = 0;
  int attempts = 0;             // times a worker claimed it
  std::string progress_blob;    // opaque (serialized sonodem.v1.Progress)
  std::string error_blob;       // opaque (serialized sonodem.v1.ErrorStatus)
  std::string report_blob;      // opaque (effects, warnings: serialized)
  std::string result_file;      // file name inside the data dir; "" for a sweep parent
  // Sweeps (schema 2).
  bool is_sweep = false;        // a sweep parent: runs nothing, follows its children
  std::string parent_job_id;    // a sweep child: its parent; "" = none
  std::int64_t sweep_index = 0; // a sweep child: its place in the sweep, 0-based
  std::string sweep_point_blob; // a sweep child: its swept values (opaque)
  // Schema 3: the user the job belongs to; request_id is unique per owner.
  std::string owner = kLocalOwner;
};

struct NewJob {
  std::string name;
  std::string request_id;       // empty = no idempotency key; unique per owner
  std::string scene_json;
  std::int64_t now_ms = 0;
  std::string owner = kLocalOwner;  // a sweep's children always get the parent's
};

struct InsertResult {
  JobRecord job;
  bool inserted = false;        // false: request_id existed, job is that one
};

struct NewSweepChild {
  NewJob job;                   // request_id is ignored (only the parent has one)
  std::string sweep_point_blob;
};

struct SweepInsertResult {
  JobRecord parent;
  std::vector<JobRecord> children;  // in sweep_index order
  bool inserted = false;            // false: request_id existed; these are that sweep's
};

struct SweepCancelResult {
  JobRecord parent;
  // Children that were RUNNING and are now CANCELLING: their workers must
  // be told to stop. QUEUED children are CANCELLED at once.
  std::vector<std::string> stopping;
};

// Fields a transition may set; unset optionals leave the column alone.
struct TransitionFields {
  std::optional<std::int64_t> start_time_ms;
  std::optional<std::int64_t> end_time_ms;
  std::optional<std::string> progress_blob;
  std::optional<std::string> error_blob;
  std::optional<std::string> report_blob;
  std::optional<int> attempts;  // e.g. a drain hands the attempt back
};

struct RecoveryReport {
  std::vector<std::string> requeued;  // were RUNNING, now QUEUED
  std::vector<std::string> failed;    // attempts exhausted, now FAILED
  std::vector<std::string> cancelled; // were CANCELLING: the cancel stands
};

class JobStore {
 public:
  static constexpr int kSchemaVersion = 3;

  // Opens or creates the database; sets WAL, busy_timeout, foreign keys;
  // migrates an older schema; refuses (StoreError) a newer one.
  explicit JobStore(const std::filesystem::path& db_path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  int schema_version();
  std::string journal_mode();  // "wal"

  // PRAGMA quick_check: "ok", or the problems it found (one a line). Throws
  // StoreError when the check itself cannot run.
  std::string quick_check();

  // Ids never come back, even after jobs.sqlite was deleted and created
  // again: the next insert gets a seq above `floor` (the caller's stored
  // high-water mark, or the highest id among the result files). Lowers
  // nothing. Writes sqlite_sequence (AUTOINCREMENT's own table), no schema
  // change.
  void raise_id_floor(std::int64_t floor);
  std::int64_t highest_seq();  // the highest seq ever handed out (0: none)
  // Called inside every insert's transaction, before its commit, with the
  // highest seq it allocated; a throw rolls the insert back. The manager
  // records its high-water mark here, so no id is used before it is
  // recorded outside the database.
  void set_id_reservation(std::function<void(std::int64_t)> reserve);

  // Told about the store's writes: "" after a transaction that changed rows
  // committed, the reason after one failed because of the storage (disk
  // full, read-only, I/O error, damaged file). Set once, before the store
  // is shared; a success is told with the store's lock held, so the
  // listener must not call back into the store.
  void set_write_listener(std::function<void(const std::string&)> listener);
  // One small write that changes nothing (user_version rewritten with its
  // own value), to learn whether writes work again; throws StoreError.
  void probe_write();

  // Inserts a QUEUED job (revision 1, result_file "<id>.h5"). If request_id
  // is non-empty and already used, inserts nothing and returns that job
  // with inserted = false (the caller compares scenes).
  InsertResult insert_queued(const NewJob& job);
  std::optional<JobRecord> get(const std::string& id);
  // The owner's job with this request_id (request ids are per owner).
  std::optional<JobRecord> find_by_request_id(const std::string& request_id,
                                              const std::string& owner = kLocalOwner);

  // Inserts a sweep in one transaction: the parent (QUEUED, is_sweep, no
  // result file) and its children (QUEUED, parent_job_id, sweep_index 0..n-1
  // in the order given, result_file "<id>.h5"). A used request_id inserts
  // nothing and returns that job and its children with inserted = false.
  // Throws StoreError for an empty child list.
  SweepInsertResult insert_sweep(const NewJob& parent, const std::vector<NewSweepChild>& children);
  // A parent's children in sweep_index order (empty for any other job).
  std::vector<JobRecord> children(const std::string& parent_id);
  // Cancels a sweep in one transaction: the parent becomes CANCELLING (its
  // error set to parent_error_blob), QUEUED children CANCELLED
  // (child_error_blob, end time now), RUNNING children CANCELLING; the
  // parent is CANCELLED as soon as no child is left running. A parent that
  // has ended is returned as it is. nullopt: no such job, or not a sweep.
  std::optional<SweepCancelResult> cancel_sweep(const std::string& parent_id, std::int64_t now_ms,
                                                const std::string& child_error_blob,
                                                const std::string& parent_error_blob);

  // Atomically takes the oldest QUEUED job that is not a sweep parent:
  // RUNNING, attempts + 1, start_time_ms = now, revision + 1 (and its
  // parent's state follows). nullopt when none is queued. With
  // max_running_per_owner > 0, skips the jobs of owners who have that many
  // RUNNING or CANCELLING already (they wait, in order, for their turn).
  std::optional<JobRecord> claim_next(std::int64_t now_ms, int max_running_per_owner = 0);

  // Compare-and-set of the state: applies only if the current state is one
  // of `from`; revision + 1. Returns the updated record, or nullopt (job
  // missing or in another state, or a sweep parent: its state is derived).
  // A sweep child's parent follows in the same transaction.
  std::optional<JobRecord> transition(const std::string& id, const std::vector<JobState>& from,
                                      JobState to, const TransitionFields& fields = {});
  // Stores the latest progress (no state change); revision is set to the
  // given value if higher. Returns false if the job does not exist.
  bool update_progress(const std::string& id, std::int64_t revision,
                       const std::string& progress_blob);

  // Newest first; only seq < before_seq (0 = from the newest); states empty
  // = all; owner nullopt = everyone's. At most limit rows.
  std::vector<JobRecord> list(const std::vector<JobState>& states, std::int64_t before_seq,
                              int limit, const std::optional<std::string>& owner = std::nullopt);
  // runnable_only leaves sweep parents out (they occupy no queue place or
  // worker of their own): what per-user quotas count.
  std::int64_t count(const std::vector<JobState>& states, const std::optional<std::string>& owner = std::nullopt,
                     bool runnable_only = false);

  // At server start: jobs left RUNNING by a crash go back to QUEUED if their
  // attempts < max_attempts, else FAILED with failed_error_blob; jobs left
  // CANCELLING become CANCELLED. end_time_ms = now for those that end.
  // Then every sweep parent that has not ended is derived again from its
  // children.
  RecoveryReport recover_interrupted(int max_attempts, std::int64_t now_ms,
                                     const std::string& failed_error_blob,
                                     const std::string& cancelled_error_blob);

 private:
  // Derives a sweep parent's state, start and end time from its children
  // and raises its revision (a child changed); inside the caller's
  // transaction, with mutex_ held. An ended parent is left alone.
  void refresh_parent_locked(const std::string& parent_id);
  // sqlite3_commit_hook: a commit that changed rows tells the listener.
  static int on_commit(void* self);
  // A write failed: tells the listener if the storage is the cause.
  void note_write_failure(const StoreError& e);

  std::mutex mutex_;
  sqlite3* db_ = nullptr;
  std::function<void(std::int64_t)> reserve_ids_;
  std::function<void(const std::string&)> write_listener_;
  std::int64_t changes_at_last_commit_ = 0;  // sqlite3_total_changes64 at the last commit
};

}  // namespace sonodem::store
