// For store tests that need states the store's API cannot produce: SQL run
// through a separate raw connection, and the job table of each released
// schema version exactly as the migration steps in server/store/
// job_store.cpp made it (a database an older server left behind). Released
// steps never change, so neither do these.
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <string>

namespace sonodem::test_support {

inline void raw_exec(const std::filesystem::path& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error != nullptr ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

// Step 0 -> 1.
inline const std::string kReleasedSchemaStep1 = R"sql(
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
CREATE INDEX jobs_state_seq ON jobs (state, seq);
)sql";

// Step 1 -> 2 (sweeps).
inline const std::string kReleasedSchemaStep2 = R"sql(
ALTER TABLE jobs ADD COLUMN is_sweep INTEGER NOT NULL DEFAULT 0 CHECK (is_sweep IN (0, 1));
ALTER TABLE jobs ADD COLUMN parent_job_id TEXT REFERENCES jobs (id);
ALTER TABLE jobs ADD COLUMN sweep_index INTEGER NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN sweep_point BLOB NOT NULL DEFAULT x'';
CREATE INDEX jobs_parent ON jobs (parent_job_id, sweep_index);
)sql";

inline const std::string kSchemaVersion1 = kReleasedSchemaStep1 + "PRAGMA user_version = 1;\n";
inline const std::string kSchemaVersion2 =
    kReleasedSchemaStep1 + kReleasedSchemaStep2 + "PRAGMA user_version = 2;\n";

}  // namespace sonodem::test_support
