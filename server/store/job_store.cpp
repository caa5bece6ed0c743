#include "store/job_store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <iterator>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace sonodem::store {
namespace {

// One step per schema version: kMigrations[i] takes user_version i to i + 1.
// Append a step for a new version (and raise kSchemaVersion); never edit a
// released step, databases in the field have already run it. CREATE TABLE
// is deliberately without IF NOT EXISTS: a database whose user_version does
// not describe its tables must fail loudly rather than be half-migrated.
constexpr std::string_view kMigrations[] = {
    // 0 -> 1: the jobs table.
    // - seq AUTOINCREMENT: a deleted job's number is never handed out again,
    //   so an id seen once by a client always means the same job.
    // - id is filled right after the insert (it derives from seq), hence
    //   nullable; UNIQUE still holds.
    // - request_id NULL = no idempotency key; UNIQUE allows many NULLs.
    // - blobs are NOT NULL with x'' meaning "not set", so readers need no
    //   NULL case.
    R"sql(
CREATE TABLE jobs (
  seq            INTEGER PRIMARY KEY AUTOINCREMENT,
  id             TEXT UNIQUE,
  state          INTEGER NOT NULL CHECK (state BETWEEN 1 AND 6),
  revision       INTEGER NOT NULL DEFAULT 1,
  request_id     TEXT UNIQUE,
  name           TEXT NOT NULL DEFAULT '',
  scene_json     TEXT NOT NULL,
  create_time_ms INTEGER NOT NULL DEFAULT 0,
  start_time_ms  INTEGER NOT NULL DEFAULT 0,
  end_time_ms    INTEGER NOT NULL DEFAULT 0,
  attempts       INTEGER NOT NULL DEFAULT 0,
  progress       BLOB NOT NULL DEFAULT x'',
  error          BLOB NOT NULL DEFAULT x'',
  report         BLOB NOT NULL DEFAULT x'',
  result_file    TEXT NOT NULL DEFAULT ''
) STRICT;
-- claim_next (oldest QUEUED) and filtered listing (newest first).
CREATE INDEX jobs_state_seq ON jobs (state, seq);
)sql",
    // 1 -> 2: sweeps. Existing jobs become plain jobs (no parent, not a
    // sweep) through the defaults.
    // - is_sweep: a parent; claim_next never takes one.
    // - parent_job_id references the parent's id (UNIQUE); NULL = none.
    //   A REFERENCES column added by ALTER TABLE must default to NULL.
    // - sweep_index orders a parent's children; sweep_point holds a child's
    //   swept values (opaque, like the other blobs).
    R"sql(
ALTER TABLE jobs ADD COLUMN is_sweep INTEGER NOT NULL DEFAULT 0 CHECK (is_sweep IN (0, 1));
ALTER TABLE jobs ADD COLUMN parent_job_id TEXT REFERENCES jobs (id);
ALTER TABLE jobs ADD COLUMN sweep_index INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN sweep_point BLOB NOT NULL DEFAULT x'';
-- children() and the parent's derivation: a parent's children in order.
CREATE INDEX jobs_parent ON jobs (parent_job_id, sweep_index);
)sql",
    // 2 -> 3: every job has an owner, and request_id is unique per owner.
    // - owner: the authenticated user; jobs from before authentication
    //   belong to 'local', the user of a server without --auth-tokens.
    // - SQLite cannot drop the column constraint UNIQUE(request_id), and a
    //   table rebuild would have to switch foreign keys off outside this
    //   migration's transaction (parent_job_id references jobs itself). So
    //   the key moves to a new column, owner_request_id, unique with owner
    //   through an index; request_id is set NULL everywhere and is never
    //   written again (its UNIQUE allows any number of NULLs).
    // - jobs_owner_state_seq: the per-user listing, counts and quotas.
    R"sql(
ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT 'local';
ALTER TABLE jobs ADD COLUMN owner_request_id TEXT;
UPDATE jobs SET owner_request_id = request_id, request_id = NULL;
CREATE UNIQUE INDEX jobs_owner_request ON jobs (owner, owner_request_id);
CREATE INDEX jobs_owner_state_seq ON jobs (owner, state, seq);
)sql",
};
static_assert(std::size(kMigrations) == static_cast<std::size_t>(JobStore::kSchemaVersion),
              "one migration step per schema version");

// The column order read_record() expects; every query that yields jobs
// selects (or returns) exactly this list.
constexpr std::string_view kJobColumns =
    "seq, id, state, revision, owner_request_id, name, scene_json, create_time_ms, start_time_ms, "
    "end_time_ms, attempts, progress, error, report, result_file, is_sweep, parent_job_id, "
    "sweep_index, sweep_point, owner";

constexpr int kBusyTimeoutMs = 5000;

StoreError::Kind kind_of(sqlite3* db) {
  const int code = sqlite3_extended_errcode(db);
  // An I/O error's errno says whether the disk was simply full.
  if ((code & 0xff) == SQLITE_FULL || sqlite3_system_errno(db) == ENOSPC) return StoreError::Kind::kDiskFull;
  switch (code & 0xff) {
    case SQLITE_READONLY:
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
      return StoreError::Kind::kUnwritable;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return StoreError::Kind::kDamaged;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return StoreError::Kind::kBusy;
    default:
      return StoreError::Kind::kOther;
  }
}

