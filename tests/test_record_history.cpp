// The spray record in the history database: the migration from schema version 1 (nothing
// lost), the job's record fields and products, positions, and the coverage totals replacing
// the speed x width estimate.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <sstream>

#include "history/schema.hpp"
#include "history/writer.hpp"
#include "record/as_applied.hpp"
#include "record/job_data.hpp"

using namespace sprayd::history;
namespace fs = std::filesystem;

namespace {
struct TempDir {
    fs::path path;
    TempDir() {
        char tmpl[] = "/tmp/sprayd-record-XXXXXX";
        path = ::mkdtemp(tmpl);
    }
    ~TempDir() { fs::remove_all(path); }
};

std::string text(Db& db, const std::string& sql) {
    Stmt st(db, sql);
    return st.step() && st.type(0) != SQLITE_NULL ? std::string(st.text(0)) : "NULL";
}
}  // namespace

TEST(RecordSchema, VersionOneFileKeepsEveryRow) {
    TempDir dir;
    const std::string path = (dir.path / "history.db").string();
    {
        Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
        migrate(db, 1);  // a file as the version 1 sprayd wrote it
        db.exec("INSERT INTO samples VALUES (1000, 3.0, 3.0, 8.0, 70.0, 0.0, 2, 63, 200, 199)");
        db.exec("INSERT INTO events (t_ms, kind, actor) VALUES (1000, 'startup', 'startup')");
        db.exec(
            "INSERT INTO jobs (name, started_ms, stopped_ms, area_ha, volume_l) VALUES "
            "('wheat north', 1000, 5000, 1.25, 250.0)");
        db.exec("INSERT INTO state VALUES ('setpoint_bar', '3', 1000)");
        EXPECT_EQ(db.scalar_int("PRAGMA user_version"), 1);
    }
    Opened o = open_for_writing(path, 50);
    EXPECT_FALSE(o.set_aside_as.has_value());
    EXPECT_EQ(o.db.scalar_int("PRAGMA user_version"), kSchemaVersion);
    EXPECT_EQ(o.db.scalar_int("SELECT count(*) FROM samples"), 1);
    EXPECT_EQ(o.db.scalar_int("SELECT count(*) FROM events"), 1);
    EXPECT_EQ(text(o.db, "SELECT name || ' ' || area_ha || ' ' || volume_l FROM jobs"),
              "wheat north 1.25 250.0");
    EXPECT_EQ(text(o.db, "SELECT field FROM jobs"), "NULL");
    EXPECT_EQ(text(o.db, "SELECT value FROM state"), "3");
    EXPECT_EQ(o.db.scalar_int("SELECT count(*) FROM positions"), 0);
    EXPECT_EQ(o.db.scalar_int("SELECT count(*) FROM job_products"), 0);
}

TEST(RecordWriter, JobRecordPositionsAndCoverageTotals) {
    TempDir dir;
    const std::string path = (dir.path / "history.db").string();
    {
        Writer w(WriterConfig{path});
        w.open();
        ASSERT_TRUE(w.status().open) << w.status().problem;
        w.start();
        JobRecord rec;
        rec.name = "barley";
        rec.field = "Achterveld";
        rec.crop = "barley";
        rec.operator_name = "anna";
        rec.water_lha = 200.0;
        rec.products = {{"Roundup", 3.0, "l/ha"}, {"Ammonium sulphate", 2.5, "kg/ha"}};
        w.job_start(rec, 10000);
        // Speed x width totals in the samples: replaced by the coverage once it is given.
        SampleRow s;
        s.t_ms = 10100;
        s.area_ha_total = 5.0;
        s.volume_l_total = 900.0;
        w.add_samples({s});
        PositionRow p;
        p.t_ms = 10200;
        p.fix = 3;
        p.lat_deg = 52.1;
        p.lon_deg = 5.2;
        p.hdop = 0.9;
        p.satellites = 11;
        p.sections = 0x3F;
        p.target_rate_lha = 200.0;
        p.actual_rate_lha = 198.4;
        PositionRow lost;
        lost.t_ms = 10400;  // the fix lost: marked, no coordinates
        w.add_positions({p, lost});
        w.job_coverage({0.5, 0.01, 0.002, 99.5}, 10400);
        s.t_ms = 10500;
        s.area_ha_total = 9.0;
        w.add_samples({s});
        ASSERT_TRUE(w.flush(5.0));
        w.job_stop(11000);
        w.stop();
    }
    Db db = open_read_only(path);
    EXPECT_EQ(
        text(db, "SELECT field || '/' || crop || '/' || operator || '/' || water_lha FROM jobs"),
        "Achterveld/barley/anna/200.0");
    EXPECT_EQ(text(db,
                   "SELECT area_ha || ' ' || overlap_ha || ' ' || gaps_ha || ' ' || volume_l "
                   "|| ' ' || stopped_ms FROM jobs"),
              "0.5 0.01 0.002 99.5 11000");
    EXPECT_EQ(text(db,
                   "SELECT group_concat(name || ':' || dose || ':' || unit, ';') FROM "
                   "job_products"),
              "Roundup:3.0:l/ha;Ammonium sulphate:2.5:kg/ha");
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM positions WHERE job_id = 1"), 2);
    EXPECT_EQ(text(db,
                   "SELECT lat_deg || ' ' || satellites || ' ' || actual_rate_lha FROM "
                   "positions WHERE fix = 3"),
              "52.1 11 198.4");
    EXPECT_EQ(text(db, "SELECT coalesce(lat_deg, 'none') FROM positions WHERE fix = 0"), "none");
}

