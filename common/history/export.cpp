#include "history/export.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "history/schema.hpp"
#include "units/round.hpp"

namespace sprayd::history {

using nlohmann::json;

namespace {
using units::round_to;

const std::vector<Column>& sample_columns() {
    static const std::vector<Column> c = {
        {"time", "ISO 8601 UTC, ms"},
        {"pressure_bar", "boom pressure (50 ms mean), bar"},
        {"setpoint_bar", "active pressure set-point, bar"},
        {"speed_kmh", "ground speed, km/h"},
        {"valve_deg", "valve angle estimate, degrees"},
        {"voltage_v", "motor voltage commanded, V (negative opens)"},
        {"mode", "off, manual, pressure or rate"},
        {"sections", "open sections, e.g. \"1 2 3 4 5 6\""},
        {"target_rate_lha", "target rate, L/ha"},
        {"actual_rate_lha", "rate the measured pressure gives at this speed, L/ha"}};
    return c;
}
const std::vector<Column>& bucket_columns() {
    static const std::vector<Column> c = {{"time", "start of the interval, ISO 8601 UTC"},
                                          {"samples", "samples in the interval"},
                                          {"pressure_bar", "mean pressure, bar"},
                                          {"pressure_min_bar", "lowest pressure, bar"},
                                          {"pressure_max_bar", "highest pressure, bar"},
                                          {"setpoint_bar", "mean set-point, bar"},
                                          {"speed_kmh", "mean speed, km/h"},
                                          {"valve_deg", "mean valve angle estimate, degrees"},
                                          {"voltage_v", "mean motor voltage, V"},
                                          {"mode", "mode at the end of the interval"},
                                          {"sections", "open sections at the end of the interval"},
                                          {"target_rate_lha", "mean target rate, L/ha"},
                                          {"actual_rate_lha", "mean actual rate, L/ha"}};
    return c;
}
const std::vector<Column>& event_columns() {
    static const std::vector<Column> c = {
        {"time", "ISO 8601 UTC, ms"},
        {"kind",
         "setpoint, rate, speed, gains, mode, sections, controller, job, alarm, "
         "speed_source, history, startup, shutdown"},
        {"actor", "who: the user name, or config, startup, safety, scenario, sprayd"},
        {"old", "the value before"},
        {"new", "the value after"},
        {"note", "more, e.g. \"forced beyond the stability bound\""}};
    return c;
}
const std::vector<Column>& alarm_columns() {
    static const std::vector<Column> c = {
        {"raised", "ISO 8601 UTC, ms"},
        {"code", "the alarm code (docs/PROTOCOL.md)"},
        {"cleared", "ISO 8601 UTC, ms; empty while active"},
        {"cleared_by", "condition (it went away) or shutdown (sprayd stopped while active)"},
        {"duration_s", "raised to cleared, s"},
        {"message", "what the operator was told"}};
    return c;
}
const std::vector<Column>& job_columns() {
    static const std::vector<Column> c = {
        {"started", "ISO 8601 UTC, ms"},   {"stopped", "ISO 8601 UTC, ms; empty while running"},
        {"name", "the job's name"},        {"area_ha", "area sprayed, ha"},
        {"volume_l", "volume sprayed, L"}, {"rate_lha", "volume / area, L/ha"}};
    return c;
}

json text_or_null(const Stmt& st, int c) {
    if (st.type(c) == SQLITE_NULL) return nullptr;
    return std::string(st.text(c));
}
json time_or_null(const Stmt& st, int c) {
    if (st.type(c) == SQLITE_NULL) return nullptr;
    return iso_ms(st.int64(c));
}
}  // namespace

std::optional<Table> parse_table(std::string_view s) {
    if (s == "samples") return Table::samples;
    if (s == "events") return Table::events;
    if (s == "alarms") return Table::alarms;
    if (s == "jobs") return Table::jobs;
    return std::nullopt;
}

std::string_view table_name(Table t) {
    switch (t) {
        case Table::samples:
            return "samples";
        case Table::events:
            return "events";
        case Table::alarms:
            return "alarms";
        case Table::jobs:
            return "jobs";
    }
    return "samples";
}

std::string sections_label(std::int64_t mask) {
    std::string out;
    for (int i = 0; i < 32; ++i)
        if ((mask >> i) & 1) out += (out.empty() ? "" : " ") + std::to_string(i + 1);
    return out;
}

Cursor::Cursor(Db& db, const Query& q) : db_(db), q_(q) {
    if (q.from_ms >= q.to_ms) throw std::invalid_argument("--from must be before --to");
    if (q.every_ms < 0) throw std::invalid_argument("--every must be positive");
    if (q.every_ms > 0 && q.table != Table::samples)
        throw std::invalid_argument("--every applies to samples only");
    switch (q.table) {
        case Table::samples:
            if (q.every_ms == 0) {
                columns_ = sample_columns();
                from_table_ = "samples";
                st_ = Stmt(db_,
                           "SELECT t_ms, pressure_bar, setpoint_bar, speed_kmh, valve_deg, "
                           "voltage_v, mode, sections, target_rate_lha, actual_rate_lha FROM "
                           "samples WHERE t_ms >= ?1 AND t_ms < ?2 ORDER BY t_ms");
            } else {
                columns_ = bucket_columns();
                // The finest table whose intervals divide the asked one.
                if (q.every_ms % 60000 == 0)
                    from_table_ = "samples_1m";
                else if (q.every_ms % 1000 == 0)
                    from_table_ = "samples_1s";
                else
                    from_table_ = "samples";
                aggregated_source_ = from_table_ != "samples";
                if (aggregated_source_)
                    st_ = Stmt(db_,
                               "SELECT t_ms, n, pressure_mean, pressure_min, pressure_max, "
                               "setpoint_mean, speed_mean, valve_deg_mean, voltage_mean, "
                               "mode, sections, target_rate_mean, actual_rate_mean FROM " +
                                   from_table_ + " WHERE t_ms >= ?1 AND t_ms < ?2 ORDER BY t_ms");
                else
                    st_ = Stmt(db_,
                               "SELECT t_ms, 1, pressure_bar, pressure_bar, pressure_bar, "
                               "setpoint_bar, speed_kmh, valve_deg, voltage_v, mode, sections, "
                               "target_rate_lha, actual_rate_lha FROM samples WHERE t_ms >= ?1 "
                               "AND t_ms < ?2 ORDER BY t_ms");
            }
            break;
        case Table::events:
            columns_ = event_columns();
            from_table_ = "events";
            st_ = Stmt(db_,
                       "SELECT t_ms, kind, actor, old, new, note, id FROM events WHERE t_ms >= ?1 "
                       "AND t_ms < ?2 AND NOT (t_ms = ?3 AND id <= ?4) ORDER BY t_ms, id");
            id_column_ = 6;
            break;
        case Table::alarms:
            columns_ = alarm_columns();
            from_table_ = "alarms";
            st_ = Stmt(db_,
                       "SELECT raised_ms, code, cleared_ms, cleared_by, message, id FROM alarms "
                       "WHERE raised_ms >= ?1 AND raised_ms < ?2 AND NOT (raised_ms = ?3 AND id "
                       "<= ?4) ORDER BY raised_ms, id");
            id_column_ = 5;
            break;
        case Table::jobs:
            columns_ = job_columns();
            from_table_ = "jobs";
            st_ = Stmt(db_,
                       "SELECT started_ms, stopped_ms, name, area_ha, volume_l, id FROM jobs WHERE "
                       "started_ms >= ?1 AND started_ms < ?2 AND NOT (started_ms = ?3 AND id <= "
                       "?4) ORDER BY started_ms, id");
            id_column_ = 5;
            break;
    }
    keyed_by_id_ = q.table != Table::samples;
    bind_range();
}

void Cursor::bind_range() {
    if (!keyed_by_id_) {  // the samples' tables: the time is the key
        st_.bind(1, key_t_ms_ == kNoKey ? q_.from_ms : std::max(q_.from_ms, key_t_ms_ + 1));
        st_.bind(2, q_.to_ms);
        return;
    }
    st_.bind(1, std::max(q_.from_ms, key_t_ms_)).bind(2, q_.to_ms);
    st_.bind(3, key_t_ms_).bind(4, key_id_);
}

bool Cursor::step() {
    if (suspended_) {
        suspended_ = false;
        bind_range();
    }
    if (!st_.step()) return false;
    key_t_ms_ = st_.int64(0);
    if (keyed_by_id_) key_id_ = st_.int64(id_column_);
    return true;
}

void Cursor::suspend() {
    if (done_ || suspended_) return;
    st_.reset();
    suspended_ = true;
}

std::int64_t Cursor::source_rows() {
    const char* col = q_.table == Table::alarms ? "raised_ms"
                      : q_.table == Table::jobs ? "started_ms"
                                                : "t_ms";
    Stmt c(db_,
           "SELECT count(*) FROM " + from_table_ + " WHERE " + col + " >= ?1 AND " + col + " < ?2");
    c.bind(1, q_.from_ms).bind(2, q_.to_ms);
    return c.step() ? c.int64(0) : 0;
}

bool Cursor::next(json& row) {
    if (paused()) return false;
    if (q_.table == Table::samples && q_.every_ms > 0) return next_bucket(row);
    if (done_ || !step()) {
        done_ = true;
        return false;
    }
    ++rows_read_;
    row_t_ms_ = st_.int64(0);
    switch (q_.table) {
        case Table::samples:
            row = json::array({iso_ms(st_.int64(0)), st_.real(1), st_.real(2), st_.real(3),
                               st_.real(4), st_.real(5), mode_label(st_.int64(6)),
                               sections_label(st_.int64(7)), st_.real(8), st_.real(9)});
            break;
        case Table::events:
            row = json::array({iso_ms(st_.int64(0)), std::string(st_.text(1)),
                               std::string(st_.text(2)), text_or_null(st_, 3), text_or_null(st_, 4),
                               text_or_null(st_, 5)});
            break;
        case Table::alarms: {
            json duration = nullptr;
            if (st_.type(2) != SQLITE_NULL)
                duration =
                    round_to(static_cast<double>(st_.int64(2) - st_.int64(0)) / 1000.0, 0.001);
            row = json::array({iso_ms(st_.int64(0)), std::string(st_.text(1)), time_or_null(st_, 2),
                               text_or_null(st_, 3), duration, std::string(st_.text(4))});
            break;
        }
        case Table::jobs: {
            const double area = st_.real(3), volume = st_.real(4);
            row = json::array({iso_ms(st_.int64(0)), time_or_null(st_, 1), std::string(st_.text(2)),
                               round_to(area, 1e-4), round_to(volume, 0.01),
                               area > 0 ? json(round_to(volume / area, 0.1)) : json(nullptr)});
            break;
        }
    }
    return true;
}

bool Cursor::next_bucket(json& row) {
    auto emit = [&](const Bucket& b) {
        const double n = b.n;
        row_t_ms_ = b.t_ms;
        row = json::array(
            {iso_ms(b.t_ms), static_cast<std::int64_t>(std::llround(n)),
             round_to(b.p_sum / n, 1e-4), round_to(b.p_min, 1e-4), round_to(b.p_max, 1e-4),
             round_to(b.sp_sum / n, 1e-4), round_to(b.v_sum / n, 1e-3),
             round_to(b.deg_sum / n, 1e-4), round_to(b.u_sum / n, 1e-3), mode_label(b.mode),
             sections_label(b.sections), round_to(b.tr_sum / n, 0.1), round_to(b.ar_sum / n, 0.1)});
    };
    while (!done_) {
        if (paused()) return false;
        if (!step()) {
            done_ = true;
            if (have_bucket_) {
                have_bucket_ = false;
                emit(bucket_);
                return true;
            }
            return false;
        }
        ++rows_read_;
        const std::int64_t t = st_.int64(0);
        const std::int64_t start = t - ((t % q_.every_ms) + q_.every_ms) % q_.every_ms;
        const double n = static_cast<double>(st_.int64(1));
        bool emitted = false;
        if (have_bucket_ && start != bucket_.t_ms) {
            emit(bucket_);
            emitted = true;
            have_bucket_ = false;
        }
        if (!have_bucket_) {
            bucket_ = Bucket{};
            bucket_.t_ms = start;
            bucket_.p_min = st_.real(3);
            bucket_.p_max = st_.real(4);
            have_bucket_ = true;
        }
        Bucket& b = bucket_;
        b.n += n;
        b.p_sum += st_.real(2) * n;
        b.p_min = std::min(b.p_min, st_.real(3));
        b.p_max = std::max(b.p_max, st_.real(4));
        b.sp_sum += st_.real(5) * n;
        b.v_sum += st_.real(6) * n;
        b.deg_sum += st_.real(7) * n;
        b.u_sum += st_.real(8) * n;
        b.mode = st_.int64(9);
        b.sections = st_.int64(10);
        b.tr_sum += st_.real(11) * n;
        b.ar_sum += st_.real(12) * n;
        if (emitted) return true;
    }
    return false;
}

namespace {
class CsvWriter final : public RowWriter {
  public:
    explicit CsvWriter(std::ostream& out) : out_(out) {}
    void begin(const std::vector<Column>& columns) override {
        for (std::size_t i = 0; i < columns.size(); ++i)
            out_ << (i ? "," : "") << columns[i].name;
        out_ << '\n';
    }
    void row(const json& values) override {
        bool first = true;
        for (const auto& v : values) {
            if (!first) out_ << ',';
            first = false;
            if (v.is_null()) continue;
            if (v.is_string()) {
                text(v.get_ref<const std::string&>());
            } else if (v.is_number_float()) {
                char buf[32];
                auto r = std::to_chars(buf, buf + sizeof buf, v.get<double>());
                out_.write(buf, r.ptr - buf);
            } else {
                out_ << v.dump();
            }
        }
        out_ << '\n';
    }
    void end() override { out_.flush(); }

