#include "history/schema.hpp"

#include <sys/stat.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>

namespace sprayd::history {

namespace {
// Version 1. Times are integer milliseconds since 1970 UTC; samples are keyed by their time,
// so the time index is the table itself.
constexpr const char* kV1 = R"sql(
CREATE TABLE modes(mode INTEGER PRIMARY KEY, name TEXT NOT NULL);
INSERT INTO modes VALUES (0, 'off'), (1, 'manual'), (2, 'pressure'), (3, 'rate');
CREATE TABLE samples(
  t_ms INTEGER PRIMARY KEY,
  pressure_bar REAL NOT NULL,
  setpoint_bar REAL NOT NULL,
  speed_kmh REAL NOT NULL,
  valve_deg REAL NOT NULL,
  voltage_v REAL NOT NULL,
  mode INTEGER NOT NULL REFERENCES modes(mode),
  sections INTEGER NOT NULL,
  target_rate_lha REAL NOT NULL,
  actual_rate_lha REAL NOT NULL);
%AGGREGATES%
CREATE TABLE events(
  id INTEGER PRIMARY KEY,
  t_ms INTEGER NOT NULL,
  kind TEXT NOT NULL,
  actor TEXT NOT NULL,
  old TEXT,
  new TEXT,
  note TEXT);
CREATE INDEX events_time ON events(t_ms);
CREATE TABLE alarms(
  id INTEGER PRIMARY KEY,
  code TEXT NOT NULL,
  raised_ms INTEGER NOT NULL,
  cleared_ms INTEGER,
  cleared_by TEXT,
  message TEXT NOT NULL);
CREATE INDEX alarms_time ON alarms(raised_ms);
CREATE TABLE jobs(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  started_ms INTEGER NOT NULL,
  stopped_ms INTEGER,
  area_ha REAL NOT NULL DEFAULT 0,
  volume_l REAL NOT NULL DEFAULT 0);
CREATE INDEX jobs_time ON jobs(started_ms);
CREATE TABLE state(key TEXT PRIMARY KEY, value TEXT NOT NULL, t_ms INTEGER NOT NULL);
)sql";

// The 1 s and 1 min aggregates have the same columns.
constexpr const char* kAggregateColumns = R"sql((
  t_ms INTEGER PRIMARY KEY,
  n INTEGER NOT NULL,
  pressure_mean REAL NOT NULL, pressure_min REAL NOT NULL, pressure_max REAL NOT NULL,
  setpoint_mean REAL NOT NULL,
  speed_mean REAL NOT NULL, speed_min REAL NOT NULL, speed_max REAL NOT NULL,
  valve_deg_mean REAL NOT NULL,
  voltage_mean REAL NOT NULL, voltage_min REAL NOT NULL, voltage_max REAL NOT NULL,
  target_rate_mean REAL NOT NULL,
  actual_rate_mean REAL NOT NULL, actual_rate_min REAL NOT NULL, actual_rate_max REAL NOT NULL,
  mode INTEGER NOT NULL, sections INTEGER NOT NULL);)sql";

// Version 2: the spray record (docs/RECORD.md). The job's record fields and coverage totals,
// its products, and the positions while a job runs. Only additions: a version 1 file keeps
// every row, its jobs with NULL record fields and no positions.
constexpr const char* kV2 = R"sql(
ALTER TABLE jobs ADD COLUMN field TEXT;
ALTER TABLE jobs ADD COLUMN crop TEXT;
ALTER TABLE jobs ADD COLUMN operator TEXT;
ALTER TABLE jobs ADD COLUMN water_lha REAL;
ALTER TABLE jobs ADD COLUMN note TEXT;
ALTER TABLE jobs ADD COLUMN overlap_ha REAL;
ALTER TABLE jobs ADD COLUMN gaps_ha REAL;
ALTER TABLE jobs ADD COLUMN boom TEXT;
CREATE TABLE job_products(
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  name TEXT NOT NULL,
  dose REAL NOT NULL,
  unit TEXT NOT NULL);
CREATE INDEX job_products_job ON job_products(job_id);
CREATE TABLE positions(
  t_ms INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  fix INTEGER NOT NULL,
  lat_deg REAL, lon_deg REAL, alt_m REAL, track_deg REAL, speed_kmh REAL, hdop REAL,
  satellites INTEGER,
  sections INTEGER NOT NULL,
  target_rate_lha REAL NOT NULL,
  actual_rate_lha REAL NOT NULL);
CREATE INDEX positions_job ON positions(job_id, t_ms);
)sql";

