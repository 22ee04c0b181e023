#include "history_commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "client.hpp"
#include "history/export.hpp"
#include "history/schema.hpp"
#include "local_time.hpp"
#include "usage_error.hpp"
#include "wording.hpp"

namespace sprayd::tui {

using nlohmann::json;

namespace {

// "1s", "500ms", "2min", "1h", or a bare number of seconds.
std::int64_t parse_every_ms(const std::string& s) {
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    const std::string unit = s.substr(used);
    double scale = 0;
    if (unit.empty() || unit == "s")
        scale = 1000;
    else if (unit == "ms")
        scale = 1;
    else if (unit == "min" || unit == "m")
        scale = 60000;
    else if (unit == "h")
        scale = 3600000;
    if (used == 0 || scale == 0 || !(v > 0) || !std::isfinite(v))
        throw Usage("--every: \"" + s + "\" is not a duration such as 100ms, 1s, 1min or 1h");
    const auto ms = static_cast<std::int64_t>(std::llround(v * scale));
    if (ms < 1 || ms > 86400000) throw Usage("--every: \"" + s + "\" is not between 1ms and 24h");
    return ms;
}

std::int64_t parse_time(const std::string& s, const char* what) {
    const auto t = history::parse_time_ms(s);
    if (!t)
        throw Usage(std::string(what) + ": \"" + s +
                    "\" is not an ISO 8601 time (2026-12-13, 2026-12-13T08:00 in UTC, "
                    "2026-12-13T09:00+01:00 with its offset) or seconds since 1970");
    return *t;
}

// Progress on stderr, once a second, for exports that take a while.
class Progress {
  public:
    Progress(bool on, std::int64_t total) : on_(on), total_(total), t0_(clock::now()), next_(t0_) {
        next_ += std::chrono::seconds(1);
    }
    void update(std::int64_t rows) {
        if (!on_) return;
        const auto now = clock::now();
        if (now < next_) return;
        next_ = now + std::chrono::seconds(1);
        if (total_ > 0)
            std::fprintf(stderr, "\rsprayctl export: %lld of about %lld rows (%.0f %%)",
                         static_cast<long long>(rows), static_cast<long long>(total_),
                         100.0 * static_cast<double>(rows) / static_cast<double>(total_));
        else
            std::fprintf(stderr, "\rsprayctl export: %lld rows", static_cast<long long>(rows));
        shown_ = true;
    }
    void done(std::int64_t rows, const std::string& where) {
        if (shown_) std::fprintf(stderr, "\n");
        if (on_ || !where.empty())
            std::fprintf(stderr, "sprayctl export: %lld %s%s%s in %.2f s\n",
                         static_cast<long long>(rows), rows == 1 ? "row" : "rows",
                         where.empty() ? "" : " to ", where.c_str(),
                         std::chrono::duration<double>(clock::now() - t0_).count());
    }

