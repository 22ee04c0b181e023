// The history with the real daemon: kill -9 and restart, a full disk (RLIMIT_FSIZE), the file
// held by another process in BEGIN EXCLUSIVE, a corrupt file at start-up, and the export
// through the daemon against the export straight from the file. In every fault the control
// loop keeps its period and the pressure stays regulated.
#include <gtest/gtest.h>
#include <pwd.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "raw_client.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::wait_for;
using sprayd::tui::Client;
namespace h = sprayd::history;
namespace fs = std::filesystem;

namespace {
std::string shipped_config() {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string config_with(const std::vector<std::pair<std::string, std::string>>& edits) {
    std::string cfg = shipped_config();
    for (const auto& [from, to] : edits) {
        const auto at = cfg.find(from);
        if (at == std::string::npos) throw std::runtime_error("not in the config: " + from);
        cfg.replace(at, from.size(), to);
    }
    return cfg;
}

std::int64_t now_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

bool has_alarm(const json& st, const std::string& code) {
    for (const auto& a : st["alarms"])
        if (a["code"] == code) return true;
    return false;
}


// Regulating at 3 bar in pressure mode with every section open.
void regulate_at_3_bar(Client& c) {
    c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}});
    c.request({{"class", "set_pressure"}, {"bar", 3.0}});
    c.request({{"class", "set_mode"}, {"mode", "pressure"}});
}

// The loop kept its period over `window` and the pressure stayed at 3 bar. The tests run the
// daemon without SCHED_FIFO on a shared machine, where a few missed periods happen with or
// without a fault; a fault that held up the loop would show as many hundreds.
void expect_control_unharmed(Client& c, std::chrono::milliseconds window) {
    const json a = c.request({{"class", "status"}});
    std::this_thread::sleep_for(window);
    const json b = c.request({{"class", "status"}});
    const double cycles = b["rt"]["cycles"].get<double>() - a["rt"]["cycles"].get<double>();
    const double missed = b["rt"]["overruns"].get<double>() - a["rt"]["overruns"].get<double>();
    const double expected = static_cast<double>(window.count());
    std::printf("control during the fault: %.0f periods in %.0f ms, %.0f missed\n", cycles,
                expected, missed);
    EXPECT_GT(cycles, 0.9 * expected) << "the loop did not keep its 1 ms period";
    EXPECT_LT(missed, 0.15 * expected) << "missed periods";
    EXPECT_TRUE(b["regulating"].get<bool>());
    EXPECT_NEAR(b["pressure_bar"].get<double>(), 3.0, 0.15) << b.dump();
}

std::string me() {
    const passwd* pw = ::getpwuid(::geteuid());
    return pw != nullptr ? pw->pw_name : std::to_string(::geteuid());
}
}  // namespace

TEST(HistoryE2E, KillMinus9LosesAtMostASecondAndTheSettingsComeBack) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    std::int64_t killed_ms = 0;
    {
        DaemonProcess d("", {}, {}, db);
        Client c(d.socket());
        regulate_at_3_bar(c);
        c.request({{"class", "set_rate"}, {"lha", 180}});
        c.request({{"class", "set_gains"}, {"E", 1.2}, {"a", 8}, {"hhat", 0.05}});
        c.request({{"class", "job"}, {"action", "start"}, {"name", "Top field"}});
        std::this_thread::sleep_for(2500ms);
        killed_ms = now_ms();
        EXPECT_EQ(d.stop(SIGKILL), 128 + SIGKILL);
    }
    {
        h::Db check(db, SQLITE_OPEN_READONLY);
        EXPECT_EQ(check.scalar_text("PRAGMA integrity_check"), "ok");
        const std::int64_t last = check.scalar_int("SELECT max(t_ms) FROM samples");
        EXPECT_LE(killed_ms - last, 1000)
            << "the newest sample is " << (killed_ms - last) << " ms older than the kill";
        EXPECT_GT(check.scalar_int("SELECT count(*) FROM samples"), 150);
        EXPECT_EQ(check.scalar_text("SELECT actor FROM events WHERE kind = 'setpoint'"), me());
    }
    DaemonProcess d2("", {}, {}, db);
    Client c(d2.socket());
    const json st = c.request({{"class", "status"}});
    EXPECT_EQ(st["mode"], "off");  // always, whatever it was
    EXPECT_EQ(st["pressure_setpoint_bar"], 3.0);
    EXPECT_EQ(st["target_rate_lha"], 180.0);
    EXPECT_EQ(st["gains"]["E"], 1.2);
    EXPECT_EQ(st["gains"]["a"], 8.0);
    EXPECT_EQ(st["gains"]["hhat"], 0.05);
    ASSERT_TRUE(st.contains("job")) << st.dump();
    EXPECT_EQ(st["job"]["name"], "Top field");
    EXPECT_TRUE(st["history"]["ok"].get<bool>());
    EXPECT_NE(d2.log().find("restored from the history: set-point 3 bar"), std::string::npos)
        << d2.log();
    fs::remove_all(dir);
}