std::string migration(int from_version) {
    std::string sql = from_version == 0 ? kV1 : from_version == 1 ? kV2 : "";
    const auto at = sql.find("%AGGREGATES%");
    if (at != std::string::npos)
        sql.replace(at, 12,
                    std::string("CREATE TABLE samples_1s") + kAggregateColumns +
                        "\nCREATE TABLE samples_1m" + kAggregateColumns);
    return sql;
}

std::string utc_stamp() {
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
    return buf;
}

// 10000-01-01T00:00:00Z, s since 1970: the first time four digits of year cannot write.
constexpr double kEndOfYear9999_s = 253402300800.0;

bool is_corruption(const DbError& e) {
    return e.primary() == SQLITE_CORRUPT || e.primary() == SQLITE_NOTADB;
}
}  // namespace

void migrate(Db& db, int to_version) {
    const auto version = db.scalar_int("PRAGMA user_version");
    if (version > kSchemaVersion)
        throw std::runtime_error("the history database has schema version " +
                                 std::to_string(version) + ", newer than this sprayd's " +
                                 std::to_string(kSchemaVersion));
    for (auto v = version; v < to_version; ++v) {
        db.exec("BEGIN IMMEDIATE");
        try {
            db.exec(migration(static_cast<int>(v)));
            db.exec("PRAGMA user_version = " + std::to_string(v + 1));
            db.exec("COMMIT");
        } catch (...) {
            sqlite3_exec(db.get(), "ROLLBACK", nullptr, nullptr, nullptr);
            throw;
        }
    }
}

void configure_for_writing(Db& db, int busy_timeout_ms) {
    sqlite3_busy_timeout(db.get(), busy_timeout_ms);
    db.exec("PRAGMA journal_mode=WAL");
    db.exec("PRAGMA synchronous=NORMAL");
    // Checkpoints in small steps, so that no commit waits long for one.
    db.exec("PRAGMA wal_autocheckpoint=1000");
}

std::optional<std::string> database_path_problem(const std::string& path) {
    const std::string fix =
        "; give the path of a regular file (created if missing) in an existing directory, e.g. "
        "/var/lib/sprayd/history.db";
    if (path.empty()) return "the history database path is empty" + fix;
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
        if (S_ISREG(st.st_mode)) return std::nullopt;
        const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                           : S_ISCHR(st.st_mode)  ? "a character device"
                           : S_ISBLK(st.st_mode)  ? "a block device"
                           : S_ISFIFO(st.st_mode) ? "a FIFO"
                           : S_ISSOCK(st.st_mode) ? "a socket"
                                                  : "not a regular file";
        return path + " is " + kind + ", not a file a history database can be kept in" + fix;
    }
    if (errno != ENOENT) return path + ": " + std::strerror(errno) + fix;
    std::string dir = std::filesystem::path(path).parent_path().string();
    if (dir.empty()) dir = ".";
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        return path + ": the directory " + dir + " does not exist" + fix;
    return std::nullopt;
}

std::string damage_marker(const std::string& path) {
    return path + ".damaged";
}

std::string quick_check(Db& db) {
    Stmt st(db, "PRAGMA quick_check(5)");
    std::string out;
    while (st.step()) {
        if (!out.empty()) out += "; ";
        out += st.text(0);
    }
    return out;
}

Opened open_for_writing(const std::string& path, int busy_timeout_ms) {
    if (const auto why = database_path_problem(path)) throw DbError(SQLITE_CANTOPEN, *why);
    Opened out;
    auto try_open = [&]() {
        Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX);
        configure_for_writing(db, busy_timeout_ms);
        // Reading the schema finds a file that is no database at all; damage deeper in a large
        // file is the background check's (PRAGMA quick_check reads every page: 30 s for 1.2 GB).
        migrate(db);
        return db;
    };
    namespace fs = std::filesystem;
    std::error_code ec;
    bool marked = fs::exists(damage_marker(path), ec);
    if (marked && !fs::exists(path, ec)) {  // the damaged file is gone already
        fs::remove(damage_marker(path), ec);
        marked = false;
    }
    if (!marked) {
        try {
            out.db = try_open();
            return out;
        } catch (const DbError& e) {
            if (!is_corruption(e)) throw;
        }
    }
    // Set the damaged file aside, with its journal, and start a new one.
    const std::string aside = path + ".corrupt-" + utc_stamp();
    fs::rename(path, aside, ec);
    if (ec) throw DbError(SQLITE_CANTOPEN, "cannot set aside " + path + ": " + ec.message());
    for (const char* suffix : {"-wal", "-shm"}) {
        if (fs::exists(path + suffix)) fs::rename(path + suffix, aside + suffix, ec);
    }
    if (marked) fs::rename(damage_marker(path), aside + ".damaged", ec);
    out.set_aside_as = aside;
    out.db = try_open();
    return out;
}