// A job read whole, as the exports read it: only the events and alarms during the job; and
// its GeoJSON written a Feature at a time is the whole document's bytes.
TEST(RecordJobData, EventsDuringTheJobAndTheStreamedGeoJson) {
    TempDir dir;
    const std::string path = (dir.path / "history.db").string();
    {
        Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
        migrate(db);
        db.exec("INSERT INTO jobs (name, started_ms, stopped_ms, area_ha, volume_l, boom) VALUES "
                "('north', 10000, 60000, 0.1, 20.0, '{\"section_widths_m\":[6.0,6.0]}')");
        db.exec("INSERT INTO events (t_ms, kind, actor) VALUES (5000, 'mode', 'ann'), "
                "(10000, 'job', 'ann'), (30000, 'setpoint', 'ann'), (60000, 'job', 'ann'), "
                "(70000, 'mode', 'ann')");
        db.exec("INSERT INTO alarms (code, raised_ms, cleared_ms, message) VALUES "
                "('a', 1000, 2000, 'before'), ('b', 5000, 20000, 'into it'), "
                "('c', 50000, NULL, 'still on'), ('d', 61000, NULL, 'after')");
        // Two rows east at 5 m/s, both sections, then section 2 only, then a gap.
        for (int i = 0; i <= 40; ++i) {
            const double lon = 5.66 + i * 1e-5;
            db.exec("INSERT INTO positions VALUES (" + std::to_string(10000 + i * 200) +
                    ", 1, " + (i == 30 ? "0, NULL, NULL" : "3, 51.98, " + std::to_string(lon)) +
                    ", NULL, 90.0, 18.0, 0.8, 12, " + (i < 20 ? "3" : "2") + ", 200.0, " +
                    std::to_string(195.0 + i * 0.5) + ")");
        }
    }
    Db db = open_read_only(path);
    const auto job = sprayd::record::load_job(db, 1);
    ASSERT_EQ(job.events.size(), 3u);  // 10 s, 30 s, 60 s: not the ones before and after
    EXPECT_EQ(job.events[1].kind, "setpoint");
    ASSERT_EQ(job.alarms.size(), 2u);  // b (cleared during it) and c (raised during it)
    EXPECT_EQ(job.alarms[0].code, "b");
    EXPECT_EQ(job.alarms[1].code, "c");
    EXPECT_FALSE(job.alarms[1].cleared_ms.has_value());
    ASSERT_EQ(job.positions.size(), 41u);
    EXPECT_FALSE(job.positions[30].lat_deg.has_value());
    EXPECT_EQ(job.boom.section_widths_m, (std::vector<double>{6.0, 6.0}));
    // Read in pieces, as the daemon sends it: the same rows.
    auto pieces = sprayd::record::load_job_record(db, 1);
    std::int64_t after = sprayd::record::kFromStart;
    while (sprayd::record::read_positions(db, pieces, after, 7) > 0)
        after = pieces.positions.back().t_ms;
    ASSERT_EQ(pieces.positions.size(), job.positions.size());
    for (std::size_t i = 0; i < job.positions.size(); ++i)
        EXPECT_EQ(pieces.positions[i].t_ms, job.positions[i].t_ms);

    const auto map = sprayd::record::as_applied(job);
    ASSERT_GE(map.strips.size(), 3u);
    std::ostringstream streamed;
    sprayd::record::write_geojson(job, map, streamed);
    EXPECT_EQ(streamed.str(), sprayd::record::geojson(job, map).dump());
}