  private:
    // A text cell (job names, notes and actors come from users): a spreadsheet must not take
    // it for a formula, so one that starts like one gets a ' in front and quotes, as the CSV
    // injection guidance says; control bytes (NUL, newline, ...) are written as \xNN, never
    // raw. Numbers are written as numbers, minus sign and all.
    void text(const std::string& s) {
        const bool formula =
            !s.empty() && std::string_view("=+-@\t\r\n").find(s[0]) != std::string_view::npos;
        std::string t = formula ? "'" : "";
        for (const char c : s) {
            const auto u = static_cast<unsigned char>(c);
            if (u < 0x20 || u == 0x7F) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\x%02x", u);
                t += buf;
            } else {
                t += c;
            }
        }
        if (!formula && t.find_first_of(",\"") == std::string::npos) {
            out_ << t;
            return;
        }
        out_ << '"';
        for (const char c : t) {
            if (c == '"') out_ << '"';
            out_ << c;
        }
        out_ << '"';
    }

    std::ostream& out_;
};

class JsonWriter final : public RowWriter {
  public:
    JsonWriter(std::ostream& out, bool lines) : out_(out), lines_(lines) {}
    void begin(const std::vector<Column>& columns) override {
        for (const auto& c : columns)
            names_.push_back(c.name);
        if (!lines_) out_ << '[';
    }
    void row(const json& values) override {
        json o = json::object();
        for (std::size_t i = 0; i < names_.size() && i < values.size(); ++i)
            o[names_[i]] = values[i];
        if (!lines_) out_ << (first_ ? "\n" : ",\n");
        // Text from a file sprayd did not write may not be UTF-8: replaced, never a throw.
        out_ << o.dump(-1, ' ', false, json::error_handler_t::replace);
        if (lines_) out_ << '\n';
        first_ = false;
    }
    void end() override {
        if (!lines_) out_ << (first_ ? "]\n" : "\n]\n");
        out_.flush();
    }