Db open_read_only(const std::string& path) {
    if (!std::filesystem::exists(path))
        throw DbError(SQLITE_CANTOPEN, "cannot open " + path + ": no such file");
    Db db(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
    sqlite3_busy_timeout(db.get(), 2000);
    const auto version = db.scalar_int("PRAGMA user_version");
    if (version == 0)
        throw DbError(SQLITE_NOTADB, path + " is not a sprayd history database (no schema)");
    if (version > kSchemaVersion)
        throw std::runtime_error(path + " has schema version " + std::to_string(version) +
                                 ", newer than this sprayd's " + std::to_string(kSchemaVersion));
    return db;
}

std::string iso_ms(std::int64_t t_ms) {
    std::int64_t secs = t_ms / 1000, ms = t_ms % 1000;
    if (ms < 0) {
        ms += 1000;
        --secs;
    }
    const auto tt = static_cast<std::time_t>(secs);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[80];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<int>(ms));
    return buf;
}

std::optional<std::int64_t> parse_time_ms(const std::string& s) {
    if (s.empty()) return std::nullopt;
    // Seconds since 1970.
    {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() + s.size() && s.find('-') == std::string::npos) {
            // Up to the end of year 9999, as the ISO form: 1e308 or nan is no time (llround
            // would make it -2^63).
            if (!(v >= 0.0 && v < kEndOfYear9999_s)) return std::nullopt;
            return static_cast<std::int64_t>(std::llround(v * 1000.0));
        }
    }
    int Y = 0, M = 0, D = 0, h = 0, m = 0, n = 0;
    double sec = 0.0;
    const char* p = s.c_str();
    int used = 0;
    if (std::sscanf(p, "%4d-%2d-%2d%n", &Y, &M, &D, &used) != 3 || used != 10) return std::nullopt;
    p += used;
    if (*p == 'T' || *p == ' ') {
        ++p;
        if (std::sscanf(p, "%2d:%2d%n", &h, &m, &n) != 2 || n != 5) return std::nullopt;
        p += n;
        if (*p == ':') {
            ++p;
            char* end = nullptr;
            sec = std::strtod(p, &end);
            if (end == p) return std::nullopt;
            p = end;
        }
    }
    // The zone: Z, or an offset from UTC (+01:00, -0500, +01) that is taken off.
    int offset_min = 0;
    if (*p == 'Z') {
        ++p;
    } else if (*p == '+' || *p == '-') {
        const int sign = *p == '-' ? -1 : 1;
        ++p;
        int oh = 0, om = 0, k = 0;
        if (std::sscanf(p, "%2d:%2d%n", &oh, &om, &k) == 2 && k == 5) {
        } else if (std::sscanf(p, "%2d%2d%n", &oh, &om, &k) == 2 && k == 4) {
        } else if (std::sscanf(p, "%2d%n", &oh, &k) == 1 && k == 2) {
            om = 0;
        } else {
            return std::nullopt;
        }
        if (oh < 0 || oh > 23 || om < 0 || om > 59) return std::nullopt;
        p += k;
        offset_min = sign * (oh * 60 + om);
    }
    if (*p != '\0') return std::nullopt;
    // Written so that nan seconds fail too.
    if (Y < 0 || M < 1 || M > 12 || D < 1 || D > 31 || h < 0 || h > 23 || m < 0 || m > 59 ||
        !(sec >= 0.0 && sec < 61.0))
        return std::nullopt;
    std::tm tm{};
    tm.tm_year = Y - 1900;
    tm.tm_mon = M - 1;
    tm.tm_mday = D;
    tm.tm_hour = h;
    tm.tm_min = m;
    const std::time_t t = timegm(&tm);
    return static_cast<std::int64_t>(t) * 1000 +
           static_cast<std::int64_t>(std::llround(sec * 1000)) -
           static_cast<std::int64_t>(offset_min) * 60000;
}

const char* mode_label(std::int64_t mode) {
    switch (mode) {
        case 0:
            return "off";
        case 1:
            return "manual";
        case 2:
            return "pressure";
        case 3:
            return "rate";
        default:
            return "unknown";
    }
}

}  // namespace sprayd::history
