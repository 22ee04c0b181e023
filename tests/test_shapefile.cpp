// The shapefile export read back by an independent reader, GDAL's ogrinfo: the files, the
// feature count, the fields and their types, the coordinate system, every feature's values
// against the positions in the history, and the polygons' ellipsoidal area (SpatiaLite's
// ST_Area through ogrinfo's SQL) against the job's area and overlap.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "export_readers.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "record_job_fixture.hpp"

using namespace sprayd;
using namespace sprayd::testing;
namespace fs = std::filesystem;

namespace {
const std::string kSprayctl = SPRAYD_BIN_DIR "/sprayctl";

// ogrinfo's features: "OGRFeature(...):N" then "  Name (Type) = value" lines.
std::vector<std::map<std::string, std::string>> features(const std::string& text) {
    std::vector<std::map<std::string, std::string>> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("OGRFeature(", 0) == 0) {
            out.emplace_back();
            continue;
        }
        const auto eq = line.find(" = "), paren = line.find(" (");
        if (out.empty() || line.rfind("  ", 0) != 0 || eq == std::string::npos ||
            paren == std::string::npos || paren > eq)
            continue;
        out.back()[line.substr(2, paren - 2)] = line.substr(eq + 3);
    }
    return out;
}

double num(const std::map<std::string, std::string>& f, const std::string& k) {
    const auto it = f.find(k);
    return it == f.end() ? std::nan("") : std::stod(it->second);
}

struct Exported {
    ExportTempDir dir;
    FixtureJob job;
    fs::path db, shp;
};

void export_fixture(Exported& e) {
    e.db = e.dir.path / "history.db";
    e.job = write_fixture_job(e.db.string());
    const auto r = run_command(kSprayctl + " export --job 1 --format shapefile --db " +
                               e.db.string() + " -o " + (e.dir.path / "maps").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    e.shp = e.dir.path / "maps" / "job1.shp";
}
}  // namespace

