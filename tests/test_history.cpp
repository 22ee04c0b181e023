// The history database on real SQLite files: the schema and its version, a corrupt file set
// aside, the writer's batches, aggregates and retention, a lock held by another connection,
// the bounded backlog, what is restored, and the export formats.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "history/export.hpp"
#include "history/schema.hpp"
#include "history/writer.hpp"

using namespace sprayd::history;
using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
struct TempDir {
    TempDir() {
        std::string t = (fs::temp_directory_path() / "sprayd-hist-XXXXXX").string();
        EXPECT_NE(::mkdtemp(t.data()), nullptr);
        path = t;
    }
    ~TempDir() { fs::remove_all(path); }
    std::string file(const std::string& n) const { return path + "/" + n; }
    std::string path;
};

constexpr std::int64_t kT0 = 1797148800000;  // 2026-12-13T08:00:00.000Z

SampleRow sample(std::int64_t t_ms, double bar) {
    SampleRow r;
    r.t_ms = t_ms;
    r.pressure_bar = bar;
    r.setpoint_bar = 3.0;
    r.speed_kmh = 8.0;
    r.valve_deg = 71.4;
    r.voltage_v = 0.5;
    r.mode = 3;
    r.sections = 0x3F;
    r.target_rate_lha = 200;
    r.actual_rate_lha = 199.5;
    return r;
}

std::int64_t count(Db& db, const std::string& table) {
    return db.scalar_int("SELECT count(*) FROM " + table);
}

std::string export_text(Db& db, const Query& q, const std::string& format) {
    std::ostringstream out;
    Cursor c(db, q);
    auto w = make_writer(format, out);
    w->begin(c.columns());
    json row;
    while (c.next(row))
        w->row(row);
    w->end();
    return out.str();
}
}  // namespace

TEST(HistorySchema, NewFileHasTheVersionAndEveryTable) {
    TempDir d;
    Opened o = open_for_writing(d.file("h.db"), 50);
    EXPECT_FALSE(o.set_aside_as);
    EXPECT_EQ(o.db.scalar_int("PRAGMA user_version"), kSchemaVersion);
    EXPECT_EQ(o.db.scalar_text("PRAGMA journal_mode"), "wal");
    EXPECT_EQ(o.db.scalar_int("PRAGMA synchronous"), 1);  // NORMAL
    for (const char* t :
         {"samples", "samples_1s", "samples_1m", "events", "alarms", "jobs", "state"})
        EXPECT_EQ(o.db.scalar_int(std::string("SELECT count(*) FROM sqlite_master WHERE name='") +
                                  t + "'"),
                  1)
            << t;
    // Opening again migrates nothing and loses nothing.
    o.db.exec("INSERT INTO events (t_ms, kind, actor) VALUES (1, 'startup', 'startup')");
    o.db.close();
    Opened again = open_for_writing(d.file("h.db"), 50);
    EXPECT_EQ(count(again.db, "events"), 1);
}