TEST(HistoryE2E, AFullDiskNeverCostsACycle) {
    // Every sample stored (1 kHz), a file size limit of 160 KiB, and 2 s of backlog: the file
    // fills within seconds, then rows are dropped and counted while control goes on.
    const std::string cfg = config_with(
        {{"sample_hz = 100", "sample_hz = 1000"}, {"max_backlog_s = 600", "max_backlog_s = 2"}});
    DaemonProcess d(cfg, {}, {}, "", {"prlimit", "--fsize=163840", "--"});
    Client c(d.socket());
    regulate_at_3_bar(c);
    json st;
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return has_alarm(st, "history_failing");
        },
        20s))
        << st.dump();
    expect_control_unharmed(c, 2000ms);
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return st["history"]["rows_dropped"].get<double>() > 0;
        },
        10s))
        << st.dump();
    EXPECT_FALSE(st["history"]["ok"].get<bool>());
    std::string message;
    for (const auto& a : st["alarms"])
        if (a["code"] == "history_failing") message = a["message"];
    EXPECT_NE(message.find("rows lost so far"), std::string::npos) << message;
    EXPECT_LE(fs::file_size(d.db()), 163840u);
    EXPECT_EQ(d.stop(SIGTERM), 0) << d.log();  // and it still stops cleanly
}

TEST(HistoryE2E, TheFileHeldInBeginExclusiveDelaysRowsButLosesNone) {
    DaemonProcess d;
    Client c(d.socket());
    regulate_at_3_bar(c);
    std::this_thread::sleep_for(1000ms);
    // A technician's sqlite3 shell takes the file and keeps it for 3 s.
    FILE* shell = ::popen(("sqlite3 " + d.db() + " >/dev/null 2>&1").c_str(), "w");
    ASSERT_NE(shell, nullptr);
    std::fputs("BEGIN EXCLUSIVE;\nSELECT count(*) FROM samples;\n", shell);
    std::fflush(shell);
    const std::int64_t locked_from = now_ms();
    json st;
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return has_alarm(st, "history_failing");
        },
        5s))
        << st.dump();
    expect_control_unharmed(c, 2000ms);
    std::fputs("COMMIT;\n.quit\n", shell);
    ::pclose(shell);
    const std::int64_t locked_to = now_ms();
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return !has_alarm(st, "history_failing");
        },
        5s))
        << st.dump();
    EXPECT_EQ(st["history"]["rows_dropped"], 0);
    std::this_thread::sleep_for(1000ms);
    // Every 10 ms of the locked time is there: the writer caught up.
    h::Db check(d.db(), SQLITE_OPEN_READONLY);
    h::Stmt gaps(check,
                 "SELECT max(d) FROM (SELECT t_ms - lag(t_ms) OVER (ORDER BY t_ms) AS d FROM "
                 "samples WHERE t_ms BETWEEN ?1 AND ?2)");
    gaps.bind(1, locked_from).bind(2, locked_to);
    ASSERT_TRUE(gaps.step());
    EXPECT_LE(gaps.int64(0), 60) << "a gap of " << gaps.int64(0) << " ms in the samples";
    EXPECT_GT(check.scalar_int("SELECT count(*) FROM alarms WHERE code = 'history_failing' AND "
                               "cleared_ms IS NOT NULL"),
              0);
}