TEST(Shapefile, OgrinfoReadsTheFieldsTheCrsAndTheCount) {
    Exported e;
    export_fixture(e);
    for (const char* ext : {".shp", ".shx", ".dbf", ".prj"})
        EXPECT_TRUE(fs::exists(fs::path(e.shp).replace_extension(ext))) << ext;
    const auto r = run_command("ogrinfo -so " + e.shp.string() + " job1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string& t = r.output;
    EXPECT_NE(t.find("Geometry: Polygon"), std::string::npos) << t;
    EXPECT_NE(t.find("GEOGCRS[\"WGS 84\""), std::string::npos) << t;
    EXPECT_NE(t.find("ID[\"EPSG\",4326]"), std::string::npos) << t;
    for (const char* field :
         {"Job: Integer (9.0)", "Section: Integer (4.0)", "AppliedLha: Real (10.1)",
          "TargetLha: Real (10.1)", "Speed_kmh: Real (8.2)", "Time: String (24.0)",
          "TimeEnd: String (24.0)", "Area_m2: Real (14.2)"})
        EXPECT_NE(t.find(field), std::string::npos) << field << " in\n" << t;
    // As many features as the GeoJSON export of the same job has.
    const auto g = run_command(kSprayctl + " export --job 1 --format geojson --db " +
                               e.db.string() + " -o " + (e.dir.path / "j.geojson").string());
    ASSERT_EQ(g.exit_code, 0) << g.output;
    const auto gj = run_command("ogrinfo -so " + (e.dir.path / "j.geojson").string() + " j");
    const auto count = [](const std::string& s) {
        const auto at = s.find("Feature Count: ");
        return at == std::string::npos ? -1 : std::stoi(s.substr(at + 15));
    };
    // From the history: runs of steps between two fixes with the boom open at one rate, cut
    // every 25 steps (5 s at 5 Hz), for each of the 6 sections.
    history::Db db = history::open_read_only(e.db.string());
    history::Stmt pos(db, "SELECT fix, sections, actual_rate_lha FROM positions ORDER BY t_ms");
    int expected = 0, run = 0, last_fix = 0;
    double run_rate = -1.0;
    while (pos.step()) {
        const int fix = static_cast<int>(pos.int64(0));
        if (run > 0 && (fix < 2 || last_fix < 2)) {  // the step to here is not drawn
            expected += 6 * ((run + 24) / 25);
            run = 0;
        }
        if (fix >= 2 && last_fix >= 2 && run_rate >= 0.0) ++run;  // the step from the last
        last_fix = fix;
        const bool open = pos.int64(1) == 63;
        if (!open || pos.real(2) != run_rate) {
            if (run > 0) expected += 6 * ((run + 24) / 25);
            run = 0;
        }
        run_rate = open && fix >= 2 ? pos.real(2) : -1.0;
    }
    EXPECT_EQ(count(t), expected);
    EXPECT_EQ(count(t), count(gj.output)) << gj.output;
}

TEST(Shapefile, EveryFeatureMatchesTheHistoryAndTheAreaTheJob) {
    Exported e;
    export_fixture(e);
    const auto r =
        run_command("ogrinfo -q " + e.shp.string() +
                    " -dialect SQLite -sql \"SELECT Job, Section, AppliedLha, TargetLha, "
                    "Speed_kmh, Time, TimeEnd, Area_m2, ST_Area(geometry, 1) AS "
                    "geo_m2 FROM job1\"");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto fs_ = features(r.output);
    ASSERT_GT(fs_.size(), 100u) << r.output.substr(0, 2000);
    history::Db db = history::open_read_only(e.db.string());
    history::Stmt mean(db,
                       "SELECT avg(actual_rate_lha), avg(target_rate_lha), avg(speed_kmh), "
                       "count(*) FROM positions WHERE t_ms >= ?1 AND t_ms < ?2 AND fix >= 2 AND "
                       "(sections >> ?3) & 1");
    std::map<int, std::int64_t> sprayed_ms;  // per section, as the features say
    double geo_m2 = 0.0;
    for (const auto& f : fs_) {
        const int section = static_cast<int>(num(f, "Section"));
        ASSERT_GE(section, 1);
        ASSERT_LE(section, 6);
        EXPECT_EQ(num(f, "Job"), 1.0);
        const auto t0 = history::parse_time_ms(f.at("Time"));
        const auto t1 = history::parse_time_ms(f.at("TimeEnd"));
        ASSERT_TRUE(t0 && t1) << f.at("Time") << " " << f.at("TimeEnd");
        sprayed_ms[section] += *t1 - *t0;
        mean.bind(1, *t0).bind(2, *t1).bind(3, section - 1);
        ASSERT_TRUE(mean.step());
        ASSERT_GT(mean.int64(3), 0) << f.at("Time");
        EXPECT_NEAR(num(f, "AppliedLha"), mean.real(0), 0.051) << f.at("Time");
        EXPECT_NEAR(num(f, "TargetLha"), mean.real(1), 0.051);
        EXPECT_NEAR(num(f, "Speed_kmh"), mean.real(2), 0.0051);
        mean.reset();
        EXPECT_NEAR(num(f, "Area_m2"), num(f, "geo_m2"), 1e-3 * num(f, "geo_m2") + 0.01);
        geo_m2 += num(f, "geo_m2");
    }
    // Each section's strips last as long as the history has it open between two fixes.
    history::Stmt open_ms(db,
                          "SELECT count(*) * 200 FROM positions a JOIN positions b ON b.t_ms = "
                          "a.t_ms + 200 WHERE a.fix >= 2 AND b.fix >= 2 AND (a.sections >> ?1) & 1");
    for (int s = 1; s <= 6; ++s) {
        open_ms.bind(1, s - 1);
        ASSERT_TRUE(open_ms.step());
        EXPECT_EQ(sprayed_ms[s], open_ms.int64(0)) << "section " << s;
        open_ms.reset();
    }
    // Every sprayed step of the fixture is straight with the whole boom open: 24 m x 0.2 s x
    // 10 km/h of ground, so the polygons add up to that times the steps the history holds.
    const double steps = static_cast<double>(
        db.scalar_int("SELECT count(*) FROM positions a JOIN positions b ON b.t_ms = a.t_ms + 200 "
                      "WHERE a.fix >= 2 AND b.fix >= 2 AND a.sections = 63"));
    const double step_m2 = 24.0 * 0.2 * 10.0 / 3.6;
    EXPECT_NEAR(geo_m2, steps * step_m2, 1e-3 * steps * step_m2);
    EXPECT_NEAR(geo_m2, e.job.swept_m2, 1e-3 * e.job.swept_m2);
    // Ground sprayed twice is in two strips: the polygons hold the job's area and, beyond it,
    // the 2 m strips where rows 2 and 3 lie over the row before (2 x 100 m, less the lost fix).
    const double area_m2 = std::stod(db.scalar_text("SELECT area_ha * 1e4 FROM jobs WHERE id = 1"));
    EXPECT_NEAR(area_m2, e.job.area_ha * 1e4, 0.01);
    EXPECT_GT(geo_m2 - area_m2, 2 * 2.0 * 100.0 - 2 * 2.0 * 8.0);
    EXPECT_LT(geo_m2 - area_m2, 2 * 2.0 * 100.0);
    std::printf("polygons %.1f m^2 (ellipsoidal), %g steps x %.3f m^2, the job's area %.1f m^2\n",
                geo_m2, steps, step_m2, area_m2);
}

TEST(Shapefile, PathNamingTheShpAndErrorsThatSayWhatToDo) {
    ExportTempDir dir;
    const std::string db = (dir.path / "history.db").string();
    write_fixture_job(db);
    const auto named = run_command(kSprayctl + " export --job 1 --format shapefile --db " + db +
                                   " -o " + (dir.path / "north.shp").string());
    ASSERT_EQ(named.exit_code, 0) << named.output;
    for (const char* f : {"north.shp", "north.shx", "north.dbf", "north.prj"})
        EXPECT_TRUE(fs::exists(dir.path / f)) << f;
    const auto no_o = run_command(kSprayctl + " export --job 1 --format shapefile --db " + db);
    EXPECT_EQ(no_o.exit_code, 2);
    EXPECT_NE(no_o.output.find("needs -o PATH"), std::string::npos) << no_o.output;
    const auto bad = run_command(kSprayctl + " export --job 1 --format shapefile --db " + db +
                                 " -o /proc/sprayd-no/north.shp");
    EXPECT_EQ(bad.exit_code, 1);
    EXPECT_NE(bad.output.find("cannot write"), std::string::npos) << bad.output;
    const auto no_job = run_command(kSprayctl + " export --job 7 --format shapefile --db " + db +
                                    " -o " + dir.path.string());
    EXPECT_EQ(no_job.exit_code, 1);
    EXPECT_NE(no_job.output.find("no job 7"), std::string::npos) << no_job.output;
}