TEST(HistorySchema, AFileFromANewerSpraydIsRefused) {
    TempDir d;
    {
        Db db(d.file("h.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
        db.exec("PRAGMA user_version = 99");
    }
    EXPECT_THROW(open_for_writing(d.file("h.db"), 50), std::runtime_error);
    Writer w(WriterConfig{d.file("h.db")});
    w.open();
    EXPECT_FALSE(w.status().open);
    EXPECT_NE(w.status().problem.find("newer"), std::string::npos) << w.status().problem;
    EXPECT_TRUE(fs::exists(d.file("h.db")));  // not a corrupt file: left alone
}

TEST(HistorySchema, ACorruptFileIsSetAsideAndANewOneStarted) {
    TempDir d;
    {
        std::ofstream f(d.file("history.db"), std::ios::binary);
        for (int i = 0; i < 1000; ++i)
            f << "this is not a database, it is a field note. ";
    }
    const auto size = fs::file_size(d.file("history.db"));
    Opened o = open_for_writing(d.file("history.db"), 50);
    ASSERT_TRUE(o.set_aside_as);
    EXPECT_NE(o.set_aside_as->find("history.db.corrupt-"), std::string::npos);
    EXPECT_EQ(fs::file_size(*o.set_aside_as), size);  // kept as it was, for whoever looks
    EXPECT_EQ(o.db.scalar_int("PRAGMA user_version"), kSchemaVersion);
}

// Damage deep in the file is found by the check in the background, not at open: a large
// history must not hold up start-up (PRAGMA quick_check reads every page). It is reported as
// a failure at once, and the next start-up sets the file aside.
TEST(HistorySchema, DamagedPagesAreFoundByTheBackgroundCheckAndSetAsideNextTime) {
    TempDir d;
    {
        Opened o = open_for_writing(d.file("h.db"), 50);
        o.db.exec("PRAGMA journal_mode=DELETE");
        o.db.exec("BEGIN");
        for (int i = 0; i < 2000; ++i)
            o.db.exec("INSERT INTO events (t_ms, kind, actor, note) VALUES (" + std::to_string(i) +
                      ", 'x', 'y', printf('%.200c', 'z'))");
        o.db.exec("COMMIT");
    }
    {
        // Scribble over pages in the middle, past the header.
        std::fstream f(d.file("h.db"), std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(8192 + 100);
        const std::string junk(20000, '\x5a');
        f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
    }
    {
        Writer w(WriterConfig{d.file("h.db")});
        w.open();
        EXPECT_TRUE(w.status().open) << w.status().problem;
        EXPECT_FALSE(w.status().set_aside_as);  // not checked yet: opening is quick
        w.start();
        const auto t0 = std::chrono::steady_clock::now();
        while (w.status().check != "damaged" && std::chrono::steady_clock::now() - t0 < 5s)
            std::this_thread::sleep_for(10ms);
        const WriterStatus st = w.status();
        EXPECT_EQ(st.check, "damaged");
        EXPECT_FALSE(st.ok);
        EXPECT_NE(st.problem.find("quick_check found damage in " + d.file("h.db")),
                  std::string::npos)
            << st.problem;
        EXPECT_TRUE(fs::exists(damage_marker(d.file("h.db"))));
        w.stop();
    }
    Writer w(WriterConfig{d.file("h.db")});
    w.open();
    ASSERT_TRUE(w.status().set_aside_as);
    EXPECT_TRUE(fs::exists(*w.status().set_aside_as + ".damaged"));
    EXPECT_FALSE(fs::exists(damage_marker(d.file("h.db"))));
    w.start();
    const auto t0 = std::chrono::steady_clock::now();
    while (w.status().check == "running" && std::chrono::steady_clock::now() - t0 < 5s)
        std::this_thread::sleep_for(10ms);
    EXPECT_EQ(w.status().check, "ok");
    EXPECT_TRUE(w.status().ok) << w.status().problem;
    w.stop();
}

TEST(HistoryWriter, TheIntegrityCheckStopsWithTheWriter) {
    TempDir d;
    Writer w(WriterConfig{d.file("h.db")});
    w.open();
    w.start();
    w.stop();
    const std::string check = w.status().check;
    EXPECT_TRUE(check == "ok" || check == "stopped") << check;
}

TEST(HistoryTime, IsoAndBack) {
    EXPECT_EQ(iso_ms(kT0), "2026-12-13T08:00:00.000Z");
    EXPECT_EQ(iso_ms(kT0 + 1234), "2026-12-13T08:00:01.234Z");
    EXPECT_EQ(parse_time_ms("2026-12-13T08:00:01.234Z"), kT0 + 1234);
    EXPECT_EQ(parse_time_ms("2026-12-13T08:00"), kT0);
    EXPECT_EQ(parse_time_ms("2026-12-13 08:00:00+00:00"), kT0);
    EXPECT_EQ(parse_time_ms("2026-12-13"), kT0 - 28800000);
    EXPECT_EQ(parse_time_ms("1797148800"), kT0);
    EXPECT_EQ(parse_time_ms("1797148800.5"), kT0 + 500);
    EXPECT_FALSE(parse_time_ms("yesterday"));
    EXPECT_FALSE(parse_time_ms("2026-13-01"));
    EXPECT_FALSE(parse_time_ms("2026-12-13T25:00"));
    EXPECT_EQ(parse_time_ms("2026-12-13T10:00+02:00"), kT0);  // the offset taken off
    EXPECT_EQ(parse_time_ms("2026-12-13T03:00:00-0500"), kT0);
    EXPECT_FALSE(parse_time_ms("2026-12-13T08:00+2"));
    EXPECT_FALSE(parse_time_ms("2026-12-13T08:00+24:00"));
    // Numbers no clock reaches, and nan, are refused (they used to come back as -2^63).
    EXPECT_FALSE(parse_time_ms("1e308"));
    EXPECT_FALSE(parse_time_ms(std::to_string(1e308)));
    EXPECT_FALSE(parse_time_ms("nan"));
    EXPECT_FALSE(parse_time_ms("inf"));
    EXPECT_FALSE(parse_time_ms("2026-12-13T08:12:nan"));
    EXPECT_FALSE(parse_time_ms("2026-12-13T08:12:nanZ"));
    EXPECT_FALSE(parse_time_ms("-999-01-01"));
    EXPECT_EQ(parse_time_ms("253402300799"), 253402300799000);  // 9999-12-31T23:59:59Z
}

TEST(HistoryWriter, BatchesSamplesEventsAlarmsAndAggregates) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.05;
    Writer w(c);
    w.open();
    ASSERT_TRUE(w.status().open) << w.status().problem;
    w.start();
    std::vector<SampleRow> rows;
    for (int i = 0; i < 1500; ++i)  // 15 s at 100 Hz; second 3 has one spike
        rows.push_back(sample(kT0 + 10 * i, i == 350 ? 4.5 : 3.0 + 0.001 * (i % 10)));
    w.add_samples(rows);
    w.add_event({kT0 + 100, "setpoint", "alice", "2", "3", "bar"});
    w.alarm_raised("too_fast", kT0 + 200, "Too fast for this rate");
    w.alarm_cleared("too_fast", kT0 + 2700);
    w.set_state("setpoint_bar", "3", kT0 + 100);
    ASSERT_TRUE(w.flush(5.0));
    w.stop();
    const auto st = w.status();
    EXPECT_EQ(st.rows_written, 1500u);
    EXPECT_EQ(st.rows_dropped, 0u);
    EXPECT_GE(st.commits, 1u);

    Db db = open_read_only(d.file("h.db"));
    EXPECT_EQ(count(db, "samples"), 1500);
    EXPECT_EQ(count(db, "samples_1s"), 15);  // the last partial second written at stop
    EXPECT_EQ(count(db, "samples_1m"), 1);
    Stmt s3(db,
            "SELECT n, pressure_min, pressure_max, round(pressure_mean, 4) FROM samples_1s "
            "WHERE t_ms = ?1");
    s3.bind(1, kT0 + 3000);
    ASSERT_TRUE(s3.step());
    EXPECT_EQ(s3.int64(0), 100);
    EXPECT_DOUBLE_EQ(s3.real(1), 3.0);
    EXPECT_DOUBLE_EQ(s3.real(2), 4.5);
    EXPECT_NEAR(s3.real(3), 3.0045 + (4.5 - 3.0) / 100.0, 1e-4);
    Stmt a(db, "SELECT code, raised_ms, cleared_ms, cleared_by FROM alarms");
    ASSERT_TRUE(a.step());
    EXPECT_EQ(a.text(0), "too_fast");
    EXPECT_EQ(a.int64(2) - a.int64(1), 2500);
    EXPECT_EQ(a.text(3), "condition");
    EXPECT_EQ(db.scalar_text("SELECT actor || ':' || old || '->' || new FROM events"),
              "alice:2->3");
    EXPECT_EQ(db.scalar_text("SELECT value FROM state WHERE key = 'setpoint_bar'"), "3");
}

TEST(HistoryWriter, RestoresStateAndTheOpenJobAndClosesStaleAlarms) {
    TempDir d;
    {
        WriterConfig c{d.file("h.db")};
        c.commit_interval_s = 0.05;
        Writer w(c);
        w.open();
        w.start();
        w.job_start("North field", kT0);
        std::vector<SampleRow> rows;
        for (int i = 0; i < 100; ++i) {
            SampleRow r = sample(kT0 + 10 * i, 3.0);
            r.area_ha_total = 0.001 * i;
            r.volume_l_total = 0.2 * i;
            rows.push_back(r);
        }
        w.add_samples(rows);
        w.alarm_raised("pressure_lost", kT0 + 500, "lost");
        w.set_state("rate_lha", "180", kT0);
        w.set_state("gains_E", "1.2", kT0);
        ASSERT_TRUE(w.flush(5.0));
        w.stop();
    }
    Writer w2(WriterConfig{d.file("h.db")});
    w2.open();
    const Restored& r = w2.restored();
    EXPECT_EQ(r.state.at("rate_lha"), "180");
    EXPECT_EQ(r.state.at("gains_E"), "1.2");
    ASSERT_TRUE(r.open_job);
    EXPECT_EQ(r.open_job->name, "North field");
    EXPECT_NEAR(r.open_job->area_ha, 0.099, 1e-9);
    EXPECT_NEAR(r.open_job->volume_l, 19.8, 1e-9);
    ASSERT_TRUE(r.last_sample_ms);
    EXPECT_EQ(*r.last_sample_ms, kT0 + 990);
    Db db = open_read_only(d.file("h.db"));
    EXPECT_EQ(db.scalar_text("SELECT cleared_by FROM alarms"), "shutdown");
}

TEST(HistoryWriter, ALockHeldElsewhereDelaysRowsWithoutLosingThem) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.05;
    Writer w(c);
    w.open();
    w.start();
    Db other(d.file("h.db"), SQLITE_OPEN_READWRITE);
    other.exec("BEGIN EXCLUSIVE");
    std::vector<SampleRow> rows;
    for (int i = 0; i < 300; ++i)
        rows.push_back(sample(kT0 + 10 * i, 3.0));
    w.add_samples(rows);
    const auto t0 = std::chrono::steady_clock::now();
    while (w.status().ok && std::chrono::steady_clock::now() - t0 < 3s)
        std::this_thread::sleep_for(10ms);
    EXPECT_FALSE(w.status().ok);
    EXPECT_NE(w.status().problem.find("locked"), std::string::npos) << w.status().problem;
    EXPECT_EQ(w.status().backlog, 300u);
    other.exec("COMMIT");  // the technician's shell lets go
    ASSERT_TRUE(w.flush(5.0));
    EXPECT_TRUE(w.status().ok);
    EXPECT_EQ(w.status().rows_dropped, 0u);
    EXPECT_EQ(count(other, "samples"), 300);
    w.stop();
}

TEST(HistoryWriter, TheBacklogIsBoundedAndWhatIsDroppedIsCounted) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.05;
    c.max_backlog_rows = 100;
    Writer w(c);
    w.open();
    w.start();
    Db other(d.file("h.db"), SQLITE_OPEN_READWRITE);
    other.exec("BEGIN EXCLUSIVE");
    for (int k = 0; k < 5; ++k) {
        std::vector<SampleRow> rows;
        for (int i = 0; i < 100; ++i)
            rows.push_back(sample(kT0 + 1000 * k + 10 * i, 3.0));
        w.add_samples(rows);
        std::this_thread::sleep_for(80ms);
    }
    other.exec("COMMIT");
    ASSERT_TRUE(w.flush(5.0));
    w.stop();
    EXPECT_EQ(w.status().rows_dropped, 400u);
    EXPECT_EQ(count(other, "samples"), 100);
    // The newest were kept.
    EXPECT_EQ(other.scalar_int("SELECT min(t_ms) FROM samples"), kT0 + 4000);
}