  private:
    using clock = std::chrono::steady_clock;
    bool on_;
    std::int64_t total_;
    clock::time_point t0_, next_;
    bool shown_ = false;
};

int run_export(const HistoryOptions& opt, const std::string& socket, bool as_json) {
    const auto table = history::parse_table(opt.table);
    if (!table)
        throw Usage("--table: \"" + opt.table + "\" is not one of samples, events, alarms, jobs");
    history::Query q;
    q.table = *table;
    if (!opt.from.empty()) q.from_ms = parse_time(opt.from, "--from");
    if (!opt.to.empty()) q.to_ms = parse_time(opt.to, "--to");
    if (!opt.every.empty()) {
        if (q.table != history::Table::samples) throw Usage("--every applies to samples only");
        q.every_ms = parse_every_ms(opt.every);
    }
    if (q.from_ms >= q.to_ms) throw Usage("--from must be before --to");
    if (opt.format != "csv" && opt.format != "json" && opt.format != "jsonl")
        throw Usage("--format: \"" + opt.format + "\" is not csv, json or jsonl");

    std::ofstream file;
    std::ostream* out = &std::cout;
    if (!opt.output.empty() && opt.output != "-") {
        file.open(opt.output, std::ios::binary | std::ios::trunc);
        if (!file) throw std::runtime_error("cannot write " + opt.output);
        out = &file;
    }
    // Big buffers: the rows go out in large writes.
    static char buf[1 << 16];
    out->rdbuf()->pubsetbuf(buf, sizeof buf);
    const bool progress = opt.progress || ::isatty(2);
    const std::string where = out == &file ? opt.output : std::string();

    if (!opt.db.empty()) {
        // Straight from the file, read-only: fine while the daemon writes to it.
        history::Db db = history::open_read_only(opt.db);
        history::Cursor cursor(db, q);
        auto writer = history::make_writer(opt.format, *out);
        Progress p(progress, progress ? cursor.source_rows() : 0);
        writer->begin(cursor.columns());
        json row;
        std::int64_t n = 0;
        while (cursor.next(row)) {
            writer->row(row);
            if ((++n & 1023) == 0) p.update(n);
        }
        writer->end();
        if (!*out) throw std::runtime_error("writing the export failed (disk full?)");
        p.done(n, where);
        return 0;
    }

    Client c(socket, 30.0);
    json req = {{"class", "export"}, {"table", opt.table}};
    if (!opt.from.empty()) req["from"] = history::iso_ms(q.from_ms);
    if (!opt.to.empty()) req["to"] = history::iso_ms(q.to_ms);
    if (q.every_ms > 0) req["every_s"] = static_cast<double>(q.every_ms) / 1000.0;
    const json r = c.request(req);
    if (r.value("class", "") == "error") return report_refusal(req, r, as_json, "export");
    std::vector<history::Column> columns;
    for (const auto& name : r["columns"])
        columns.push_back({name.get<std::string>(), ""});
    auto writer = history::make_writer(opt.format, *out);
    writer->begin(columns);
    Progress p(progress, r.value("source_rows", std::int64_t{0}));
    std::int64_t n = 0;
    for (;;) {
        auto m = c.next_message(30.0);
        if (!m) throw ConnectError("sprayd sent nothing for 30 s during the export");
        const std::string cls = m->value("class", "");
        if (cls == "rows") {
            for (const auto& row : (*m)["rows"])
                writer->row(row);
            n += static_cast<std::int64_t>((*m)["rows"].size());
            p.update(n);
        } else if (cls == "export_end") {
            writer->end();
            if (!*out) throw std::runtime_error("writing the export failed (disk full?)");
            p.done(n, where);
            if (m->contains("error")) {
                std::fprintf(stderr, "sprayctl export: stopped after %lld rows: %s\n",
                             static_cast<long long>(n), (*m)["error"].get<std::string>().c_str());
                return 1;
            }
            return 0;
        }
    }
}

int run_history_cmd(const HistoryOptions& opt, const std::string& socket, bool as_json) {
    Client c(socket);
    const json req = {
        {"class", "history"}, {"span_s", opt.span_s}, {"points", 300}, {"events", opt.events}};
    const json r = c.request(req);
    if (r.value("class", "") == "error") return report_refusal(req, r, as_json, "history");
    if (as_json) {
        std::printf("%s\n", r.dump().c_str());
        return 0;
    }
    const auto& p = r["pressure_bar"];
    if (p.empty()) {
        std::printf("no samples in the last %g s\n", opt.span_s);
    } else {
        double lo = 1e9, hi = -1e9, sum = 0;
        for (const auto& v : p) {
            const double x = v.get<double>();
            lo = std::min(lo, x);
            hi = std::max(hi, x);
            sum += x;
        }
        std::printf(
            "pressure over the last %g s (%zu points, every %g s): mean %.3f bar, "
            "min %.3f, max %.3f\n",
            opt.span_s, p.size(), r.value("every_s", 0.0), sum / static_cast<double>(p.size()), lo,
            hi);
    }
    std::printf("%-25s %-12s %-10s %s\n", "time (local)", "event", "by", "change");
    const auto& ev = r["events"];
    for (auto it = ev.rbegin(); it != ev.rend(); ++it) {
        const json& e = *it;
        std::string change;
        if (e.contains("old")) change = e["old"].get<std::string>() + " -> ";
        if (e.contains("new")) change += e["new"].get<std::string>();
        if (e.contains("note")) change += " (" + e["note"].get<std::string>() + ")";
        if (e.value("kind", "") == "ack")
            change = ack_event_text(e.value("new", ""), e.value("note", ""));
        std::printf("%-25s %-12s %-10s %s\n", local_time_text(e.value("time", "")).c_str(),
                    e.value("kind", "").c_str(), e.value("actor", "").c_str(), change.c_str());
    }
    return 0;
}

int run_job(const HistoryOptions& opt, const std::string& socket, bool as_json) {
    const auto& a = opt.job_args;
    json req;
    if (a.empty()) {
        req = {{"class", "status"}};
    } else if (a[0] == "start") {
        req = {{"class", "job"}, {"action", "start"}};
        if (a.size() > 1) {
            std::string name;
            for (std::size_t i = 1; i < a.size(); ++i)
                name += (i > 1 ? " " : "") + a[i];
            req["name"] = name;
        }
        if (opt.switch_jobs) req["switch"] = true;
        put_job_record(opt.record, req);
    } else if (a[0] == "stop" && a.size() == 1) {
        req = {{"class", "job"}, {"action", "stop"}};
    } else {
        throw Usage("usage: sprayctl job [start [NAME] [--switch] | stop]");
    }
    Client c(socket);
    const json r = c.request(req);
    if (r.value("class", "") == "error") return report_refusal(req, r, as_json, "job");
    if (as_json) {
        std::printf("%s\n", r.dump().c_str());
        return 0;
    }
    const json* j = nullptr;
    if (r.contains("job")) j = &r["job"];
    if (r.contains("stopped")) j = &r["stopped"];
    if (j == nullptr) {
        std::printf("no job running (sprayctl job start NAME starts one)\n");
        return 0;
    }
    std::printf("%s \"%s\", started %s: %.4f ha, %.2f L\n",
                r.contains("stopped") ? "stopped" : "job", j->value("name", "").c_str(),
                local_time_text(j->value("started", "")).c_str(), j->value("area_ha", 0.0),
                j->value("volume_l", 0.0));
    return 0;
}
}  // namespace

void add_history_commands(CLI::App& app, HistoryOptions& opt) {
    auto* e = app.add_subcommand(
        "export",
        "Export samples, events, alarms or jobs as CSV, JSON or JSON lines, through sprayd or "
        "straight from a database file (--db)");
    auto* table = e->add_option("--table", opt.table, "samples, events, alarms or jobs");
    add_job_export_option(e, table, opt.record_export);
    e->add_option("--from", opt.from,
                  "From this time (ISO 8601: 2026-12-13T06:00Z, 2026-12-13T07:00+01:00; UTC when no "
                  "offset is given; or seconds since 1970)");
    e->add_option("--to", opt.to, "Up to (not including) this time");
    e->add_option("--format", opt.format,
                  "csv (default), json or jsonl; with --job: geojson, isoxml, shapefile or report");
    e->add_option("--every", opt.every,
                  "Samples only: one row per interval (mean, min, max), e.g. 1s, 10s, 1min");
    e->add_option("-o,--output", opt.output, "Write to FILE (default: standard output)");
    e->add_option("--db", opt.db,
                  "Read this history file directly, without a daemon (read-only; fine while "
                  "sprayd runs)");
    e->add_flag("--progress", opt.progress,
                "Show progress on stderr (default when it is a terminal)");
    auto* h = app.add_subcommand("history", "Recent events and the pressure over a time span");
    h->add_option("--span", opt.span_s, "Seconds back from now (default 600)")
        ->check(CLI::Range(1.0, 86400.0));
    h->add_option("--events", opt.events, "How many recent events (default 20)")
        ->check(CLI::Range(0, 200));
    auto* j = app.add_subcommand("job", "job start [NAME] | job stop | job: the job being sprayed");
    j->add_option("args", opt.job_args, "start [NAME] or stop");
    j->add_flag("--switch", opt.switch_jobs,
                "job start: close the running job and start this one (without it, a running "
                "job is kept and the start refused)");
    add_job_record_options(j, opt.record);
    for (auto* sub : {e, h, j})
        sub->fallthrough();
}

bool is_history_command(CLI::App& app) {
    return app.got_subcommand("export") || app.got_subcommand("history") ||
           app.got_subcommand("job");
}

int run_history(CLI::App& app, const HistoryOptions& opt, const std::string& socket,
                bool json_out) {
    const std::string path = socket.empty() ? default_socket() : socket;
    const char* name = app.got_subcommand("export")    ? "export"
                       : app.got_subcommand("history") ? "history"
                                                       : "job";
    try {
        if (app.got_subcommand("export")) {
            if (opt.record_export.job)
                return run_job_export(opt.record_export, opt.format, opt.db, opt.output, path,
                                      opt.progress);
            if (opt.table.empty()) throw Usage("export: give --table TABLE, or --job ID for a job's map");
            return run_export(opt, path, json_out);
        }
        if (app.got_subcommand("history")) return run_history_cmd(opt, path, json_out);
        return run_job(opt, path, json_out);
    } catch (const Usage& e) {
        std::fprintf(stderr, "sprayctl %s: %s\n", name, e.what());
        return 2;
    } catch (const ConnectError& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    } catch (const history::DbError& e) {
        std::fprintf(stderr, "sprayctl %s: %s\n", name, e.what());
        return 1;
    }
}

}  // namespace sprayd::tui
