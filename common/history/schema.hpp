// The history database's schema (docs/HISTORY.md): its version in PRAGMA user_version, the
// migrations that bring an older file up to date, and opening a file for the writer, with a
// corrupt one set aside and a new one started.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "history/sqlite.hpp"

namespace sprayd::history {

inline constexpr int kSchemaVersion = 2;

/// Brings `db` to `to_version` (kSchemaVersion; an older one only to make test files) in one
/// transaction per step. Throws DbError, or std::runtime_error for a file written by a newer
/// sprayd.
void migrate(Db& db, int to_version = kSchemaVersion);

/// WAL, synchronous=NORMAL, a short busy timeout: the writer's settings.
void configure_for_writing(Db& db, int busy_timeout_ms);

struct Opened {
    Db db;
    std::optional<std::string> set_aside_as;  // the corrupt file's new name, if it was one
};

/// Why `path` cannot hold a history database, or nullopt if it can: it must be a regular file,
/// or name a missing one in an existing directory (a device such as /dev/null would have
/// SQLite put its journal beside it, as /dev/null-journal).
std::optional<std::string> database_path_problem(const std::string& path);

/// Opens (creating) `path` for the writer and migrates it, quickly whatever its size: the
/// integrity check is left to the caller (quick_check, in the background). A file that is not
/// a database, or that an earlier check found damaged (`<path>.damaged` beside it), is renamed
/// `<path>.corrupt-<UTC time>` (with its -wal and -shm) and a new one is started. Throws
/// DbError for a path that cannot hold a database, or when even a new file cannot be made.
Opened open_for_writing(const std::string& path, int busy_timeout_ms);

/// The name of the marker a failed integrity check leaves beside `path`: the next start-up sets
/// the file aside.
std::string damage_marker(const std::string& path);

/// PRAGMA quick_check on `db`: "ok", or what it found (its first lines). Throws DbError, e.g.
/// SQLITE_INTERRUPT when a progress handler stops it.
std::string quick_check(Db& db);

/// Opens `path` read-only (fine while the daemon writes: WAL readers never block it).
Db open_read_only(const std::string& path);

/// Milliseconds since 1970-01-01 UTC as ISO 8601 with milliseconds, "2026-12-13T08:12:45.558Z".
std::string iso_ms(std::int64_t t_ms);
/// Parses ISO 8601 ("2026-12-13", "2026-12-13T08:12", "...:45", "...:45.5Z"; UTC unless an
/// offset follows: "+01:00", "-0500", "+01") or a number of seconds since 1970; nullopt if it
/// is neither.
std::optional<std::int64_t> parse_time_ms(const std::string& s);

/// Mode names as the samples table numbers them (0 off, 1 manual, 2 pressure, 3 rate).
const char* mode_label(std::int64_t mode);

}  // namespace sprayd::history