[[noreturn]] void throw_sqlite(sqlite3* db, std::string_view step) {
  const StoreError::Kind kind = kind_of(db);
  throw StoreError(fmt::format("job store: {}: {} (sqlite code {}){}", step, sqlite3_errmsg(db),
                               sqlite3_extended_errcode(db),
                               kind == StoreError::Kind::kDiskFull ? " [disk full]" : ""),
                   kind);
}

std::string job_id_for(std::int64_t seq) { return fmt::format("job-{:06d}", seq); }

// "?,?,?" for an IN list; the values themselves are always bound.
std::string placeholders(std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) out += i == 0 ? "?" : ",?";
  return out;
}

// A prepared statement, finalized on scope exit. Binding is positional and
// sequential (bind() takes the next parameter), which keeps call sites in
// the same order as the SQL text.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql, std::string_view step) : db_(db), step_(step) {
    if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr) !=
        SQLITE_OK) {
      throw_sqlite(db, fmt::format("{} (prepare)", step));
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(std::int64_t value) {
    check_bind(sqlite3_bind_int64(stmt_, ++next_param_, value));
    return *this;
  }
  Statement& bind(JobState state) { return bind(static_cast<std::int64_t>(state)); }
  Statement& bind_text(std::string_view text) {
    // A null pointer would bind NULL; "" keeps empty text as ''.
    const char* data = text.data() != nullptr ? text.data() : "";
    check_bind(sqlite3_bind_text64(stmt_, ++next_param_, data, text.size(),
                                   SQLITE_TRANSIENT, SQLITE_UTF8));
    return *this;
  }
  // Empty text binds NULL: used for request_id, where NULL means "none".
  Statement& bind_text_or_null(std::string_view text) {
    if (text.empty()) {
      check_bind(sqlite3_bind_null(stmt_, ++next_param_));
      return *this;
    }
    return bind_text(text);
  }
  // A zero-length blob is bound as x'', not NULL (SQLite binds NULL for a
  // null pointer). Callers that mean "leave alone" use bind_optional_blob.
  Statement& bind_blob(std::string_view bytes) {
    const char* data = bytes.data() != nullptr ? bytes.data() : "";
    check_bind(sqlite3_bind_blob64(stmt_, ++next_param_, data, bytes.size(), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind_optional_blob(const std::optional<std::string>& bytes) {
    if (!bytes) {
      check_bind(sqlite3_bind_null(stmt_, ++next_param_));
      return *this;
    }
    return bind_blob(*bytes);
  }
  template <typename T>
  Statement& bind_optional(const std::optional<T>& value) {
    if (!value) {
      check_bind(sqlite3_bind_null(stmt_, ++next_param_));
      return *this;
    }
    return bind(static_cast<std::int64_t>(*value));
  }
  Statement& bind_states(const std::vector<JobState>& states) {
    for (JobState s : states) bind(s);
    return *this;
  }

  // True while a row is available; false once the statement is done, and
  // from then on without stepping again: sqlite3_step after SQLITE_DONE
  // silently resets and re-runs the statement (a second UPDATE/INSERT).
  bool step() {
    if (done_) return false;
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) {
      done_ = true;
      return false;
    }
    throw_sqlite(db_, step_);
  }
  // Runs a statement that may return rows (RETURNING) to completion: with
  // RETURNING the change is applied on the first step but only finishes,
  // and in autocommit mode commits, when the statement reaches DONE.
  void run_to_end() {
    while (step()) {
    }
  }

  std::int64_t column_int64(int col) { return sqlite3_column_int64(stmt_, col); }
  std::string column_text(int col) {
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    const int size = sqlite3_column_bytes(stmt_, col);
    return text != nullptr ? std::string(text, static_cast<std::size_t>(size)) : std::string();
  }
  std::string column_blob(int col) {
    // sqlite3_column_blob first, then _bytes: the order SQLite documents.
    const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt_, col));
    const int size = sqlite3_column_bytes(stmt_, col);
    return data != nullptr ? std::string(data, static_cast<std::size_t>(size)) : std::string();
  }

 private:
  void check_bind(int rc) {
    if (rc != SQLITE_OK) throw_sqlite(db_, fmt::format("{} (bind #{})", step_, next_param_));
  }

  sqlite3* db_;
  std::string step_;
  sqlite3_stmt* stmt_ = nullptr;
  int next_param_ = 0;
  bool done_ = false;
};

