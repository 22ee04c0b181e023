// ISOXML task data from a field run of the real daemon on the simulated sprayer, read back by
// an independent reader: the `isoxml` package from the npm registry, run by node
// (tests/isoxml_reader.js, installed by scripts/setup), and compared value by value with the
// history file. The run loses the GPS fix for 3 s: the time log must say so, not guess.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "record/isoxml.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
namespace h = sprayd::history;

namespace {
constexpr double kSpeed_kmh = 50.0;
// The export's time zone, a POSIX rule (no zone database needed): UTC+5:30, so that a time
// written in UTC, or an offset taken the wrong way, is off by hours.
constexpr const char* kZone = "XST-5:30";
constexpr std::int64_t kZoneOffset_ms = 5 * 3600000 + 30 * 60000;

std::string scenario() {
    return "name = \"isoxml\"\n"
           "[track]\nstart_lat_deg = 51.98\nstart_lon_deg = 5.66\nheading_deg = 30\n"
           "row_length_m = 100\nrows = 2\nrow_spacing_m = 24\n"
           "[[speed]]\nt_s = 0\nkmh = 0\n[[speed]]\nt_s = 2\nkmh = 0\n"
           "[[speed]]\nt_s = 3\nkmh = 50\n"
           "[[sections]]\nt_s = 0\non = [1, 2, 3, 4, 5, 6]\n"
           "[[sections]]\nt_s = 6\non = [1, 2, 4, 5, 6]\n"  // section 3 off for 2 s
           "[[sections]]\nt_s = 8\non = [1, 2, 3, 4, 5, 6]\n"
           "[[fault]]\nt_s = 10\nduration_s = 3\nkind = \"gps_lost\"\n";
}

// A job on the scenario's track until its end (the simulated receiver then reports 0 km/h).
void spray_field(sprayd::tui::Client& c) {
    const json started =
        c.request({{"class", "job"},
                   {"action", "start"},
                   {"name", "north field"},
                   {"field", "Achterveld 3"},
                   {"crop", "winter wheat"},
                   {"products", {{{"name", "Capalo"}, {"dose", 1.2}, {"unit", "l/ha"}}}}});
    ASSERT_EQ(started.value("ok", false), true) << started.dump();
    c.request({{"class", "set_pressure"}, {"bar", 3.0}});
    c.request({{"class", "set_mode"}, {"mode", "pressure"}});
    const double track_m = 2 * 100.0 + std::acos(-1.0) * 12.0;
    const double end_s = 3.0 + (track_m + 3.0) / (kSpeed_kmh / 3.6);
    for (int i = 0; i < 600; ++i) {
        const json st = c.request({{"class", "status"}});
        if (st["uptime_s"].get<double>() >= end_s && st.contains("position") &&
            st["position"].value("speed_kmh", -1.0) == 0.0)
            break;
        std::this_thread::sleep_for(200ms);
    }
    const json stopped = c.request({{"class", "job"}, {"action", "stop"}});
    ASSERT_EQ(stopped.value("ok", false), true) << stopped.dump();
}

std::string command_path(const std::string& name) {
    std::string out;
    if (sprayd::test::run_command({"sh", "-c", "command -v " + name}, &out) != 0) return "";
    while (!out.empty() && (out.back() == '\n' || out.back() == ' '))
        out.pop_back();
    return out;
}

struct Row {  // a position as the history holds it
    std::int64_t t_ms;
    int fix;
    std::optional<double> lat, lon, alt, speed, hdop;
    std::optional<int> sats;
    std::uint32_t sections;
    double target, actual;
};

std::vector<Row> positions(h::Db& db) {
    std::vector<Row> out;
    h::Stmt s(db,
              "SELECT t_ms, fix, lat_deg, lon_deg, alt_m, speed_kmh, hdop, satellites, sections, "
              "target_rate_lha, actual_rate_lha FROM positions WHERE job_id = 1 ORDER BY t_ms");
    auto opt = [&](int c) {
        return s.type(c) == SQLITE_NULL ? std::nullopt : std::optional<double>(s.real(c));
    };
    while (s.step()) {
        Row r{s.int64(0),
              static_cast<int>(s.int64(1)),
              opt(2),
              opt(3),
              opt(4),
              opt(5),
              opt(6),
              std::nullopt,
              static_cast<std::uint32_t>(s.int64(8)),
              s.real(9),
              s.real(10)};
        if (s.type(7) != SQLITE_NULL) r.sats = static_cast<int>(s.int64(7));
        out.push_back(r);
    }
    return out;
}

std::uint32_t condensed(std::uint32_t sections) {  // DDI 161 of six sections
    std::uint32_t v = 0;
    for (int s = 0; s < 16; ++s)
        v |= (s < 6 ? (sections >> s & 1u) : 3u) << (2 * s);
    return v;
}

// One record of the time log as the package read it against the history's row.
void expect_record(const json& rec, const Row& row, std::size_t i) {
    SCOPED_TRACE("record " + std::to_string(i));
    // The local time of the row, to the millisecond (the package reads it as if UTC).
    EXPECT_EQ(rec["local_ms"].get<std::int64_t>(), row.t_ms + kZoneOffset_ms);
    const json& v = rec["values"];
    if (row.fix >= 2) {
        EXPECT_EQ(rec["status"], "1");
        EXPECT_NEAR(rec["north"].get<double>(), *row.lat, 0.5e-7 + 1e-12);  // 1e-7 deg steps
        EXPECT_NEAR(rec["east"].get<double>(), *row.lon, 0.5e-7 + 1e-12);
        if (row.alt) {
            EXPECT_NEAR(rec["up_mm"].get<double>(), *row.alt * 1000.0, 0.5);
        }
        if (row.hdop) {
            EXPECT_NEAR(rec["hdop"].get<double>(), *row.hdop, 0.05 + 1e-9);
        }
        if (row.sats) {
            EXPECT_EQ(rec["satellites"].get<int>(), *row.sats);
        }
        EXPECT_TRUE(rec["valid_position"].get<bool>());
    } else {  // no fix: said so, and no position made up
        EXPECT_EQ(rec["status"], "0");
        EXPECT_EQ(rec["north"].get<double>(), 0.0);
        EXPECT_EQ(rec["east"].get<double>(), 0.0);
        EXPECT_FALSE(rec["valid_position"].get<bool>());
    }
    // 1 l/ha = 100 mm^3/m^2, in the DDI's 0.01 mm^3/m^2.
    EXPECT_NEAR(v["0001_DET-2"].get<double>(), row.target * 1e4, 0.5 + 1e-6);
    EXPECT_NEAR(v["0002_DET-2"].get<double>(), row.actual * 1e4, 0.5 + 1e-6);
    EXPECT_EQ(v["008D_DET-2"].get<int>(), (row.sections & 0x3Fu) != 0 ? 1 : 0);
    EXPECT_EQ(static_cast<std::uint32_t>(v["00A1_DET-2"].get<std::int32_t>()),
              condensed(row.sections));
    if (row.speed) {
        EXPECT_NEAR(v["018D_DET-1"].get<double>(), *row.speed / 3.6 * 1000.0, 0.5 + 1e-6);
    } else {
        EXPECT_FALSE(v.contains("018D_DET-1"));
    }
}
}  // namespace