TEST(HistoryWriter, RetentionPrunesOldRowsInSmallSteps) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.01;
    c.samples_days = 10.0 / 86400.0;  // 10 s
    c.prune_batch = 50;
    Writer w(c);
    w.open();
    w.start();
    for (int k = 0; k < 60; ++k) {  // 60 s of samples, a second per batch
        std::vector<SampleRow> rows;
        for (int i = 0; i < 100; ++i)
            rows.push_back(sample(kT0 + 1000 * k + 10 * i, 3.0));
        w.add_samples(rows);
        ASSERT_TRUE(w.flush(5.0));
    }
    w.stop();
    Db db = open_read_only(d.file("h.db"));
    // Each prune step takes at most 50 rows, once every 10 batches: old rows go, a few at a time
    // (5 steps once the first rows are 10 s old), and the 1 s aggregates stay.
    EXPECT_EQ(count(db, "samples"), 6000 - 5 * 50);
    EXPECT_EQ(db.scalar_int("SELECT min(t_ms) FROM samples"), kT0 + 2500);
    EXPECT_EQ(count(db, "samples_1s"), 60);
}

TEST(HistoryWriter, NoDatabaseMeansRowsAreCountedAsDropped) {
    Writer w(WriterConfig{"/nonexistent-dir/h.db"});
    w.open();
    EXPECT_FALSE(w.status().open);
    EXPECT_NE(w.status().problem.find("/nonexistent-dir/h.db"), std::string::npos);
    w.start();
    w.add_samples({sample(kT0, 3.0), sample(kT0 + 10, 3.0)});
    w.flush(2.0);
    w.stop();
    EXPECT_EQ(w.status().rows_dropped, 2u);
}