TEST(HistoryE2E, ACorruptFileAtStartUpIsSetAsideWithAnAlarm) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    {
        std::ofstream f(db, std::ios::binary);
        for (int i = 0; i < 2000; ++i)
            f << "garbage after a power cut ";
    }
    DaemonProcess d("", {}, {}, db);
    Client c(d.socket());
    const json st = c.request({{"class", "status"}});
    EXPECT_TRUE(has_alarm(st, "history_reset")) << st.dump();
    EXPECT_TRUE(st["history"]["ok"].get<bool>());
    bool aside = false;
    for (const auto& e : fs::directory_iterator(dir))
        aside = aside || e.path().filename().string().rfind("history.db.corrupt-", 0) == 0;
    EXPECT_TRUE(aside);
    regulate_at_3_bar(c);
    expect_control_unharmed(c, 1500ms);
    d.stop();
    fs::remove_all(dir);
}

TEST(HistoryE2E, ExportThroughTheDaemonEqualsTheFileAndTheDashboardGetsItsSeries) {
    DaemonProcess d;
    Client c(d.socket());
    regulate_at_3_bar(c);
    std::this_thread::sleep_for(2500ms);
    const std::string to = h::iso_ms(now_ms() - 1000);  // committed by now
    const std::string ctl = SPRAYD_BIN_DIR "/sprayctl";
    std::string via_daemon, via_file, err;
    for (const char* table : {"samples", "events"}) {
        ASSERT_EQ(sprayd::test::run_command(
                      {ctl, "--socket", d.socket(), "export", "--table", table, "--to", to},
                      &via_daemon, &err, d.dir()),
                  0)
            << err;
        ASSERT_EQ(
            sprayd::test::run_command({ctl, "export", "--db", d.db(), "--table", table, "--to", to},
                                      &via_file, &err, d.dir()),
            0)
            << err;
        EXPECT_EQ(via_daemon, via_file) << table;
        EXPECT_GT(std::count(via_file.begin(), via_file.end(), '\n'), 3) << table;
    }
    // 1 s means as JSON, through the daemon.
    ASSERT_EQ(sprayd::test::run_command({ctl, "--socket", d.socket(), "export", "--table",
                                         "samples", "--every", "1s", "--format", "json"},
                                        &via_daemon, &err, d.dir()),
              0)
        << err;
    const json buckets = json::parse(via_daemon);
    ASSERT_GE(buckets.size(), 2u);
    EXPECT_NEAR(buckets[1]["samples"].get<double>(), 100, 2);  // 100 Hz
    // The dashboard's request.
    const json r = c.request({{"class", "history"}, {"span_s", 10}, {"points", 50}});
    ASSERT_EQ(r["class"], "history") << r.dump();
    EXPECT_EQ(r["every_s"], 0.2);
    EXPECT_EQ(r["t"].size(), r["pressure_bar"].size());
    EXPECT_GE(r["t"].size(), 5u);
    bool saw = false;
    for (const auto& e : r["events"])
        saw = saw || (e["kind"] == "setpoint" && e["new"] == "3" && e["actor"] == me());
    EXPECT_TRUE(saw) << r["events"].dump();
    // Bad requests say what is allowed.
    const json bad = c.request({{"class", "export"}, {"table", "gains"}});
    EXPECT_EQ(bad["code"], "bad_value");
    EXPECT_NE(bad["message"].get<std::string>().find("samples, events, alarms, jobs"),
              std::string::npos);
}

TEST(HistoryE2E, HistoryOffMeansNoFileAndAClearRefusal) {
    DaemonProcess d(
        config_with({{"[history]                              # the SQLite history "
                      "(docs/HISTORY.md); it never holds up control\nenabled = true",
                      "[history]\nenabled = false"}}));
    Client c(d.socket());
    const json st = c.request({{"class", "status"}});
    EXPECT_FALSE(st.contains("history"));
    EXPECT_FALSE(has_alarm(st, "history_failing"));
    const json r = c.request({{"class", "export"}, {"table", "samples"}});
    EXPECT_EQ(r["code"], "no_history");
    EXPECT_NE(r["message"].get<std::string>().find("enabled = false"), std::string::npos);
    EXPECT_FALSE(fs::exists(d.db()));
}