TEST(IsoxmlE2E, FieldRunReadBackByTheIsoxmlPackage) {
    const std::string node = command_path("node");
    const std::string modules = SPRAYD_ISOXML_READER_DIR;
    if (node.empty() || !std::filesystem::exists(modules + "/isoxml/package.json"))
        GTEST_SKIP() << "the independent ISOXML reader is not installed (node: "
                     << (node.empty() ? "absent" : node) << ", isoxml package in " << modules
                     << ": " << (node.empty() ? "not checked" : "absent")
                     << "); scripts/setup installs both";
    const std::string dir = sprayd::test::make_temp_dir();
    std::ofstream(dir + "/scenario.toml") << scenario();
    DaemonProcess d("", {"--scenario", dir + "/scenario.toml"});
    {
        sprayd::tui::Client c(d.socket());
        spray_field(c);
    }
    d.stop();

    const std::string zip = dir + "/task.zip";
    std::string out, err;
    ASSERT_EQ(sprayd::test::run_command(
                  {"env", std::string("TZ=") + kZone, SPRAYD_BIN_DIR "/sprayctl", "export", "--job",
                   "1", "--format", "isoxml", "--db", d.db(), "-o", zip},
                  &out, &err, dir),
              0)
        << err;
    ASSERT_EQ(sprayd::test::run_command({"env", "NODE_PATH=" + modules, node,
                                         SPRAYD_SOURCE_DIR "/tests/isoxml_reader.js", zip},
                                        &out, &err, dir),
              0)
        << err;
    const json got = json::parse(out);

    h::Db db = h::open_read_only(d.db());
    h::Stmt job(db,
                "SELECT name, field, crop, operator, started_ms, stopped_ms, area_ha, volume_l "
                "FROM jobs WHERE id = 1");
    ASSERT_TRUE(job.step());
    const double area_m2 = job.real(6) * 1e4, volume_l = job.real(7);
    ASSERT_GT(area_m2, 4000.0);

    // The package has nothing to say but that it looked for TLG00001.xml and .bin in lower case
    // (the standard's names are upper case).
    for (const auto& w : got["warnings"])
        EXPECT_NE(w.get<std::string>().find("Letter case of filename"), std::string::npos) << w;
    EXPECT_EQ(got["version"], json::array({"4", "3"}));
    const json& t = got["task"];
    EXPECT_EQ(t["designator"], job.text(0));
    EXPECT_EQ(t["status"], "4");  // completed
    EXPECT_EQ(t["field"], job.text(1));
    EXPECT_EQ(t["crop"], job.text(2));
    EXPECT_EQ(t["worker"], job.text(3));
    EXPECT_EQ(t["field_area_m2"].get<double>(), std::round(area_m2));
    // Start and stop to the second, with the zone's offset: the same instants.
    EXPECT_LE(job.int64(4) - t["start_ms"].get<std::int64_t>(), 999);
    EXPECT_GE(job.int64(4) - t["start_ms"].get<std::int64_t>(), 0);
    EXPECT_LE(job.int64(5) - t["stop_ms"].get<std::int64_t>(), 999);
    EXPECT_GE(job.int64(5) - t["stop_ms"].get<std::int64_t>(), 0);
    EXPECT_EQ(t["totals"]["0050_DET-1"].get<double>(), std::round(volume_l));  // 1 L steps
    EXPECT_EQ(t["totals"]["0074_DET-1"].get<double>(), std::round(area_m2));   // 1 m^2 steps
    ASSERT_EQ(got["products"].size(), 1u);
    EXPECT_EQ(got["products"][0]["designator"], "Capalo");
    EXPECT_EQ(got["products"][0]["ddi"], "0001");
    EXPECT_EQ(got["products"][0]["value"], 12000);  // 1.2 l/ha = 120 mm^3/m^2

    // The device: a boom of 24 m in six sections of 4 m, from 10 m left to 10 m right.
    std::map<std::string, json> det;
    for (const auto& e : got["device"]["elements"])
        det[e["id"].get<std::string>()] = e;
    EXPECT_EQ(det["DET-2"]["properties"]["0043"], 24000);
    for (int s = 0; s < 6; ++s) {
        const json& e = det["DET-" + std::to_string(4 + s)];
        EXPECT_EQ(e["type"], "4");
        EXPECT_EQ(e["properties"]["0043"], 4000);
        EXPECT_EQ(e["properties"]["0087"], -10000 + 4000 * s);
    }

    // The time log: a record per stored position, each compared with its row.
    const std::vector<Row> rows = positions(db);
    ASSERT_EQ(got["timelogs"].size(), 1u);
    const json& tl = got["timelogs"][0];
    EXPECT_TRUE(tl["parsing_errors"].empty()) << tl["parsing_errors"];
    EXPECT_EQ(tl["length"], tl["bin_bytes"]);
    const json& recs = tl["records"];
    ASSERT_EQ(recs.size(), rows.size());
    ASSERT_EQ(tl["plain"].size(), rows.size());
    int gap = 0, section3_off = 0;
    double last_area = 0.0, last_volume = 0.0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const json& rec = recs[i];
        expect_record(rec, rows[i], i);
        gap += rows[i].fix < 2 ? 1 : 0;
        section3_off += rows[i].fix >= 2 && (rows[i].sections & 0x3Fu) == 0x3Bu ? 1 : 0;
        // The running totals never go back, and do not grow across the gap.
        const double a = rec["values"]["0074_DET-1"].get<double>();
        const double v = rec["values"]["0050_DET-1"].get<double>();
        EXPECT_GE(a, last_area) << i;
        EXPECT_GE(v, last_volume) << i;
        if (rows[i].fix < 2) {
            EXPECT_EQ(a, last_area) << i;
        }
        last_area = a;
        last_volume = v;
        // The plain parse of the same bytes agrees with the package's.
        const json& p = tl["plain"][i];
        EXPECT_EQ(p["local_ms"], rec["local_ms"]) << i;
        EXPECT_EQ(p["north"], rec["north"]) << i;
        EXPECT_EQ(p["east"], rec["east"]) << i;
        EXPECT_EQ(p["values"], rec["values"]) << i;
    }
    EXPECT_NEAR(gap, 15, 2) << "3 s without fix at 5 Hz";
    EXPECT_NEAR(section3_off, 10, 2) << "2 s with section 3 closed";
    // The last totals are the job's: the run sprays nothing twice (rows one boom apart).
    EXPECT_NEAR(last_area, area_m2, area_m2 * 0.01);
    EXPECT_NEAR(last_volume, volume_l, 1.0 + volume_l * 0.01);
    std::filesystem::remove_all(dir);
}