TEST(HistoryExport, CsvJsonAndJsonLines) {
    TempDir d;
    {
        WriterConfig c{d.file("h.db")};
        Writer w(c);
        w.open();
        w.start();
        w.add_samples({sample(kT0, 3.0), sample(kT0 + 10, 3.01), sample(kT0 + 1500, 2.5)});
        w.add_event({kT0 + 5, "setpoint", "bob", "2", "3", std::nullopt});
        w.add_event({kT0 + 6, "gains", "bob, the \"tuner\"", "E=1.6", "E=9", "forced"});
        w.flush(5.0);
        w.stop();
    }
    Db db = open_read_only(d.file("h.db"));
    Query q;
    q.table = Table::samples;
    EXPECT_EQ(export_text(db, q, "csv"),
              "time,pressure_bar,setpoint_bar,speed_kmh,valve_deg,voltage_v,mode,sections,"
              "target_rate_lha,actual_rate_lha\n"
              "2026-12-13T08:00:00.000Z,3,3,8,71.4,0.5,rate,1 2 3 4 5 6,200,199.5\n"
              "2026-12-13T08:00:00.010Z,3.01,3,8,71.4,0.5,rate,1 2 3 4 5 6,200,199.5\n"
              "2026-12-13T08:00:01.500Z,2.5,3,8,71.4,0.5,rate,1 2 3 4 5 6,200,199.5\n");
    q.from_ms = kT0 + 10;
    q.to_ms = kT0 + 1500;  // exclusive
    const json arr = json::parse(export_text(db, q, "json"));
    ASSERT_EQ(arr.size(), 1u);
    EXPECT_EQ(arr[0]["pressure_bar"], 3.01);
    EXPECT_EQ(arr[0]["time"], "2026-12-13T08:00:00.010Z");
    q = Query{};
    q.every_ms = 1000;
    q.table = Table::samples;
    const std::string buckets = export_text(db, q, "jsonl");
    std::istringstream lines(buckets);
    std::string l1, l2, l3;
    std::getline(lines, l1);
    std::getline(lines, l2);
    EXPECT_FALSE(std::getline(lines, l3));
    const json b1 = json::parse(l1);
    EXPECT_EQ(b1["samples"], 2);
    EXPECT_EQ(b1["pressure_bar"], 3.005);
    EXPECT_EQ(b1["pressure_max_bar"], 3.01);
    EXPECT_EQ(json::parse(l2)["time"], "2026-12-13T08:00:01.000Z");
    // Text with commas and quotes is quoted as CSV wants it.
    q = Query{};
    q.table = Table::events;
    EXPECT_EQ(export_text(db, q, "csv"),
              "time,kind,actor,old,new,note\n"
              "2026-12-13T08:00:00.005Z,setpoint,bob,2,3,\n"
              "2026-12-13T08:00:00.006Z,gains,\"bob, the \"\"tuner\"\"\",E=1.6,E=9,forced\n");
    EXPECT_THROW(make_writer("xml", std::cout), std::invalid_argument);
    Query bad;
    bad.table = Table::events;
    bad.every_ms = 1000;
    EXPECT_THROW(Cursor(db, bad), std::invalid_argument);
}