// Two daemons on one database: the second runs (control does not depend on the history) but
// is refused the file, says who holds it, and raises history_failing; the first goes on
// writing alone.
TEST(HistoryE2E, ASecondDaemonOnTheSameDatabaseIsRefusedIt) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    DaemonProcess first("", {}, {}, db);
    DaemonProcess second("", {}, {}, db);
    Client c2(second.socket());
    json st2;
    ASSERT_TRUE(wait_for(
        [&] {
            st2 = c2.request({{"class", "status"}});
            return has_alarm(st2, "history_failing");
        },
        5000ms))
        << st2.dump();
    EXPECT_FALSE(st2["history"]["ok"].get<bool>());
    const std::string problem = st2["history"].value("problem", "");
    EXPECT_NE(problem.find(db + " is in use by another sprayd (pid " + std::to_string(first.pid())),
              std::string::npos)
        << problem;
    EXPECT_NE(second.log().find("in use by another sprayd"), std::string::npos) << second.log();
    Client c1(first.socket());
    json st1;
    ASSERT_TRUE(wait_for(
        [&] {
            st1 = c1.request({{"class", "status"}});
            return st1["history"]["rows_written"].get<std::uint64_t>() > 50;
        },
        5000ms))
        << st1.dump();
    EXPECT_TRUE(st1["history"]["ok"].get<bool>()) << st1.dump();
    EXPECT_FALSE(has_alarm(st1, "history_failing"));
    EXPECT_EQ(st2["history"]["rows_written"], 0);
    second.stop();
    first.stop();
    fs::remove_all(dir);
}

TEST(HistoryE2E, AnIntervalOverTheRawSamplesIsExportedInBoundedSteps) {
    // 300 000 raw samples an hour old and an interval that is not a whole number of seconds:
    // one interval over the raw table, read in steps of at most 20 000 rows (most of them
    // ending no interval), and the export still ends with the one row.
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    { DaemonProcess first("", {}, {}, db); }  // makes the file and its tables
    const std::int64_t t0 = now_ms() - 3600 * 1000;
    {
        h::Db w(db, SQLITE_OPEN_READWRITE);
        w.exec("WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i < 299999) "
               "INSERT OR IGNORE INTO samples (t_ms, pressure_bar, setpoint_bar, speed_kmh, "
               "valve_deg, voltage_v, mode, sections, target_rate_lha, actual_rate_lha) SELECT " +
               std::to_string(t0) + " + 10 * i, 3.0, 3.0, 8.0, 71.4, 0.5, 3, 63, 200, 199.5 FROM k");
    }
    DaemonProcess d("", {}, {}, db);
    const std::string ctl = SPRAYD_BIN_DIR "/sprayctl";
    std::string out, err;
    const auto started = std::chrono::steady_clock::now();
    ASSERT_EQ(sprayd::test::run_command({ctl, "--socket", d.socket(), "export", "--table",
                                         "samples", "--from", h::iso_ms(t0), "--to",
                                         h::iso_ms(t0 + 3000000), "--every", "86399999ms",
                                         "--format", "jsonl"},
                                        &out, &err),
              0)
        << err;
    const double took_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::vector<json> rows;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);)
        if (!line.empty()) rows.push_back(json::parse(line));
    ASSERT_GE(rows.size(), 1u) << out;
    std::int64_t n = 0;
    for (const auto& r : rows)
        n += r.at("samples").get<std::int64_t>();
    EXPECT_EQ(n, 300000) << out;
    EXPECT_LE(rows.size(), 2u);  // an interval's edge may fall inside the range
    EXPECT_LT(took_s, 30.0);
}

namespace {
// Frames in the WAL and frames a checkpoint could copy back into the database now: a reader
// holding an old snapshot keeps the difference from being copied (and the WAL from restarting).
struct WalState {
    std::int64_t log = 0, checkpointed = 0;
};
WalState checkpoint_passive(const std::string& db) {
    h::Db c(db, SQLITE_OPEN_READWRITE);
    WalState best{0, 0};
    bool have = false;
    for (int attempt = 0; attempt < 5; ++attempt) {  // the daemon's own checkpoint may be busy
        h::Stmt st(c, "PRAGMA wal_checkpoint(PASSIVE)");
        if (st.step() && st.int64(0) == 0) {
            const WalState w{st.int64(1), st.int64(2)};
            if (!have || w.log - w.checkpointed < best.log - best.checkpointed) best = w;
            have = true;
        }
        std::this_thread::sleep_for(100ms);
    }
    return best;
}
}  // namespace