void exec(sqlite3* db, std::string_view sql, std::string_view step) {
  // sqlite3_exec runs every statement of a multi-statement script; it is
  // used only for fixed SQL without values (transaction control, schema).
  const std::string sql_text(sql);
  if (sqlite3_exec(db, sql_text.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
    throw_sqlite(db, step);
  }
}

// BEGIN IMMEDIATE takes the write lock up front (waiting through the busy
// timeout), so reads inside the transaction cannot be invalidated by another
// connection's commit: a deferred transaction that reads and then writes
// would instead fail at once with SQLITE_BUSY(_SNAPSHOT). Rolls back unless
// commit() was reached.
class ImmediateTransaction {
 public:
  ImmediateTransaction(sqlite3* db, std::string_view step) : db_(db), step_(step) {
    exec(db_, "BEGIN IMMEDIATE", fmt::format("{} (begin)", step_));
  }
  ~ImmediateTransaction() {
    // Best effort: we are already unwinding from the real error.
    if (!committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  ImmediateTransaction(const ImmediateTransaction&) = delete;
  ImmediateTransaction& operator=(const ImmediateTransaction&) = delete;

  void commit() {
    exec(db_, "COMMIT", fmt::format("{} (commit)", step_));
    committed_ = true;
  }

 private:
  sqlite3* db_;
  std::string step_;
  bool committed_ = false;
};

JobState state_from_column(std::int64_t value) {
  if (value < static_cast<int>(JobState::kQueued) || value > static_cast<int>(JobState::kCancelled)) {
    throw StoreError(fmt::format("job store: invalid job state {} in database", value));
  }
  return static_cast<JobState>(value);
}

// Reads one row laid out as kJobColumns.
JobRecord read_record(Statement& stmt) {
  JobRecord r;
  r.seq = stmt.column_int64(0);
  r.id = stmt.column_text(1);
  r.state = state_from_column(stmt.column_int64(2));
  r.revision = stmt.column_int64(3);
  r.request_id = stmt.column_text(4);  // NULL reads as ""
  r.name = stmt.column_text(5);
  r.scene_json = stmt.column_text(6);
  r.create_time_ms = stmt.column_int64(7);
  r.start_time_ms = stmt.column_int64(8);
  r.end_time_ms = stmt.column_int64(9);
  r.attempts = static_cast<int>(stmt.column_int64(10));
  r.progress_blob = stmt.column_blob(11);
  r.error_blob = stmt.column_blob(12);
  r.report_blob = stmt.column_blob(13);
  r.result_file = stmt.column_text(14);
  r.is_sweep = stmt.column_int64(15) != 0;
  r.parent_job_id = stmt.column_text(16);  // NULL reads as ""
  r.sweep_index = stmt.column_int64(17);
  r.sweep_point_blob = stmt.column_blob(18);
  r.owner = stmt.column_text(19);
  return r;
}

// Runs a statement expected to yield at most one job row, to completion.
std::optional<JobRecord> single_record(Statement& stmt) {
  std::optional<JobRecord> out;
  if (stmt.step()) out = read_record(stmt);
  stmt.run_to_end();
  return out;
}

std::int64_t single_int(sqlite3* db, std::string_view sql, std::string_view step) {
  Statement stmt(db, sql, step);
  if (!stmt.step()) throw StoreError(fmt::format("job store: {}: no result", step));
  const std::int64_t value = stmt.column_int64(0);
  stmt.run_to_end();
  return value;
}

// Ids of the rows an UPDATE ... RETURNING seq, id touched, oldest first
// (RETURNING itself yields rows in no defined order).
std::vector<std::string> returned_ids(Statement& stmt) {
  std::vector<std::pair<std::int64_t, std::string>> rows;
  while (stmt.step()) rows.emplace_back(stmt.column_int64(0), stmt.column_text(1));
  std::sort(rows.begin(), rows.end());
  std::vector<std::string> ids;
  ids.reserve(rows.size());
  for (auto& row : rows) ids.push_back(std::move(row.second));
  return ids;
}

void configure_connection(sqlite3* db) {
  // First, so that every later step (the journal mode switch included)
  // waits for another process's lock instead of failing with SQLITE_BUSY.
  if (sqlite3_busy_timeout(db, kBusyTimeoutMs) != SQLITE_OK) throw_sqlite(db, "busy_timeout");

  // WAL: readers never block the writer, and a commit is one append to the
  // -wal file. The mode is persistent in the file; asking again is cheap.
  {
    Statement stmt(db, "PRAGMA journal_mode=WAL", "set journal_mode=WAL");
    const std::string mode = stmt.step() ? stmt.column_text(0) : std::string();
    stmt.run_to_end();
    if (mode != "wal") {
      throw StoreError(fmt::format(
          "job store: journal_mode is '{}', WAL is required (in-memory or unsupported file system?)",
          mode));
    }
  }

  // synchronous=FULL: every commit fsyncs the WAL. NORMAL would already keep
  // every commit across kill -9 of the server (the WAL lives in the OS page
  // cache, not in the process), but could lose the last commits on power
  // loss or an OS crash — and a finished job must never be lost. Our commit
  // rate (a handful of transitions per job plus throttled progress) makes
  // the extra fsync per commit negligible.
  exec(db, "PRAGMA synchronous=FULL", "set synchronous=FULL");
  // No foreign keys yet; on so that a later schema version gets them
  // enforced without a connection-setup change.
  exec(db, "PRAGMA foreign_keys=ON", "set foreign_keys=ON");
}

void migrate(sqlite3* db) {
  // Inside BEGIN IMMEDIATE so that two processes opening a fresh file at
  // once cannot both see version 0 and both apply the first step.
  ImmediateTransaction txn(db, "migrate");
  const std::int64_t version = single_int(db, "PRAGMA user_version", "read user_version");
  if (version > JobStore::kSchemaVersion) {
    throw StoreError(fmt::format(
        "job store: database schema version {} is newer than this server's version {}; "
        "refusing to open it (upgrade the server)",
        version, JobStore::kSchemaVersion));
  }
  if (version < 0) {
    throw StoreError(fmt::format("job store: invalid database schema version {}", version));
  }
  if (version == JobStore::kSchemaVersion) return;  // nothing to do; rollback is harmless

  for (std::int64_t v = version; v < JobStore::kSchemaVersion; ++v) {
    exec(db, kMigrations[v], fmt::format("migrate schema {} -> {}", v, v + 1));
  }
  // PRAGMA takes no bound parameters; the value is our own constant.
  exec(db, fmt::format("PRAGMA user_version={}", JobStore::kSchemaVersion), "set user_version");
  txn.commit();
}

// What kind of row insert_row() writes: a plain job (the default), a
// sweep parent, or a sweep child.
struct RowKind {
  bool is_sweep = false;
  std::string parent_job_id;    // "" binds NULL
  std::int64_t sweep_index = 0;
  std::string sweep_point_blob;
};

// Inserts one QUEUED row (revision 1) and names it: id "job-NNNNNN" from
// its seq, result file "<id>.h5" (none for a sweep parent). Inside the
// caller's transaction. nullopt: request_id already used (the caller looks
// it up).
std::optional<JobRecord> insert_row(sqlite3* db, const NewJob& job, std::string_view request_id,
                                    const RowKind& kind) {
  std::optional<std::int64_t> new_seq;
  {
    // ON CONFLICT DO NOTHING is the backstop for the uniqueness the caller
    // already checked under the write lock.
    Statement insert(db,
                     "INSERT INTO jobs (state, revision, owner, owner_request_id, name, scene_json, "
                     "create_time_ms, is_sweep, parent_job_id, sweep_index, sweep_point) "
                     "VALUES (?, 1, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
                     "ON CONFLICT (owner, owner_request_id) DO NOTHING RETURNING seq",
                     "insert job");
    insert.bind(JobState::kQueued)
        .bind_text(job.owner)
        .bind_text_or_null(request_id)
        .bind_text(job.name)
        .bind_text(job.scene_json)
        .bind(job.now_ms)
        .bind(static_cast<std::int64_t>(kind.is_sweep ? 1 : 0))
        .bind_text_or_null(kind.parent_job_id)
        .bind(kind.sweep_index)
        .bind_blob(kind.sweep_point_blob);
    if (insert.step()) new_seq = insert.column_int64(0);
    insert.run_to_end();
  }
  if (!new_seq) return std::nullopt;
  const std::string id = job_id_for(*new_seq);
  Statement name_it(db,
                    fmt::format("UPDATE jobs SET id = ?, result_file = ? WHERE seq = ? RETURNING {}",
                                kJobColumns),
                    "set job id");
  name_it.bind_text(id).bind_text(kind.is_sweep ? std::string() : id + ".h5").bind(*new_seq);
  auto inserted = single_record(name_it);
  if (!inserted) throw StoreError("job store: set job id: inserted row vanished");
  return inserted;
}

std::optional<JobRecord> get_in(sqlite3* db, const std::string& id) {
  Statement stmt(db, fmt::format("SELECT {} FROM jobs WHERE id = ?", kJobColumns), "read job");
  stmt.bind_text(id);
  return single_record(stmt);
}

std::optional<JobRecord> find_by_request_id_in(sqlite3* db, const std::string& owner,
                                               const std::string& request_id) {
  Statement stmt(db, fmt::format("SELECT {} FROM jobs WHERE owner = ? AND owner_request_id = ?", kJobColumns),
                 "read job by request_id");
  stmt.bind_text(owner).bind_text(request_id);
  return single_record(stmt);
}

std::vector<JobRecord> children_of(sqlite3* db, const std::string& parent_id) {
  std::vector<JobRecord> out;
  Statement stmt(db,
                 fmt::format("SELECT {} FROM jobs WHERE parent_job_id = ? ORDER BY sweep_index, seq",
                             kJobColumns),
                 "read sweep children");
  stmt.bind_text(parent_id);
  while (stmt.step()) out.push_back(read_record(stmt));
  return out;
}

}  // namespace

bool is_terminal(JobState state) {
  return state == JobState::kSucceeded || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

JobStore::JobStore(const std::filesystem::path& db_path) {
  // NOMUTEX: the connection is only ever used under mutex_, so SQLite's own
  // serialization would be a second lock for nothing.
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(db_path.c_str(), &db_, flags, nullptr);
  try {
    if (rc != SQLITE_OK) {
      // sqlite3_open_v2 usually still returns a handle carrying the message.
      if (db_ == nullptr) throw StoreError(fmt::format("job store: open {}: out of memory", db_path.string()));
      throw_sqlite(db_, fmt::format("open {}", db_path.string()));
    }
    sqlite3_extended_result_codes(db_, 1);
    configure_connection(db_);
    migrate(db_);
  } catch (...) {
    // The destructor does not run for a throwing constructor.
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

JobStore::~JobStore() {
  // Every statement is finalized by its scope, so close succeeds; _v2
  // would defer rather than leak if one were not.
  sqlite3_close_v2(db_);
}

std::string JobStore::quick_check() {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "PRAGMA quick_check", "quick_check");
  std::string out;
  while (stmt.step()) {
    if (!out.empty()) out += '\n';
    out += stmt.column_text(0);
  }
  return out;
}

std::int64_t JobStore::highest_seq() {
  std::lock_guard lock(mutex_);
  // sqlite_sequence keeps the highest seq ever used, even if that row is gone.
  Statement stmt(db_, "SELECT coalesce(max(seq), 0) FROM sqlite_sequence WHERE name = 'jobs'",
                 "read highest seq");
  const std::int64_t seq = stmt.step() ? stmt.column_int64(0) : 0;
  stmt.run_to_end();
  return seq;
}

void JobStore::raise_id_floor(std::int64_t floor) try {
  std::lock_guard lock(mutex_);
  ImmediateTransaction txn(db_, "raise id floor");
  // The table exists from the schema's first AUTOINCREMENT table on; its
  // row for jobs only after the first insert, hence both statements.
  {
    Statement update(db_, "UPDATE sqlite_sequence SET seq = ? WHERE name = 'jobs' AND seq < ?",
                     "raise id floor");
    update.bind(floor).bind(floor);
    update.run_to_end();
  }
  {
    Statement insert(db_,
                     "INSERT INTO sqlite_sequence (name, seq) SELECT 'jobs', ? "
                     "WHERE NOT EXISTS (SELECT 1 FROM sqlite_sequence WHERE name = 'jobs')",
                     "set id floor");
    insert.bind(floor);
    insert.run_to_end();
  }
  txn.commit();
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

void JobStore::set_id_reservation(std::function<void(std::int64_t)> reserve) {
  std::lock_guard lock(mutex_);
  reserve_ids_ = std::move(reserve);
}

void JobStore::set_write_listener(std::function<void(const std::string&)> listener) {
  std::lock_guard lock(mutex_);
  write_listener_ = std::move(listener);
  changes_at_last_commit_ = sqlite3_total_changes64(db_);
  sqlite3_commit_hook(db_, &JobStore::on_commit, this);
}

int JobStore::on_commit(void* self) {
  // On the connection's thread, with mutex_ held. Only a commit that wrote
  // rows proves writes work: a claim that found nothing queued commits
  // without touching the disk, even a full one. A commit that then fails
  // on the disk throws, and note_write_failure says so right after.
  auto* store = static_cast<JobStore*>(self);
  const sqlite3_int64 changes = sqlite3_total_changes64(store->db_);
  if (changes != store->changes_at_last_commit_) {
    store->changes_at_last_commit_ = changes;
    if (store->write_listener_) store->write_listener_("");
  }
  return 0;  // never vetoes the commit
}

void JobStore::note_write_failure(const StoreError& e) {
  // Outside mutex_ (the method's locals are gone): only storage failures,
  // not logic errors, say anything about the disk.
  if (write_listener_ && e.storage_failure()) write_listener_(e.what());
}

void JobStore::probe_write() {
  try {
    std::lock_guard lock(mutex_);
    ImmediateTransaction txn(db_, "probe write");
    const std::int64_t version = single_int(db_, "PRAGMA user_version", "read user_version");
    exec(db_, fmt::format("PRAGMA user_version={}", version), "probe write");
    txn.commit();
  } catch (const StoreError& e) {
    note_write_failure(e);
    throw;
  }
  // Changes no row, so the commit hook stays silent: say it here.
  if (write_listener_) write_listener_("");
}

int JobStore::schema_version() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(single_int(db_, "PRAGMA user_version", "read user_version"));
}

std::string JobStore::journal_mode() {
  std::lock_guard lock(mutex_);
  Statement stmt(db_, "PRAGMA journal_mode", "read journal_mode");
  std::string mode = stmt.step() ? stmt.column_text(0) : std::string();
  stmt.run_to_end();
  return mode;
}

InsertResult JobStore::insert_queued(const NewJob& job) try {
  std::lock_guard lock(mutex_);
  // One write transaction: the request_id lookup, the insert and the id
  // derived from the new seq all see the same database, even with another
  // process inserting the same request_id at the same moment.
  ImmediateTransaction txn(db_, "insert job");

  // Looked up before inserting, not only left to ON CONFLICT: a conflicting
  // INSERT still allocates (and burns) an AUTOINCREMENT number, and every
  // client retry would then leave a gap in the job ids.
  if (!job.request_id.empty()) {
    if (auto existing = find_by_request_id_in(db_, job.owner, job.request_id)) {
      txn.commit();
      return InsertResult{std::move(*existing), false};
    }
  }

  InsertResult result;
  if (auto inserted = insert_row(db_, job, job.request_id, RowKind{})) {
    if (reserve_ids_) reserve_ids_(inserted->seq);
    result = InsertResult{std::move(*inserted), true};
  } else {
    auto existing = find_by_request_id_in(db_, job.owner, job.request_id);
    if (!existing) throw StoreError("job store: insert job: conflict but no job with that request_id");
    result = InsertResult{std::move(*existing), false};
  }
  txn.commit();
  return result;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

SweepInsertResult JobStore::insert_sweep(const NewJob& parent, const std::vector<NewSweepChild>& children) try {
  if (children.empty()) throw StoreError("job store: insert sweep: a sweep needs at least one child");
  std::lock_guard lock(mutex_);
  // Parent and children in one transaction: a crash leaves all or nothing,
  // and no worker can claim a child before its siblings exist.
  ImmediateTransaction txn(db_, "insert sweep");
  auto existing_sweep = [&](JobRecord existing) {
    SweepInsertResult out;
    out.children = children_of(db_, existing.id);
    out.parent = std::move(existing);
    out.inserted = false;
    return out;
  };
  if (!parent.request_id.empty()) {
    if (auto existing = find_by_request_id_in(db_, parent.owner, parent.request_id)) {
      auto out = existing_sweep(std::move(*existing));
      txn.commit();
      return out;
    }
  }
  RowKind parent_kind;
  parent_kind.is_sweep = true;
  auto inserted_parent = insert_row(db_, parent, parent.request_id, parent_kind);
  if (!inserted_parent) {
    auto existing = find_by_request_id_in(db_, parent.owner, parent.request_id);
    if (!existing) throw StoreError("job store: insert sweep: conflict but no job with that request_id");
    auto out = existing_sweep(std::move(*existing));
    txn.commit();
    return out;
  }
  SweepInsertResult out;
  out.inserted = true;
  for (std::size_t k = 0; k < children.size(); ++k) {
    RowKind child_kind;
    child_kind.parent_job_id = inserted_parent->id;
    child_kind.sweep_index = static_cast<std::int64_t>(k);
    child_kind.sweep_point_blob = children[k].sweep_point_blob;
    NewJob child_job = children[k].job;
    child_job.owner = parent.owner;  // a sweep's children are its owner's jobs
    auto child = insert_row(db_, child_job, "", child_kind);
    if (!child) throw StoreError("job store: insert sweep: a child was not inserted");
    out.children.push_back(std::move(*child));
  }
  if (reserve_ids_) reserve_ids_(out.children.back().seq);  // the highest: inserted last
  out.parent = std::move(*inserted_parent);
  txn.commit();
  return out;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

std::vector<JobRecord> JobStore::children(const std::string& parent_id) {
  std::lock_guard lock(mutex_);
  return children_of(db_, parent_id);
}

std::optional<SweepCancelResult> JobStore::cancel_sweep(const std::string& parent_id, std::int64_t now_ms,
                                                        const std::string& child_error_blob,
                                                        const std::string& parent_error_blob) try {
  std::lock_guard lock(mutex_);
  ImmediateTransaction txn(db_, "cancel sweep");
  auto parent = get_in(db_, parent_id);
  if (!parent || !parent->is_sweep) return std::nullopt;  // rollback: nothing was written
  SweepCancelResult out;
  if (is_terminal(parent->state)) {
    out.parent = std::move(*parent);
    txn.commit();
    return out;
  }
  {
    Statement mark(db_,
                   "UPDATE jobs SET state = ?, revision = revision + 1, error = ? "
                   "WHERE id = ? AND state IN (?, ?)",
                   "mark sweep cancelling");
    mark.bind(JobState::kCancelling)
        .bind_blob(parent_error_blob)
        .bind_text(parent_id)
        .bind(JobState::kQueued)
        .bind(JobState::kRunning);
    mark.run_to_end();
  }
  {
    Statement queued(db_,
                     "UPDATE jobs SET state = ?, revision = revision + 1, end_time_ms = ?, error = ? "
                     "WHERE parent_job_id = ? AND state = ?",
                     "cancel queued sweep children");
    queued.bind(JobState::kCancelled)
        .bind(now_ms)
        .bind_blob(child_error_blob)
        .bind_text(parent_id)
        .bind(JobState::kQueued);
    queued.run_to_end();
  }
  {
    Statement running(db_,
                      "UPDATE jobs SET state = ?, revision = revision + 1 "
                      "WHERE parent_job_id = ? AND state = ? RETURNING seq, id",
                      "stop running sweep children");
    running.bind(JobState::kCancelling).bind_text(parent_id).bind(JobState::kRunning);
    out.stopping = returned_ids(running);
  }
  refresh_parent_locked(parent_id);
  auto updated = get_in(db_, parent_id);
  if (!updated) throw StoreError("job store: cancel sweep: the parent vanished");
  out.parent = std::move(*updated);
  txn.commit();
  return out;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

void JobStore::refresh_parent_locked(const std::string& parent_id) {
  auto parent = get_in(db_, parent_id);
  if (!parent || !parent->is_sweep || is_terminal(parent->state)) return;
  Statement tally(db_,
                  "SELECT count(*), "
                  "coalesce(sum(state = ?), 0), coalesce(sum(state IN (?, ?)), 0), "
                  "coalesce(sum(state = ?), 0), coalesce(sum(state = ?), 0), "
                  "coalesce(min(CASE WHEN start_time_ms > 0 THEN start_time_ms END), 0), "
                  "coalesce(max(end_time_ms), 0) "
                  "FROM jobs WHERE parent_job_id = ?",
                  "tally sweep children");
  tally.bind(JobState::kQueued)
      .bind(JobState::kRunning)
      .bind(JobState::kCancelling)
      .bind(JobState::kFailed)
      .bind(JobState::kCancelled)
      .bind_text(parent_id);
  if (!tally.step()) throw StoreError("job store: tally sweep children: no result");
  const std::int64_t total = tally.column_int64(0);
  const std::int64_t queued = tally.column_int64(1);
  const std::int64_t active = tally.column_int64(2);
  const std::int64_t failed = tally.column_int64(3);
  const std::int64_t cancelled = tally.column_int64(4);
  const std::int64_t first_start = tally.column_int64(5);
  const std::int64_t last_end = tally.column_int64(6);
  tally.run_to_end();

  const bool cancel_asked = parent->state == JobState::kCancelling;
  const bool all_ended = queued == 0 && active == 0;
  JobState state;
  if (!all_ended) {
    // Once one child has started (or ended), the sweep is under way even
    // while the rest wait in the queue.
    const bool started = active > 0 || queued < total;
    state = cancel_asked ? JobState::kCancelling : started ? JobState::kRunning : JobState::kQueued;
  } else if (cancel_asked) {
    state = JobState::kCancelled;
  } else if (failed > 0) {
    state = JobState::kFailed;
  } else if (cancelled > 0) {
    state = JobState::kCancelled;
  } else {
    state = JobState::kSucceeded;
  }
  Statement update(db_,
                   "UPDATE jobs SET state = ?, revision = revision + 1, start_time_ms = ?, "
                   "end_time_ms = ? WHERE id = ?",
                   "derive sweep state");
  update.bind(state)
      .bind(first_start)
      .bind(all_ended ? last_end : std::int64_t{0})
      .bind_text(parent_id);
  update.run_to_end();
}

std::optional<JobRecord> JobStore::get(const std::string& id) {
  std::lock_guard lock(mutex_);
  return get_in(db_, id);
}

std::optional<JobRecord> JobStore::find_by_request_id(const std::string& request_id, const std::string& owner) {
  if (request_id.empty()) return std::nullopt;  // "no key" matches nothing
  std::lock_guard lock(mutex_);
  return find_by_request_id_in(db_, owner, request_id);
}

std::optional<JobRecord> JobStore::claim_next(std::int64_t now_ms, int max_running_per_owner) try {
  std::lock_guard lock(mutex_);
  // BEGIN IMMEDIATE takes the write lock before the UPDATE evaluates its
  // subquery, so two connections (or processes) can never pick the same
  // row; a waiting one retries through the busy timeout and then sees the
  // first one's commit. The transaction also covers the parent of a sweep
  // child, whose state follows in the same commit. Sweep parents are never
  // claimed: they run nothing.
  ImmediateTransaction txn(db_, "claim next job");
  std::optional<JobRecord> claimed;
  {
    // With a per-owner limit, the oldest queued job of an owner who has
    // fewer than that many RUNNING or CANCELLING (a worker still holds
    // those) is taken: one user's long queue does not hold others back.
    const std::string owner_limit =
        max_running_per_owner > 0
            ? " AND (SELECT count(*) FROM jobs AS r WHERE r.owner = q.owner AND r.is_sweep = 0 "
              "AND r.state IN (?, ?)) < ?"
            : "";
    Statement stmt(db_,
                   fmt::format("UPDATE jobs SET state = ?, attempts = attempts + 1, "
                               "start_time_ms = ?, revision = revision + 1 "
                               "WHERE seq = (SELECT seq FROM jobs AS q WHERE state = ? AND is_sweep = 0{} "
                               "ORDER BY seq LIMIT 1) "
                               "RETURNING {}",
                               owner_limit, kJobColumns),
                   "claim next job");
    stmt.bind(JobState::kRunning).bind(now_ms).bind(JobState::kQueued);
    if (max_running_per_owner > 0) {
      stmt.bind(JobState::kRunning).bind(JobState::kCancelling).bind(static_cast<std::int64_t>(max_running_per_owner));
    }
    claimed = single_record(stmt);
  }
  if (claimed && !claimed->parent_job_id.empty()) refresh_parent_locked(claimed->parent_job_id);
  txn.commit();
  return claimed;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

std::optional<JobRecord> JobStore::transition(const std::string& id,
                                              const std::vector<JobState>& from, JobState to,
                                              const TransitionFields& fields) try {
  if (from.empty()) return std::nullopt;  // no state qualifies
  std::lock_guard lock(mutex_);
  // One transaction with the derivation of a sweep child's parent.
  ImmediateTransaction txn(db_, "transition job");
  std::optional<JobRecord> updated;
  {
    // NULL for an unset field makes coalesce() keep the column; an empty
    // blob is x'', not NULL, so it does clear the column. A sweep parent's
    // state is derived from its children, never set.
    Statement stmt(db_,
                   fmt::format("UPDATE jobs SET state = ?, revision = revision + 1, "
                               "start_time_ms = coalesce(?, start_time_ms), "
                               "end_time_ms = coalesce(?, end_time_ms), "
                               "progress = coalesce(?, progress), "
                               "error = coalesce(?, error), "
                               "report = coalesce(?, report), "
                               "attempts = coalesce(?, attempts) "
                               "WHERE id = ? AND is_sweep = 0 AND state IN ({}) RETURNING {}",
                               placeholders(from.size()), kJobColumns),
                   "transition job");
    stmt.bind(to)
        .bind_optional(fields.start_time_ms)
        .bind_optional(fields.end_time_ms)
        .bind_optional_blob(fields.progress_blob)
        .bind_optional_blob(fields.error_blob)
        .bind_optional_blob(fields.report_blob)
        .bind_optional(fields.attempts)
        .bind_text(id)
        .bind_states(from);
    updated = single_record(stmt);
  }
  if (updated && !updated->parent_job_id.empty()) refresh_parent_locked(updated->parent_job_id);
  txn.commit();
  return updated;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

bool JobStore::update_progress(const std::string& id, std::int64_t revision,
                               const std::string& progress_blob) try {
  std::lock_guard lock(mutex_);
  // max() with two arguments is SQLite's scalar max.
  Statement stmt(db_,
                 "UPDATE jobs SET progress = ?, revision = max(revision, ?) WHERE id = ? "
                 "RETURNING seq",
                 "update progress");
  stmt.bind_blob(progress_blob).bind(revision).bind_text(id);
  const bool found = stmt.step();
  stmt.run_to_end();
  return found;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

std::vector<JobRecord> JobStore::list(const std::vector<JobState>& states, std::int64_t before_seq,
                                      int limit, const std::optional<std::string>& owner) {
  std::vector<JobRecord> out;
  if (limit <= 0) return out;
  std::lock_guard lock(mutex_);
  // Conditions are left out rather than neutralised ("? = 0 OR seq < ?"),
  // so SQLite can seek on seq / (state, seq) for deep pages.
  std::string where = "WHERE 1";
  if (owner) where += " AND owner = ?";
  if (before_seq > 0) where += " AND seq < ?";
  if (!states.empty()) where += fmt::format(" AND state IN ({})", placeholders(states.size()));
  Statement stmt(db_,
                 fmt::format("SELECT {} FROM jobs {} ORDER BY seq DESC LIMIT ?", kJobColumns, where),
                 "list jobs");
  if (owner) stmt.bind_text(*owner);
  if (before_seq > 0) stmt.bind(before_seq);
  stmt.bind_states(states).bind(static_cast<std::int64_t>(limit));
  while (stmt.step()) out.push_back(read_record(stmt));
  return out;
}

std::int64_t JobStore::count(const std::vector<JobState>& states, const std::optional<std::string>& owner,
                             bool runnable_only) {
  std::lock_guard lock(mutex_);
  std::string sql = "SELECT count(*) FROM jobs WHERE 1";
  if (owner) sql += " AND owner = ?";
  if (runnable_only) sql += " AND is_sweep = 0";
  if (!states.empty()) sql += fmt::format(" AND state IN ({})", placeholders(states.size()));
  Statement stmt(db_, sql, "count jobs");
  if (owner) stmt.bind_text(*owner);
  stmt.bind_states(states);
  if (!stmt.step()) throw StoreError("job store: count jobs: no result");
  const std::int64_t n = stmt.column_int64(0);
  stmt.run_to_end();
  return n;
}

RecoveryReport JobStore::recover_interrupted(int max_attempts, std::int64_t now_ms,
                                             const std::string& failed_error_blob,
                                             const std::string& cancelled_error_blob) try {
  std::lock_guard lock(mutex_);
  // One transaction: a crash during recovery leaves either all of it or none.
  ImmediateTransaction txn(db_, "recover interrupted jobs");
  RecoveryReport report;
  {
    Statement requeue(db_,
                      "UPDATE jobs SET state = ?, revision = revision + 1 "
                      "WHERE state = ? AND attempts < ? AND is_sweep = 0 RETURNING seq, id",
                      "requeue interrupted jobs");
    requeue.bind(JobState::kQueued).bind(JobState::kRunning).bind(static_cast<std::int64_t>(max_attempts));
    report.requeued = returned_ids(requeue);
  }
  {
    // Every job still RUNNING here has used up its attempts.
    Statement fail(db_,
                   "UPDATE jobs SET state = ?, revision = revision + 1, end_time_ms = ?, error = ? "
                   "WHERE state = ? AND is_sweep = 0 RETURNING seq, id",
                   "fail exhausted jobs");
    fail.bind(JobState::kFailed).bind(now_ms).bind_blob(failed_error_blob).bind(JobState::kRunning);
    report.failed = returned_ids(fail);
  }
  {
    // The client asked to cancel before the crash; honour it instead of
    // running the job again.
    Statement cancel(db_,
                     "UPDATE jobs SET state = ?, revision = revision + 1, end_time_ms = ?, error = ? "
                     "WHERE state = ? AND is_sweep = 0 RETURNING seq, id",
                     "cancel interrupted jobs");
    cancel.bind(JobState::kCancelled)
        .bind(now_ms)
        .bind_blob(cancelled_error_blob)
        .bind(JobState::kCancelling);
    report.cancelled = returned_ids(cancel);
  }
  {
    // Sweep parents are left out above (they run nothing): each one that
    // has not ended is derived again from its children as they are now.
    std::vector<std::string> parents;
    {
      Statement open(db_, "SELECT id FROM jobs WHERE is_sweep = 1 AND state IN (?, ?, ?) ORDER BY seq",
                     "read open sweeps");
      open.bind(JobState::kQueued).bind(JobState::kRunning).bind(JobState::kCancelling);
      while (open.step()) parents.push_back(open.column_text(0));
    }
    for (const auto& id : parents) refresh_parent_locked(id);
  }
  txn.commit();
  return report;
} catch (const StoreError& e) {
  note_write_failure(e);
  throw;
}

}  // namespace sonodem::store