TEST(HistoryExport, RecentSeriesForTheDashboard) {
    TempDir d;
    {
        WriterConfig c{d.file("h.db")};
        Writer w(c);
        w.open();
        w.start();
        std::vector<SampleRow> rows;
        for (int i = 0; i < 6000; ++i)  // 60 s at 100 Hz, pressure rising 1 bar per 10 s
            rows.push_back(sample(kT0 + 10 * i, 2.0 + 0.001 * i));
        w.add_samples(rows);
        w.flush(5.0);
        w.stop();
    }
    Db db = open_read_only(d.file("h.db"));
    const Series s = recent_series(db, kT0 + 59990, 60000, 30);
    EXPECT_DOUBLE_EQ(s.every_s, 2.0);
    ASSERT_EQ(s.t.size(), 30u);
    EXPECT_EQ(s.t.size(), s.pressure_bar.size());
    EXPECT_NEAR(s.pressure_bar.front(), 2.0995, 1e-3);  // mean of the first 2 s
    EXPECT_NEAR(s.t.back(), -1.99, 0.01);
}

TEST(HistorySqlite, AFailedStepLeavesNoBindingBehind) {
    TempDir d;
    Db db(d.file("t.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db.exec("CREATE TABLE t(k INTEGER PRIMARY KEY, note TEXT)");
    db.exec("INSERT INTO t VALUES (1, NULL)");
    Stmt ins(db, "INSERT INTO t VALUES (?1, ?2)");
    EXPECT_THROW(ins.bind(1, 1).bind(2, std::string_view("from the failed row")).run(), DbError);
    ins.bind(1, 2).run();  // binds no note
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM t WHERE note IS NOT NULL"), 0);
    EXPECT_EQ(ins.bind(1, 3).bind_or_null(2, std::nullopt).run(), 1);
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM t WHERE note IS NOT NULL"), 0);
}

// A batch that fails half-way (here a trigger stands for the disk filling up at one event) is
// tried again: the rows before the failing one must come out as they were handed in, with no
// old/new/note of the row that failed.
TEST(HistoryWriter, ARetriedBatchWritesEachEventsOwnFields) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.02;
    Writer w(c);
    w.open();
    ASSERT_TRUE(w.status().open);
    Db other(d.file("h.db"), SQLITE_OPEN_READWRITE);
    other.exec(
        "CREATE TABLE trouble(x); INSERT INTO trouble VALUES (1);"
        "CREATE TRIGGER fail_job BEFORE INSERT ON events WHEN NEW.kind = 'job' AND "
        "EXISTS (SELECT 1 FROM trouble) BEGIN SELECT RAISE(ABORT, 'disk trouble'); END");
    sqlite3_busy_timeout(other.get(), 2000);  // the writer may be in a batch just then
    w.start();
    w.add_event({kT0, "startup", "startup", std::nullopt, "sprayd", std::nullopt});
    w.add_event({kT0 + 1, "job", "root", "old job", "North field", "started"});
    const auto t0 = std::chrono::steady_clock::now();
    while (w.status().failures == 0 && std::chrono::steady_clock::now() - t0 < 5s)
        std::this_thread::sleep_for(5ms);
    ASSERT_GE(w.status().failures, 1u);
    EXPECT_FALSE(w.flush(0.1));
    other.exec("DELETE FROM trouble");
    ASSERT_TRUE(w.flush(5.0));
    w.stop();
    Stmt st(other, "SELECT kind, old, new, note FROM events ORDER BY t_ms");
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.text(0), "startup");
    EXPECT_EQ(st.type(1), SQLITE_NULL) << st.text(1);
    EXPECT_EQ(st.text(2), "sprayd");
    EXPECT_EQ(st.type(3), SQLITE_NULL) << st.text(3);
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.text(0), "job");
    EXPECT_EQ(st.text(1), "old job");
    EXPECT_EQ(st.text(3), "started");
    EXPECT_FALSE(st.step());
}

