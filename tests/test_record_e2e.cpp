// The spray record with the real daemon on the simulated sprayer: a field run on the
// scenario's [track] whose area, overlap and volume the geometry gives, and a run with the
// GPS fix lost for 10 s (the gap is marked, nothing is invented).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "record/as_applied.hpp"
#include "record/job_data.hpp"
#include "record_fetch.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::tui::Client;
namespace h = sprayd::history;

namespace {
constexpr double kSpeed_kmh = 50.0;
constexpr double kSpeed_mps = kSpeed_kmh / 3.6;
constexpr double kBoom_m = 24.0;  // the shipped boom: 6 sections of 8 nozzles at 0.5 m

// Still for 2 s (the job starts meanwhile), then up to 50 km/h in 1 s, all sections open.
std::string scenario(int rows, double row_m, const std::string& extra) {
    return "name = \"record\"\n"
           "[track]\nstart_lat_deg = 51.98\nstart_lon_deg = 5.66\nheading_deg = 30\n"
           "row_length_m = " +
           std::to_string(row_m) + "\nrows = " + std::to_string(rows) +
           "\nrow_spacing_m = 24\n"
           "[[speed]]\nt_s = 0\nkmh = 0\n[[speed]]\nt_s = 2\nkmh = 0\n"
           "[[speed]]\nt_s = 3\nkmh = " +
           std::to_string(kSpeed_kmh) +
           "\n"
           "[[sections]]\nt_s = 0\non = [1, 2, 3, 4, 5, 6]\n" +
           extra;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs sprayctl with `args`; its exit status, and its stderr in `err`.
int sprayctl(const std::string& dir, const std::vector<std::string>& args,
             std::string* err = nullptr) {
    std::vector<std::string> argv = {SPRAYD_BIN_DIR "/sprayctl"};
    argv.insert(argv.end(), args.begin(), args.end());
    return sprayd::test::run_command(argv, nullptr, err, dir);
}

// Waits until the history file has the job's stop (written after its last positions).
void wait_job_stored(const std::string& db_path) {
    for (int i = 0; i < 100; ++i) {
        h::Db db = h::open_read_only(db_path);
        if (db.scalar_int("SELECT count(*) FROM jobs WHERE stopped_ms IS NOT NULL") > 0) return;
        std::this_thread::sleep_for(100ms);
    }
    FAIL() << "the job's stop was not stored in 10 s";
}

struct ScenarioDir {
    std::string dir = sprayd::test::make_temp_dir();
    ~ScenarioDir() { std::filesystem::remove_all(dir); }
    std::string write(const std::string& text) {
        const std::string path = dir + "/scenario.toml";
        std::ofstream(path) << text;
        return path;
    }
};

double distance_by(double loop_t_s) {  // the scenario's speed integrated
    if (loop_t_s <= 2.0) return 0.0;
    if (loop_t_s <= 3.0) return 0.5 * kSpeed_mps * (loop_t_s - 2.0) * (loop_t_s - 2.0);
    return 0.5 * kSpeed_mps + kSpeed_mps * (loop_t_s - 3.0);
}

json status(Client& c) {
    return c.request({{"class", "status"}});
}

// Starts a job with its record, regulates at 3 bar and waits until the loop time `end_s` and
// the end of the track (where the simulated receiver reports speed 0).
json spray_until(Client& c, double end_s) {
    const json started =
        c.request({{"class", "job"},
                   {"action", "start"},
                   {"name", "north field"},
                   {"field", "Achterveld 3"},
                   {"crop", "winter wheat"},
                   {"water_lha", 200},
                   {"products", {{{"name", "Capalo"}, {"dose", 1.2}, {"unit", "l/ha"}}}}});
    EXPECT_EQ(started.value("ok", false), true) << started.dump();
    c.request({{"class", "set_pressure"}, {"bar", 3.0}});
    c.request({{"class", "set_mode"}, {"mode", "pressure"}});
    for (int i = 0; i < 600; ++i) {
        const json st = status(c);
        if (st["uptime_s"].get<double>() >= end_s && st.contains("position") &&
            st["position"].value("speed_kmh", -1.0) == 0.0)
            break;
        std::this_thread::sleep_for(200ms);
    }
    return c.request({{"class", "job"}, {"action", "stop"}});
}
}  // namespace

TEST(RecordE2E, FieldRunMatchesTheGeometry) {
    ScenarioDir run;
    const int rows = 3;
    const double row_m = 100.0;
    const std::string sc = run.write(scenario(rows, row_m, ""));
    DaemonProcess d("", {"--scenario", sc});
    Client c(d.socket());
    json st = status(c);
    for (int i = 0; i < 50 && st.value("position", json{{"fix", "none"}})["fix"] == "none"; ++i) {
        std::this_thread::sleep_for(100ms);
        st = status(c);
    }
    ASSERT_TRUE(st.contains("position")) << st.dump();
    EXPECT_EQ(st["position"]["fix"], "3d");
    EXPECT_NEAR(st["position"]["lat_deg"].get<double>(), 51.98, 1e-3);
    {  // and as sprayctl status prints it
        const std::string cmd =
            std::string(SPRAYD_BIN_DIR "/sprayctl --socket ") + d.socket() + " status";
        FILE* p = ::popen(cmd.c_str(), "r");
        ASSERT_NE(p, nullptr);
        std::string text;
        char buf[512];
        while (std::fgets(buf, sizeof buf, p) != nullptr)
            text += buf;
        ::pclose(p);
        EXPECT_NE(text.find("position    51.98"), std::string::npos) << text;
        EXPECT_NE(text.find("3d fix, HDOP 0.8, 12 satellites"), std::string::npos) << text;
    }
    const double track_m = rows * row_m + (rows - 1) * std::numbers::pi * 12.0;
    double end_s = 3.0;
    while (distance_by(end_s) < track_m + 3.0)
        end_s += 0.1;
    const json stopped = spray_until(c, end_s);
    ASSERT_EQ(stopped.value("ok", false), true) << stopped.dump();
    const json& sum = stopped["stopped"];
    EXPECT_EQ(sum["area_from"], "coverage");
    // Rows one boom apart: no overlap; each turn of radius w/2 sweeps a half disc of radius w.
    const double area_m2 =
        rows * row_m * kBoom_m + (rows - 1) * std::numbers::pi / 2 * kBoom_m * kBoom_m;
    EXPECT_NEAR(sum["area_ha"].get<double>() * 1e4, area_m2, area_m2 * 0.01) << sum.dump();
    EXPECT_LT(sum["overlap_ha"].get<double>() * 1e4, area_m2 * 0.01);
    d.stop();

    h::Db db = h::open_read_only(d.db());
    h::Stmt job(db, "SELECT field, crop, operator, water_lha, area_ha, volume_l FROM jobs");
    ASSERT_TRUE(job.step());
    EXPECT_EQ(job.text(0), "Achterveld 3");
    EXPECT_EQ(job.text(1), "winter wheat");
    EXPECT_FALSE(std::string(job.text(2)).empty());  // the connecting user
    EXPECT_NEAR(job.real(4) * 1e4, area_m2, area_m2 * 0.01);
    // The volume is each stretch's area at the rate applied on it; with the same rate
    // everywhere it is the area times the mean rate of the positions on the rows.
    const double volume_l = job.real(5);
    h::Stmt rate(
        db, "SELECT avg(actual_rate_lha), count(*), min(fix) FROM positions WHERE speed_kmh > 49");
    ASSERT_TRUE(rate.step());
    EXPECT_NEAR(volume_l, job.real(4) * rate.real(0), volume_l * 0.02);
    EXPECT_GT(volume_l, 0.0);
    EXPECT_EQ(rate.int64(2), 3);
    h::Stmt n(db, "SELECT count(*), min(t_ms), max(t_ms) FROM positions");
    ASSERT_TRUE(n.step());
    const double span_s = static_cast<double>(n.int64(2) - n.int64(1)) / 1000.0;
    EXPECT_NEAR(static_cast<double>(n.int64(0)), span_s * 5.0 + 1.0, 3.0);  // 5 Hz
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM job_products WHERE name = 'Capalo'"), 1);

    // The as-applied map read back: its polygons measured from their lon/lat on a sphere (not
    // sprayd's projection), every section there, the rates those of the positions.
    const std::string out = run.dir + "/job.geojson";
    const std::string cmd =
        std::string(SPRAYD_BIN_DIR "/sprayctl export --job 1 --format geojson --db ") + d.db() +
        " -o " + out;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(out);
    const json map = json::parse(in);
    ASSERT_EQ(map["type"], "FeatureCollection");
    EXPECT_EQ(map["job"]["field"], "Achterveld 3");
    double map_m2 = 0.0, map_l = 0.0;
    std::set<int> sections;
    constexpr double kR_m = 6371008.8, kRad = std::numbers::pi / 180.0;
    for (const auto& f : map["features"]) {
        const auto& p = f["properties"];
        sections.insert(p["section"].get<int>());
        if (p["speed_kmh"].get<double>() > 49.0) {  // at full speed, not while it picks up
            EXPECT_NEAR(p["applied_rate_lha"].get<double>(), rate.real(0), rate.real(0) * 0.05);
        }
        map_l += p["applied_rate_lha"].get<double>() * p["area_m2"].get<double>() / 1e4;
        EXPECT_TRUE(p.contains("target_rate_lha") && p.contains("speed_kmh") &&
                    p.contains("start"));
        const json polys = f["geometry"]["type"] == "Polygon"
                               ? json::array({f["geometry"]["coordinates"]})
                               : f["geometry"]["coordinates"];
        for (const auto& poly : polys) {
            const auto& ring = poly[0];
            ASSERT_EQ(ring.front(), ring.back());  // closed
            double twice = 0.0;
            for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
                const double x0 = ring[i][0].get<double>() * kRad * kR_m * std::cos(51.98 * kRad);
                const double y0 = ring[i][1].get<double>() * kRad * kR_m;
                const double x1 =
                    ring[i + 1][0].get<double>() * kRad * kR_m * std::cos(51.98 * kRad);
                const double y1 = ring[i + 1][1].get<double>() * kRad * kR_m;
                twice += x0 * y1 - x1 * y0;
            }
            EXPECT_GT(twice, 0.0);  // counter-clockwise, as RFC 7946 asks
            map_m2 += 0.5 * twice;
        }
    }
    EXPECT_EQ(sections, (std::set<int>{1, 2, 3, 4, 5, 6}));
    EXPECT_NEAR(map_m2, area_m2, area_m2 * 0.01);
    EXPECT_NEAR(map_l, volume_l, volume_l * 0.01);  // the strips' rates carry the volume
}

