#include "history_command.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "history/export.hpp"
#include "history/schema.hpp"
#include "history/writer.hpp"

namespace sprayd::bench {

namespace fs = std::filesystem;
using nlohmann::json;
using clk = std::chrono::steady_clock;

namespace {
constexpr std::int64_t kT0 = 1797148800000;  // 2026-12-13T08:00:00Z

history::SampleRow row(std::int64_t i, double hz) {
    history::SampleRow r;
    r.t_ms = kT0 + static_cast<std::int64_t>(static_cast<double>(i) * 1000.0 / hz);
    // Values that change as a sprayer's do, so that SQLite stores what it would really store.
    const double t = static_cast<double>(i) / hz;
    r.pressure_bar = 2.5 + 0.4 * std::sin(t * 0.7) + 0.01 * std::sin(t * 145.0);
    r.setpoint_bar = 2.5 + 0.4 * std::sin(t * 0.7);
    r.speed_kmh = 8.0 + std::sin(t * 0.05);
    r.valve_deg = 70.5 + 0.8 * std::sin(t * 0.7);
    r.voltage_v = 0.3 * std::sin(t * 3.0);
    r.mode = 3;
    r.sections = 0x3F;
    r.target_rate_lha = 200;
    r.actual_rate_lha = 199.0 + std::sin(t);
    r.area_ha_total = t * 8.0 / 3.6 * 3.0 / 10000.0;
    r.volume_l_total = t * 1.333 * 48.0 / 60.0;
    return r;
}

double seconds_since(clk::time_point t0) {
    return std::chrono::duration<double>(clk::now() - t0).count();
}

std::uintmax_t db_bytes(const std::string& path) {
    std::uintmax_t n = 0;
    for (const char* s : {"", "-wal", "-shm"}) {
        std::error_code ec;
        const auto sz = fs::file_size(path + s, ec);
        if (!ec) n += sz;
    }
    return n;
}

// Rows in batches of `batch`, each batch one commit, as fast as the writer takes them.
double insert_rate(const std::string& path, int rows, int batch) {
    history::WriterConfig c{path};
    c.commit_interval_s = 0.001;
    c.max_backlog_rows = static_cast<std::size_t>(rows) + 1;
    history::Writer w(c);
    w.open();
    if (!w.status().open) throw std::runtime_error(w.status().problem);
    w.start();
    std::vector<history::SampleRow> b;
    const auto t0 = clk::now();
    for (int i = 0; i < rows; i += batch) {
        b.clear();
        for (int k = i; k < std::min(rows, i + batch); ++k)
            b.push_back(row(k, 1000.0));
        w.add_samples(b);
        w.flush(60.0);
    }
    const double dt = seconds_since(t0);
    w.stop();
    return rows / dt;
}

// Fed the way the daemon's server feeds it: every 10 ms, the rows of those 10 ms.
struct Feed {
    double cpu_pct, wall_s;
    std::uint64_t written, dropped;
};
Feed realtime_feed(const std::string& path, double hz, double seconds) {
    history::WriterConfig c{path};
    history::Writer w(c);
    w.open();
    w.start();
    const int per_tick = static_cast<int>(hz / 100.0 + 0.5);
    std::vector<history::SampleRow> b;
    std::int64_t i = 0;
    const auto t0 = clk::now();
    auto next = t0;
    const double cpu0 = w.cpu_seconds();
    while (seconds_since(t0) < seconds) {
        next += std::chrono::milliseconds(10);
        std::this_thread::sleep_until(next);
        b.clear();
        for (int k = 0; k < std::max(1, per_tick); ++k)
            b.push_back(row(i++, hz));
        w.add_samples(b);
    }
    w.flush(10.0);
    const double wall = seconds_since(t0);
    const double cpu = w.cpu_seconds() - cpu0;
    w.stop();
    const auto st = w.status();
    return {100.0 * cpu / wall, wall, st.rows_written, st.rows_dropped};
}
}  // namespace

void add_history_command(CLI::App& app, HistoryOptions& opt) {
    auto* h = app.add_subcommand("history",
                                 "History writer figures: insert rate by batch size, the writer's "
                                 "CPU at 100 Hz and 1 kHz, bytes per hour, export of an hour to "
                                 "CSV");
    h->add_option("--hours", opt.hours, "Hours of 100 Hz samples for the size and export figures")
        ->check(CLI::Range(0.0001, 24.0));
    h->add_option("--realtime-s", opt.realtime_s, "Seconds each real-time feed runs")
        ->check(CLI::Range(0.1, 600.0));
    h->add_option("--insert-rows", opt.insert_rows, "Rows per insert-rate measurement")
        ->check(CLI::Range(100, 10000000));
    h->add_option("--dir", opt.dir, "Directory for the database files (default: a temporary one)");
    h->add_flag("--json", opt.json, "Print the figures as one JSON object");
}

int run_history(const HistoryOptions& opt) {
    std::string dir = opt.dir;
    bool own_dir = false;
    if (dir.empty()) {
        std::string t = (fs::temp_directory_path() / "spraybench-history-XXXXXX").string();
        if (::mkdtemp(t.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
        dir = t;
        own_dir = true;
    }
    json out;

    // 1. Sustained insert rate by batch size.
    json rates = json::object();
    for (int batch : {10, 100, 1000, 10000}) {
        if (batch > opt.insert_rows) continue;
        const std::string p = dir + "/insert-" + std::to_string(batch) + ".db";
        const double r = insert_rate(p, opt.insert_rows, batch);
        rates[std::to_string(batch)] = std::round(r);
        if (!opt.json)
            std::fprintf(stderr, "insert: %6d rows per commit: %9.0f rows/s\n", batch, r);
        fs::remove(p);
        fs::remove(p + "-wal");
        fs::remove(p + "-shm");
    }
    out["insert_rows_per_s_by_batch"] = rates;

    // 2. The writer's CPU, fed as the daemon feeds it.
    for (double hz : {100.0, 1000.0}) {
        const std::string p = dir + "/feed-" + std::to_string(static_cast<int>(hz)) + ".db";
        const Feed f = realtime_feed(p, hz, opt.realtime_s);
        const std::string key = hz == 100.0 ? "writer_cpu_pct_100hz" : "writer_cpu_pct_1khz";
        out[key] = std::round(f.cpu_pct * 100.0) / 100.0;
        out[hz == 100.0 ? "feed_dropped_100hz" : "feed_dropped_1khz"] = f.dropped;
        if (!opt.json)
            std::fprintf(
                stderr,
                "writer at %4.0f Hz: %.2f %% of one core over %.1f s (%llu rows, %llu dropped)\n",
                hz, f.cpu_pct, f.wall_s, static_cast<unsigned long long>(f.written),
                static_cast<unsigned long long>(f.dropped));
    }

    // 3. Bytes per hour, and 4. the export of that hour to CSV.
    const std::string p = dir + "/hour.db";
    const auto rows = static_cast<std::int64_t>(opt.hours * 3600.0 * 100.0);
    {
        history::WriterConfig c{p};
        c.commit_interval_s = 0.001;
        history::Writer w(c);
        w.open();
        w.start();
        std::vector<history::SampleRow> b;
        for (std::int64_t i = 0; i < rows; i += 5000) {
            b.clear();
            for (std::int64_t k = i; k < std::min(rows, i + 5000); ++k)
                b.push_back(row(k, 100.0));
            w.add_samples(b);
            w.flush(60.0);
        }
        w.stop();
        history::Db db(p, SQLITE_OPEN_READWRITE);
        db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
    }
    const double bytes_per_hour = static_cast<double>(db_bytes(p)) / opt.hours;
    out["db_bytes_per_hour_100hz"] = std::round(bytes_per_hour);
    if (!opt.json)
        std::fprintf(stderr, "database: %.1f MB per hour at 100 Hz (%lld rows)\n",
                     bytes_per_hour / 1e6, static_cast<long long>(rows));
    {
        const std::string csv = dir + "/hour.csv";
        const auto t0 = clk::now();
        history::Db db = history::open_read_only(p);
        history::Query q;
        history::Cursor cur(db, q);
        std::ofstream f(csv, std::ios::binary);
        static char buf[1 << 16];
        f.rdbuf()->pubsetbuf(buf, sizeof buf);
        auto w = history::make_writer("csv", f);
        w->begin(cur.columns());
        json r;
        std::int64_t n = 0;
        while (cur.next(r)) {
            w->row(r);
            ++n;
        }
        w->end();
        f.close();
        const double dt = seconds_since(t0);
        out["export_csv_s"] = std::round(dt * 1000.0) / 1000.0;
        out["export_rows"] = n;
        out["export_csv_bytes"] = fs::file_size(csv);
        if (!opt.json)
            std::fprintf(stderr, "export: %lld rows to CSV in %.3f s (%.1f MB)\n",
                         static_cast<long long>(n), dt,
                         static_cast<double>(fs::file_size(csv)) / 1e6);
    }
    if (opt.json) std::printf("%s\n", out.dump().c_str());
    if (own_dir) fs::remove_all(dir);
    return 0;
}

}  // namespace sprayd::bench