TEST(HistoryWriter, SamplesTheTableIgnoresCountAsDroppedNotWritten) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    c.commit_interval_s = 0.02;
    Writer w(c);
    w.open();
    w.start();
    w.add_samples({sample(kT0, 3.0), sample(kT0 + 10, 3.0)});
    ASSERT_TRUE(w.flush(5.0));
    // The same times again (a second writer, a clock set back), and one new.
    w.add_samples({sample(kT0, 2.0), sample(kT0 + 10, 2.0), sample(kT0 + 20, 3.0)});
    ASSERT_TRUE(w.flush(5.0));
    w.stop();
    EXPECT_EQ(w.status().rows_written, 3u);
    EXPECT_EQ(w.status().rows_dropped, 2u);
    Db db(d.file("h.db"), SQLITE_OPEN_READONLY);
    EXPECT_EQ(count(db, "samples"), 3);
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM samples WHERE pressure_bar = 2.0"), 0);
}

// Two writers on one file would both report ok while the table silently kept only one of two
// samples with the same time: the second is refused, and told who has the file.
TEST(HistoryWriter, ASecondWriterOnTheSameFileIsRefusedAndToldWho) {
    TempDir d;
    WriterConfig c{d.file("h.db")};
    auto first = std::make_unique<Writer>(c);
    first->open();
    ASSERT_TRUE(first->status().open);
    {
        Writer second(c);
        second.open();
        const WriterStatus st = second.status();
        EXPECT_FALSE(st.open);
        EXPECT_FALSE(st.ok);
        EXPECT_NE(st.problem.find(d.file("h.db") + " is in use by another sprayd"),
                  std::string::npos)
            << st.problem;
        EXPECT_NE(st.problem.find("pid " + std::to_string(::getpid())), std::string::npos)
            << st.problem;
        second.start();
        second.add_samples({sample(kT0, 3.0)});
        EXPECT_TRUE(second.flush(2.0));
        EXPECT_EQ(second.status().rows_dropped, 1u);
    }
    first.reset();  // the lock goes with the writer
    Writer third(c);
    third.open();
    EXPECT_TRUE(third.status().open) << third.status().problem;
}