// A job's export through the daemon rebuilds what the file holds, to the bit: the same
// record, positions, events and alarms, and the same GeoJSON bytes as with --db.
TEST(RecordE2E, ExportThroughTheDaemonIsTheFileExport) {
    ScenarioDir run;
    const std::string sc = run.write(scenario(2, 100.0, ""));
    // 50 positions a second: a job of 20 s is a thousand positions, two pieces on the wire.
    std::string config = slurp(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    const auto at = config.find("position_hz = 5 ");
    ASSERT_NE(at, std::string::npos);
    config.replace(at, 16, "position_hz = 50");
    DaemonProcess d(config, {"--scenario", sc});
    Client c(d.socket());
    double end_s = 3.0;
    while (distance_by(end_s) < 2 * 100.0 + std::numbers::pi * 12.0 + 3.0)
        end_s += 0.1;
    const json stopped = spray_until(c, end_s);
    ASSERT_EQ(stopped.value("ok", false), true) << stopped.dump();
    wait_job_stored(d.db());

    const std::string live = run.dir + "/live.geojson", file = run.dir + "/file.geojson";
    std::string err;
    ASSERT_EQ(sprayctl(run.dir,
                       {"--socket", d.socket(), "export", "--job", "1", "--format", "geojson",
                        "-o", live},
                       &err),
              0)
        << err;
    EXPECT_NE(err.find("strips from"), std::string::npos) << err;
    ASSERT_EQ(sprayctl(run.dir,
                       {"export", "--job", "1", "--format", "geojson", "--db", d.db(), "-o", file},
                       &err),
              0)
        << err;
    const std::string a = slurp(live), b = slurp(file);
    EXPECT_GT(a.size(), 10000u);
    EXPECT_TRUE(a == b) << "through the daemon " << a.size() << " bytes, from the file "
                        << b.size();

    // The job rebuilt from the wire is the one in the file, every value.
    const auto got = sprayd::tui::fetch_job(d.socket(), 1, false);
    h::Db db = h::open_read_only(d.db());
    const auto want = sprayd::record::load_job(db, 1);
    EXPECT_EQ(got.record.name, want.record.name);
    EXPECT_EQ(got.record.field, want.record.field);
    EXPECT_EQ(got.record.operator_name, want.record.operator_name);
    EXPECT_EQ(got.record.water_lha, want.record.water_lha);
    EXPECT_EQ(got.record.boom, want.record.boom);
    ASSERT_EQ(got.record.products.size(), 1u);
    EXPECT_EQ(got.record.products[0].dose, want.record.products[0].dose);
    EXPECT_EQ(got.started_ms, want.started_ms);
    EXPECT_EQ(got.stopped_ms, want.stopped_ms);
    EXPECT_EQ(got.area_ha, want.area_ha);
    EXPECT_EQ(got.volume_l, want.volume_l);
    EXPECT_EQ(got.overlap_ha, want.overlap_ha);
    EXPECT_EQ(got.gaps_ha, want.gaps_ha);
    EXPECT_EQ(got.boom.section_widths_m, want.boom.section_widths_m);
    ASSERT_EQ(got.positions.size(), want.positions.size());
    EXPECT_GT(want.positions.size(), 500u);  // more than one piece on the wire
    for (std::size_t i = 0; i < want.positions.size(); ++i) {
        const auto &g = got.positions[i], &w = want.positions[i];
        ASSERT_TRUE(g.t_ms == w.t_ms && g.fix == w.fix && g.lat_deg == w.lat_deg &&
                    g.lon_deg == w.lon_deg && g.alt_m == w.alt_m && g.track_deg == w.track_deg &&
                    g.speed_kmh == w.speed_kmh && g.hdop == w.hdop &&
                    g.satellites == w.satellites && g.sections == w.sections &&
                    g.target_rate_lha == w.target_rate_lha &&
                    g.actual_rate_lha == w.actual_rate_lha)
            << "position " << i;
    }
    EXPECT_EQ(got.events, want.events);
    EXPECT_GE(want.events.size(), 3u);  // the job's start and stop, the mode, the set-point
    EXPECT_EQ(got.alarms, want.alarms);

    // An unknown job: said so, and nothing written.
    const std::string none = run.dir + "/none.geojson";
    EXPECT_EQ(sprayctl(run.dir,
                       {"--socket", d.socket(), "export", "--job", "7", "--format", "geojson",
                        "-o", none},
                       &err),
              1);
    EXPECT_NE(err.find("there is no job 7"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(none));
    // A format that is not a job's, refused before anything is read.
    EXPECT_EQ(sprayctl(run.dir,
                       {"--socket", d.socket(), "export", "--job", "1", "--format", "csv", "-o",
                        none},
                       &err),
              2);
    EXPECT_NE(err.find("not a job format"), std::string::npos) << err;
}

// sprayd stopped with SIGTERM in the middle of a job and started again on the same file: the
// job goes on (PROTOCOL.md, job), its coverage rebuilt from the stored positions, so that its
// area and volume are kept and the ground sprayed again after the restart is overlap.
TEST(RecordE2E, AJobGoesOnAcrossARestart) {
    ScenarioDir run;
    const double row_m = 150.0;
    const std::string sc = run.write(scenario(1, row_m, ""));
    const std::string db_path = run.dir + "/history.db";
    double area1_ha = 0.0, volume1_l = 0.0;
    std::string started;
    {
        DaemonProcess d("", {"--scenario", sc}, {}, db_path);
        Client c(d.socket());
        ASSERT_EQ(c.request({{"class", "job"},
                             {"action", "start"},
                             {"name", "north field"},
                             {"crop", "winter wheat"}})
                      .value("ok", false),
                  true);
        c.request({{"class", "set_pressure"}, {"bar", 3.0}});
        c.request({{"class", "set_mode"}, {"mode", "pressure"}});
        json st;
        for (int i = 0; i < 300; ++i) {  // 75 m down the row
            st = status(c);
            if (st["uptime_s"].get<double>() >= 8.0) break;
            std::this_thread::sleep_for(100ms);
        }
        ASSERT_EQ(st["job"]["area_from"], "coverage") << st.dump();
        ASSERT_EQ(d.stop(SIGTERM), 0) << d.log();
        h::Db db = h::open_read_only(db_path);
        h::Stmt job(db, "SELECT area_ha, volume_l, stopped_ms FROM jobs WHERE id = 1");
        ASSERT_TRUE(job.step());
        area1_ha = job.real(0);
        volume1_l = job.real(1);
        EXPECT_EQ(job.type(2), SQLITE_NULL);  // still running
        started = st["job"]["started"];
        // As far as the status said, give or take the last fifth of a second.
        EXPECT_NEAR(area1_ha * 1e4, st["job"]["area_ha"].get<double>() * 1e4,
                    0.4 * kSpeed_mps * kBoom_m);
        EXPECT_GT(area1_ha * 1e4, 50.0 * kBoom_m);
    }
    const std::int64_t restart_ms = [&] {
        h::Db db = h::open_read_only(db_path);
        return db.scalar_int("SELECT max(t_ms) FROM positions");
    }();
    const auto positions1 = [&] {
        h::Db db = h::open_read_only(db_path);
        return db.scalar_int("SELECT count(*) FROM positions WHERE job_id = 1");
    }();
    DaemonProcess d("", {"--scenario", sc}, {}, db_path);
    Client c(d.socket());
    json st = status(c);
    ASSERT_TRUE(st.contains("job")) << st.dump();
    EXPECT_EQ(st["job"]["name"], "north field");
    EXPECT_EQ(st["job"]["started"], started);
    EXPECT_EQ(st["job"]["crop"], "winter wheat");
    // The coverage restored before the sprayer moves again (it stands for 2 s).
    EXPECT_NEAR(st["job"]["area_ha"].get<double>(), area1_ha, 2e-4) << st.dump();
    EXPECT_NEAR(st["job"]["volume_l"].get<double>(), volume1_l, 0.02) << st.dump();
    c.request({{"class", "set_pressure"}, {"bar", 3.0}});
    c.request({{"class", "set_mode"}, {"mode", "pressure"}});
    double end_s = 3.0;
    while (distance_by(end_s) < row_m + 3.0)
        end_s += 0.1;
    for (int i = 0; i < 600; ++i) {
        st = status(c);
        if (st["uptime_s"].get<double>() >= end_s && st["position"].value("speed_kmh", -1.0) == 0.0)
            break;
        std::this_thread::sleep_for(200ms);
    }
    const json stopped = c.request({{"class", "job"}, {"action", "stop"}});
    ASSERT_EQ(stopped.value("ok", false), true) << stopped.dump();
    const json& sum = stopped["stopped"];
    // The row once, and the stretch before the restart a second time.
    const double row_m2 = row_m * kBoom_m;
    EXPECT_NEAR(sum["area_ha"].get<double>() * 1e4, row_m2, row_m2 * 0.01) << sum.dump();
    // The overlap is where the two runs' sprayed stretches of the row meet: from the stored
    // positions, each run's stretch from its first position with sections open to the last
    // one after it (a sprayer slow to start may begin the second run past the row's start).
    const auto stretch = [&](bool second) {
        h::Db db = h::open_read_only(db_path);
        h::Stmt p(db, second ? "SELECT lat_deg, lon_deg, sections FROM positions WHERE t_ms > "
                               "?1 ORDER BY t_ms"
                             : "SELECT lat_deg, lon_deg, sections FROM positions WHERE t_ms <= "
                               "?1 ORDER BY t_ms");
        p.bind(1, restart_ms);
        double from_m = -1.0, to_m = -1.0;
        bool open = false;
        constexpr double kRad = std::numbers::pi / 180.0, kR_m = 6371008.8;
        while (p.step()) {
            const double north_m = (p.real(0) - 51.98) * kRad * kR_m;
            const double east_m = (p.real(1) - 5.66) * kRad * kR_m * std::cos(51.98 * kRad);
            const double along_m = std::hypot(north_m, east_m);
            if (open) to_m = along_m;  // the strip to here had the last one's sections
            open = p.int64(2) != 0;
            if (open && from_m < 0) from_m = along_m;
        }
        return std::pair{from_m, to_m};
    };
    const auto [a1, b1] = stretch(false);
    const auto [a2, b2] = stretch(true);
    const double overlap_m2 = (std::min(b1, b2) - std::max(a1, a2)) * kBoom_m;
    EXPECT_GT(overlap_m2, 0.0);
    EXPECT_NEAR(sum["overlap_ha"].get<double>() * 1e4, overlap_m2, 2 * 0.2 * kSpeed_mps * kBoom_m)
        << sum.dump() << " first run " << a1 << " to " << b1 << " m, second " << a2 << " to "
        << b2 << " m";
    EXPECT_GT(sum["volume_l"].get<double>(), volume1_l * 1.5) << sum.dump();
    d.stop();
    h::Db db = h::open_read_only(db_path);
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM jobs"), 1);
    EXPECT_GT(db.scalar_int("SELECT count(*) FROM positions WHERE job_id = 1"), positions1 + 50);
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM jobs WHERE stopped_ms IS NOT NULL"), 1);
}

TEST(RecordE2E, FixLostForTenSecondsIsAGapNotAGuess) {
    ScenarioDir run;
    const double row_m = 400.0;
    const std::string sc = run.write(
        scenario(1, row_m, "[[fault]]\nt_s = 10\nduration_s = 10\nkind = \"gps_lost\"\n"));
    DaemonProcess d("", {"--scenario", sc});
    Client c(d.socket());
    double end_s = 3.0;
    while (distance_by(end_s) < row_m + 3.0)
        end_s += 0.1;
    bool saw_no_fix = false;
    std::thread watch([&] {
        Client w(d.socket());
        for (int i = 0; i < 300 && !saw_no_fix; ++i) {
            const json st = status(w);
            if (st.contains("position") && st["position"]["fix"] == "none") saw_no_fix = true;
            std::this_thread::sleep_for(100ms);
        }
    });
    const json stopped = spray_until(c, end_s);
    watch.join();
    EXPECT_TRUE(saw_no_fix);
    ASSERT_EQ(stopped.value("ok", false), true) << stopped.dump();
    // 10 s at 50 km/h unsprayed as far as the record knows, give or take a position (0.2 s)
    // each side.
    const double lost_m = kSpeed_mps * 10.0;
    const double area_m2 = (row_m - lost_m) * kBoom_m;
    EXPECT_NEAR(stopped["stopped"]["area_ha"].get<double>() * 1e4, area_m2,
                2 * 0.2 * kSpeed_mps * kBoom_m);
    d.stop();
    h::Db db = h::open_read_only(d.db());
    h::Stmt gap(db, "SELECT count(*), min(t_ms), max(t_ms) FROM positions WHERE fix = 0");
    ASSERT_TRUE(gap.step());
    EXPECT_NEAR(static_cast<double>(gap.int64(0)), 50.0, 2.0);  // 10 s at 5 Hz
    EXPECT_NEAR(static_cast<double>(gap.int64(2) - gap.int64(1)), 9800.0, 400.0);
    EXPECT_EQ(db.scalar_int("SELECT count(*) FROM positions WHERE fix = 0 AND lat_deg IS NOT NULL"),
              0);
}
