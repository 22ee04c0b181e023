// Reading the history back out: a cursor over one table and time range (downsampled on the
// way if asked), one row at a time, and writers for CSV, JSON and JSON lines. Constant memory
// whatever the range: nothing is collected, every row goes out as it is read. Used by the
// daemon (sprayctl export, the history request) and by sprayctl --db on a file.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "history/sqlite.hpp"

namespace sprayd::history {

enum class Table { samples, events, alarms, jobs };
std::optional<Table> parse_table(std::string_view s);
std::string_view table_name(Table t);

struct Query {
    Table table = Table::samples;
    std::int64_t from_ms = std::numeric_limits<std::int64_t>::min();
    std::int64_t to_ms = std::numeric_limits<std::int64_t>::max();  // exclusive
    std::int64_t every_ms = 0;  // samples only: one row per interval (mean, min, max)
};

struct Column {
    std::string name;         // with its unit: pressure_bar, speed_kmh, time
    std::string description;  // for docs/HISTORY.md and --help
};

class Cursor {
  public:
    /// Throws DbError, or std::invalid_argument for a query that makes no sense.
    Cursor(Db& db, const Query& q);
    const std::vector<Column>& columns() const { return columns_; }
    /// The next row as display values (ISO 8601 times, mode names, numbers rounded to their
    /// resolution; null for "none"); false at the end.
    bool next(nlohmann::json& row);
    /// The number of stored rows the query reads (for progress), counted once.
    std::int64_t source_rows();
    /// The time of the row next() returned last (an interval's start when downsampling), ms.
    std::int64_t row_time_ms() const { return row_t_ms_; }
    /// Bounds the work of the next calls: once `rows` more stored rows have been read, next()
    /// returns false with paused() true, the interval being filled kept, until the next call
    /// of pause_after(). An interval of a day over the raw samples is millions of rows: read
    /// in bounded steps, whoever asked for it.
    void pause_after(std::int64_t rows) { read_limit_ = rows_read_ + rows; }
    bool paused() const { return !done_ && rows_read_ >= read_limit_; }
    /// Stored rows read so far.
    std::int64_t rows_read() const { return rows_read_; }
    /// Ends the read transaction between two steps (a WAL reader holds back checkpoints for
    /// as long as it stays open); the next call of next() goes on after the last row read.
    /// Rows written meanwhile past that row are read too: a suspended export is no snapshot.
    void suspend();

  private:
    bool next_bucket(nlohmann::json& row);
    bool step();
    void bind_range();

    static constexpr std::int64_t kNoKey = std::numeric_limits<std::int64_t>::min();

    Db& db_;
    Query q_;
    std::vector<Column> columns_;
    Stmt st_;
    std::string from_table_;
    bool aggregated_source_ = false;
    // The bucket being filled (downsampling).
    struct Bucket {
        std::int64_t t_ms = 0;
        double n = 0, p_sum = 0, p_min = 0, p_max = 0, sp_sum = 0, v_sum = 0, deg_sum = 0,
               u_sum = 0, tr_sum = 0, ar_sum = 0;
        std::int64_t mode = 0, sections = 0;
    } bucket_;
    bool have_bucket_ = false, done_ = false;
    // Where a suspended cursor goes on: the last row's time and, where times can repeat
    // (events, alarms, jobs), its id.
    bool keyed_by_id_ = false, suspended_ = false;
    int id_column_ = 0;
    std::int64_t key_t_ms_ = kNoKey, key_id_ = kNoKey;
    std::int64_t row_t_ms_ = 0;
    std::int64_t rows_read_ = 0;
    std::int64_t read_limit_ = std::numeric_limits<std::int64_t>::max();
};

/// The open sections of a mask, as people number them: "1 2 3 5" (empty: all closed).
std::string sections_label(std::int64_t mask);

class RowWriter {
  public:
    virtual ~RowWriter() = default;
    virtual void begin(const std::vector<Column>& columns) = 0;
    virtual void row(const nlohmann::json& values) = 0;
    virtual void end() = 0;
};

/// "csv", "json" (one array of objects) or "jsonl" (one object per line). Throws
/// std::invalid_argument naming the allowed formats.
std::unique_ptr<RowWriter> make_writer(std::string_view format, std::ostream& out);

/// A recent series for a dashboard: `points` means of pressure and set-point over the `span_ms`
/// before `to_ms`, from the finest table that covers it. t is seconds relative to `to_ms`.
struct Series {
    double every_s = 0.0;
    std::vector<double> t, pressure_bar, setpoint_bar;
};
Series recent_series(Db& db, std::int64_t to_ms, std::int64_t span_ms, int points);

}  // namespace sprayd::history