TEST(HistoryWriter, APathThatCannotHoldADatabaseIsRefusedClearly) {
    TempDir d;
    const bool had_journal = fs::exists("/dev/null-journal") || fs::exists("/dev/null-wal");
    {
        Writer w(WriterConfig{"/dev/null"});
        w.open();
        EXPECT_FALSE(w.status().open);
        EXPECT_NE(w.status().problem.find("/dev/null is a character device"), std::string::npos)
            << w.status().problem;
    }
    if (!had_journal) {
        EXPECT_FALSE(fs::exists("/dev/null-journal"));
        EXPECT_FALSE(fs::exists("/dev/null-wal"));
    }
    {
        Writer w(WriterConfig{d.path});
        w.open();
        EXPECT_NE(w.status().problem.find(d.path + " is a directory"), std::string::npos)
            << w.status().problem;
    }
    {
        Writer w(WriterConfig{d.file("no/such/dir/h.db")});
        w.open();
        EXPECT_NE(
            w.status().problem.find("the directory " + d.file("no/such/dir") + " does not exist"),
            std::string::npos)
            << w.status().problem;
    }
    EXPECT_FALSE(database_path_problem(d.file("new.db")));  // missing, in a directory: fine
    EXPECT_FALSE(fs::exists(d.file("new.db")));
}

