// The spray record in the history database: the migration from schema version 1 (nothing
// lost), the job's record fields and products, positions, and the coverage totals replacing
// the speed x width estimate.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "history/schema.hpp"
#include "history/writer.hpp"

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