  private:
    std::ostream& out_;
    bool lines_;
    bool first_ = true;
    std::vector<std::string> names_;
};
}  // namespace

std::unique_ptr<RowWriter> make_writer(std::string_view format, std::ostream& out) {
    if (format == "csv") return std::make_unique<CsvWriter>(out);
    if (format == "json") return std::make_unique<JsonWriter>(out, false);
    if (format == "jsonl") return std::make_unique<JsonWriter>(out, true);
    throw std::invalid_argument("format \"" + std::string(format) +
                                "\" is not one of csv, json, jsonl");
}

Series recent_series(Db& db, std::int64_t to_ms, std::int64_t span_ms, int points) {
    Series s;
    const std::int64_t every = std::max<std::int64_t>(1, span_ms / std::max(1, points));
    Query q;
    q.table = Table::samples;
    q.from_ms = to_ms - span_ms;
    q.to_ms = to_ms + 1;
    // Round the interval to what the tables hold, so that the coarser tables can serve.
    q.every_ms = every >= 60000  ? every / 60000 * 60000
                 : every >= 1000 ? every / 1000 * 1000
                                 : every;
    s.every_s = static_cast<double>(q.every_ms) / 1000.0;
    Cursor c(db, q);
    json row;
    while (c.next(row)) {
        s.t.push_back(round_to(static_cast<double>(c.row_time_ms() - to_ms) / 1000.0, 0.001));
        s.pressure_bar.push_back(row[2].get<double>());
        s.setpoint_bar.push_back(row[5].get<double>());
    }
    return s;
}

}  // namespace sprayd::history