TEST(HistoryE2E, AnExportReadSlowlyHoldsNoReadTransactionAndTheWalStaysBounded) {
    // 100 000 samples an hour old, exported raw by a client that takes the header and then
    // reads nothing for 6 s while sprayd stores 1000 samples a second: between chunks the
    // export must hold no read transaction, so checkpoints go on and the WAL does not grow.
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    const std::string cfg = config_with({{"sample_hz = 100", "sample_hz = 1000"},
                                         {"slow_client_timeout_s = 5.0",
                                          "slow_client_timeout_s = 60.0"}});
    { DaemonProcess first(cfg, {}, {}, db); }
    const std::int64_t t0 = now_ms() - 3600 * 1000;
    {
        h::Db w(db, SQLITE_OPEN_READWRITE);
        w.exec("WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i < 99999) "
               "INSERT OR IGNORE INTO samples (t_ms, pressure_bar, setpoint_bar, speed_kmh, "
               "valve_deg, voltage_v, mode, sections, target_rate_lha, actual_rate_lha) SELECT " +
               std::to_string(t0) + " + 10 * i, 3.0, 3.0, 8.0, 71.4, 0.5, 3, 63, 200, 199.5 FROM k");
    }
    DaemonProcess d(cfg, {}, {}, db);
    sprayd::test::Raw slow(d.socket());
    ASSERT_TRUE(slow.ok);
    slow.line();  // the banner
    slow.send(json({{"class", "export"},
                    {"id", 1},
                    {"table", "samples"},
                    {"from", h::iso_ms(t0)},
                    {"to", h::iso_ms(t0 + 1000000)}})
                  .dump() +
              "\n");
    const json head = json::parse(slow.line(), nullptr, false);
    ASSERT_EQ(head.value("class", ""), "export") << head.dump();
    ASSERT_EQ(head["source_rows"], 100000);
    // Now the client is slow: sprayd holds a chunk it cannot send, and stores samples.
    std::this_thread::sleep_for(1s);
    const WalState before = checkpoint_passive(db);
    std::this_thread::sleep_for(5s);
    const WalState after = checkpoint_passive(db);
    const auto wal_bytes = fs::file_size(db + "-wal");
    std::printf("WAL while the export waits: %lld frames (%lld not checkpointable) after 1 s, "
                "%lld frames (%lld not checkpointable) after 6 s; %lld bytes\n",
                static_cast<long long>(before.log),
                static_cast<long long>(before.log - before.checkpointed),
                static_cast<long long>(after.log),
                static_cast<long long>(after.log - after.checkpointed),
                static_cast<long long>(wal_bytes));
    // A held snapshot would leave 5 s of samples (hundreds of frames) uncopyable; without one
    // only the commit racing the checkpoint can be.
    EXPECT_LT(after.log - after.checkpointed, 20);
    // The export then completes, every row once, in order.
    std::int64_t rows = 0, last_t = -1;
    bool ordered = true;
    for (;;) {
        const std::string l = slow.line(10000);
        ASSERT_FALSE(l.empty()) << "the export stopped after " << rows << " rows";
        const json m = json::parse(l, nullptr, false);
        if (m.value("class", "") == "export_end") {
            EXPECT_EQ(m["rows"], 100000) << m.dump();
            break;
        }
        ASSERT_EQ(m.value("class", ""), "rows") << l.substr(0, 200);
        for (const auto& r : m["rows"]) {
            const std::int64_t t = *h::parse_time_ms(r[0].get<std::string>());
            ordered = ordered && t > last_t;
            last_t = t;
            ++rows;
        }
    }
    EXPECT_EQ(rows, 100000);
    EXPECT_TRUE(ordered);
}

TEST(HistoryE2E, StatusShowsTheBackgroundIntegrityCheck) {
    DaemonProcess d;
    Client c(d.socket());
    std::string check;
    EXPECT_TRUE(wait_for(
        [&] {
            const json st = c.request({{"class", "status"}});
            check = st["history"].value("integrity_check", "");
            return check == "ok";
        },
        20s))
        << "integrity_check: \"" << check << "\"";
}
