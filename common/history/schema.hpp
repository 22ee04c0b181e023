// The history database's schema (docs/HISTORY.md): its version in PRAGMA user_version, the
// migrations that bring an older file up to date, and opening a file for the writer, with a
// corrupt one set aside and a new one started.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "history/sqlite.hpp"

namespace sprayd::history {

inline constexpr int kSchemaVersion = 1;

/// Brings `db` to kSchemaVersion in one transaction per step. Throws DbError, or
/// std::runtime_error for a file written by a newer sprayd.
void migrate(Db& db);

/// WAL, synchronous=NORMAL, a short busy timeout: the writer's settings.
void configure_for_writing(Db& db, int busy_timeout_ms);

struct Opened {
    Db db;
    std::optional<std::string> set_aside_as;  // the corrupt file's new name, if it was one
};

/// Opens (creating) `path` for the writer and migrates it. A file that is not a database or
/// fails PRAGMA quick_check is renamed `<path>.corrupt-<UTC time>` (with its -wal and -shm)
/// and a new one is started. Throws DbError when even a new file cannot be made.
Opened open_for_writing(const std::string& path, int busy_timeout_ms);

/// Opens `path` read-only (fine while the daemon writes: WAL readers never block it).
Db open_read_only(const std::string& path);

/// Milliseconds since 1970-01-01 UTC as ISO 8601 with milliseconds, "2026-12-13T08:12:45.558Z".
std::string iso_ms(std::int64_t t_ms);
/// Parses ISO 8601 UTC ("2026-12-13", "2026-12-13T08:12", "...:45", "...:45.5Z", with "Z" or
/// "+00:00") or a number of seconds since 1970; nullopt if it is neither.
std::optional<std::int64_t> parse_time_ms(const std::string& s);

/// Mode names as the samples table numbers them (0 off, 1 manual, 2 pressure, 3 rate).
const char* mode_label(std::int64_t mode);

}  // namespace sprayd::history