// A boom of 20 sections (their states in DDIs 161 and 162), the water rate and the note, in task
// data written without a daemon and read back by the package: the reader takes every element
// (it refuses what the schema does not have) and agrees with the plain parse of the records.
TEST(IsoxmlE2E, TwentySectionsWaterAndNoteReadBackByTheIsoxmlPackage) {
    const std::string node = command_path("node");
    const std::string modules = SPRAYD_ISOXML_READER_DIR;
    if (node.empty() || !std::filesystem::exists(modules + "/isoxml/package.json"))
        GTEST_SKIP() << "the independent ISOXML reader is not installed; scripts/setup installs it";
    const std::string dir = sprayd::test::make_temp_dir();
    sprayd::record::JobData job;
    job.record.name = "wide";
    job.record.products = {{"Capalo", 1.2, "l/ha"}};
    job.record.water_lha = 150.0;
    job.record.note = "wind from the west";
    job.boom.section_widths_m.assign(20, 1.5);
    job.started_ms = 1796000000000;
    for (int i = 0; i < 4; ++i) {
        h::PositionRow p;
        p.t_ms = job.started_ms + 200 * i;
        p.fix = 3;
        p.lat_deg = 51.98 + 2.0 * i / 111250.0;
        p.lon_deg = 5.66;
        p.track_deg = 0.0;
        p.speed_kmh = 36.0;
        p.sections = i < 2 ? 0xFFFFFu : 0x90001u;  // all 20, then 1, 17 and 20
        p.target_rate_lha = p.actual_rate_lha = 200.0;
        job.positions.push_back(p);
    }
    const std::string zip = dir + "/task.zip";
    sprayd::record::write_isoxml(job, sprayd::record::as_applied(job), zip);
    std::string out, err;
    ASSERT_EQ(sprayd::test::run_command({"env", "NODE_PATH=" + modules, node,
                                         SPRAYD_SOURCE_DIR "/tests/isoxml_reader.js", zip},
                                        &out, &err, dir),
              0)
        << err;
    const json got = json::parse(out);
    ASSERT_EQ(got["products"].size(), 2u);
    EXPECT_EQ(got["products"][1]["designator"], "water");
    EXPECT_EQ(got["products"][1]["ddi"], "0001");
    EXPECT_EQ(got["products"][1]["value"], 1500000);  // 150 l/ha
    EXPECT_EQ(got["comments"], json::array({"wind from the west"}));
    int sections = 0;
    for (const auto& e : got["device"]["elements"])
        sections += e["type"] == "4" ? 1 : 0;
    EXPECT_EQ(sections, 20);
    const json& tl = got["timelogs"][0];
    EXPECT_TRUE(tl["parsing_errors"].empty()) << tl["parsing_errors"];
    ASSERT_EQ(tl["records"].size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
        const json& v = tl["records"][i]["values"];
        const bool all = i < 2;
        EXPECT_EQ(static_cast<std::uint32_t>(v["00A1_DET-2"].get<std::int32_t>()),
                  all ? 0x55555555u : 0x00000001u)
            << i;
        EXPECT_EQ(static_cast<std::uint32_t>(v["00A2_DET-2"].get<std::int32_t>()),
                  all ? 0xFFFFFF55u : 0xFFFFFF41u)
            << i;
        EXPECT_EQ(tl["plain"][i]["values"], v) << i;
    }
    std::filesystem::remove_all(dir);
}