// Job names, notes and actors are typed by users: an export opened in a spreadsheet must show
// them as text, never run them as formulas, and a NUL or newline in one must not reach the
// file raw. Numbers, negative ones too, stay numbers.
TEST(HistoryExport, CsvTextCannotBecomeAFormulaOrCarryControlBytes) {
    TempDir d;
    {
        Writer w(WriterConfig{d.file("h.db")});
        w.open();
        w.start();
        w.add_event({kT0, "job", "=cmd|' /C calc'!A0", std::nullopt, "+1+1", "@SUM(A1:A9)"});
        w.add_event({kT0 + 1, "job", "root", "-2", std::string("a\0b", 3), "\tx"});
        w.add_event({kT0 + 2, "job", "root", "\rcr", "line\nbreak", "fine, \"quoted\""});
        SampleRow r = sample(kT0, 3.0);
        r.voltage_v = -1.5;
        w.add_samples({r});
        ASSERT_TRUE(w.flush(5.0));
        w.stop();
    }
    Db db = open_read_only(d.file("h.db"));
    Query q;
    q.table = Table::events;
    const std::string csv = export_text(db, q, "csv");
    EXPECT_EQ(csv,
              "time,kind,actor,old,new,note\n"
              "2026-12-13T08:00:00.000Z,job,\"'=cmd|' /C calc'!A0\",,\"'+1+1\",\"'@SUM(A1:A9)\"\n"
              "2026-12-13T08:00:00.001Z,job,root,\"'-2\",a\\x00b,\"'\\x09x\"\n"
              "2026-12-13T08:00:00.002Z,job,root,\"'\\x0dcr\",line\\x0abreak,"
              "\"fine, \"\"quoted\"\"\"\n");
    for (const char c : csv)
        EXPECT_TRUE(c == '\n' || static_cast<unsigned char>(c) >= 0x20) << int(c);
    q.table = Table::samples;
    EXPECT_NE(export_text(db, q, "csv").find(",-1.5,rate,"), std::string::npos);
    // JSON keeps the text as it was (JSON escapes control characters itself).
    q.table = Table::events;
    const json arr = json::parse(export_text(db, q, "json"));
    EXPECT_EQ(arr[1]["new"], std::string("a\0b", 3));
}

TEST(HistoryExport, AnIntervalOverTheRawSamplesIsReadInBoundedSteps) {
    // 200 000 raw samples (10 ms apart) and an interval that is not a whole number of seconds,
    // so the raw table is read: one interval, 200 000 rows. Each step reads at most its bound
    // and the result is the unbounded one.
    TempDir d;
    Opened o = open_for_writing(d.file("h.db"), 50);
    o.db.exec(
        "WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i < 199999) "
        "INSERT INTO samples (t_ms, pressure_bar, setpoint_bar, speed_kmh, valve_deg, voltage_v, "
        "mode, sections, target_rate_lha, actual_rate_lha) SELECT 1000000 + 10 * i, 3.0, 3.0, "
        "8.0, 71.4, 0.5, 3, 63, 200, 199.5 FROM k");
    Query q;
    q.every_ms = 86399999;
    json whole;
    {
        Cursor c(o.db, q);
        ASSERT_TRUE(c.next(whole));
        EXPECT_EQ(whole[1], 200000);
    }
    Cursor c(o.db, q);
    std::vector<json> rows;
    int steps = 0;
    for (;;) {
        const std::int64_t before = c.rows_read();
        c.pause_after(1000);
        json row;
        while (c.next(row))
            rows.push_back(row);
        ASSERT_LE(c.rows_read() - before, 1000);
        ++steps;
        if (!c.paused()) break;
        ASSERT_LT(steps, 1000);
    }
    EXPECT_GE(steps, 200);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0], whole);
}
