// The position from a real gpsd, fed by gpsfake with an NMEA log the test writes: latitude,
// longitude, altitude, fix mode, HDOP and satellites with a fix, nothing without one; and in
// the real daemon, in status and in a job's stored positions (the rows without a fix carry
// no coordinates).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "gpsd_fake.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "position_gpsd.hpp"

using namespace sprayd;
using namespace sprayd::daemon;
using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::GpsFake;
using sprayd::test::wait_for;

namespace {
// 50 deg 50' N, 4 deg 40' E, as nmea_log writes them.
constexpr double kLat_deg = 50.0 + 50.0 / 60.0, kLon_deg = 4.0 + 40.0 / 60.0;

// `fixes` seconds of a receiver as a real one talks (GGA, GSA, GSV, RMC), 3D fix, HDOP 0.9,
// 8 satellites, at kLat_deg, kLon_deg and 20 m, at 10 km/h; then `lost` seconds without a fix.
std::string position_log(int fixes, int lost) {
    return sprayd::test::nmea_log(10.0, fixes, lost, true);
}

}  // namespace

TEST(GpsdPosition, FixModeHdopAndSatellitesOnlyWithAFix) {
    const std::string dir = test::make_temp_dir();
    // 20 s of log time with a fix, then 40 s without; 0.1 s of wall time per log second.
    GpsFake fake(dir, position_log(20, 40), 0.02, true);
    GpsdConfig c;
    c.port = std::to_string(fake.port());
    GpsdPositionSource src(c);
    src.start();
    PositionFix f;
    ASSERT_TRUE(wait_for(
        [&] {
            f = src.at({});
            return f.has_fix() && f.hdop.has_value();  // the first TPV may precede a SKY
        },
        10s))
        << "no fix with its DOP from gpsd on port " << c.port;
    EXPECT_NEAR(f.lat_deg, kLat_deg, 1e-7);
    EXPECT_NEAR(f.lon_deg, kLon_deg, 1e-7);
    ASSERT_TRUE(f.hdop.has_value());
    EXPECT_NEAR(*f.hdop, 0.9, 1e-6);
    ASSERT_TRUE(f.satellites.has_value());
    EXPECT_EQ(*f.satellites, 8);
    if (f.speed_kmh) {  // a TPV from RMC has it
        EXPECT_NEAR(*f.speed_kmh, 10.0, 0.01);
    }
    if (f.mode == 3) {  // GGA's altitude above mean sea level
        ASSERT_TRUE(f.alt_m.has_value());
        EXPECT_NEAR(*f.alt_m, 20.0, 1e-6);
    }
    const json shown = fix_json(f);
    EXPECT_EQ(shown["fix"], f.mode == 3 ? "3d" : "2d");
    // The receiver loses its fix: no position, not the last one kept.
    ASSERT_TRUE(wait_for(
        [&] {
            f = src.at({});
            return !f.has_fix();
        },
        10s));
    EXPECT_EQ(fix_json(f)["fix"], "none");
    EXPECT_FALSE(fix_json(f).contains("lat_deg"));
    src.stop();
    std::filesystem::remove_all(dir);
}

// The real daemon with [position] source = "gpsd": status shows the fix, and a job keeps
// its positions with the fix, HDOP and satellites, and the rows after the fix was lost
// without coordinates.
TEST(GpsdPosition, TheDaemonShowsAndKeepsThePosition) {
    const std::string dir = test::make_temp_dir();
    // 40 log seconds with a fix (4 s), then 60 without (6 s), once.
    GpsFake fake(dir, position_log(40, 60), 0.02, true);
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string cfg = ss.str();
    auto replace = [&](const std::string& a, const std::string& b) {
        const auto at = cfg.find(a);
        ASSERT_NE(at, std::string::npos) << a;
        cfg.replace(at, a.size(), b);
    };
    replace("source = \"auto\"", "source = \"gpsd\"");
    replace("port = 2947", "port = " + std::to_string(fake.port()));
    test::DaemonProcess d(cfg);
    tui::Client c(d.socket());
    ASSERT_EQ(c.request({{"class", "job"}, {"action", "start"}, {"name", "gps"}}).value("ok", false),
              true);
    json st;
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            // gpsd's first report with the fix can come before the one with its DOPs (SKY).
            return st.contains("position") && st["position"]["fix"] != "none" &&
                   st["position"].contains("hdop") && st["position"]["hdop"].is_number();
        },
        10s))
        << st.dump() << "\n"
        << d.log();
    const json& p = st["position"];
    EXPECT_NEAR(p["lat_deg"].get<double>(), kLat_deg, 1e-6);
    EXPECT_NEAR(p["lon_deg"].get<double>(), kLon_deg, 1e-6);
    EXPECT_EQ(p["satellites"], 8);
    EXPECT_NEAR(p["hdop"].get<double>(), 0.9, 1e-6);
    const std::string mode = p["fix"];
    // The fix goes: status says none, and no coordinates.
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return st["position"]["fix"] == "none";
        },
        15s))
        << st.dump();
    EXPECT_FALSE(st["position"].contains("lat_deg"));
    std::this_thread::sleep_for(1s);  // a few rows without a fix
    ASSERT_EQ(c.request({{"class", "job"}, {"action", "stop"}}).value("ok", false), true);
    d.stop();

    history::Db db = history::open_read_only(d.db());
    history::Stmt with(db,
                       "SELECT count(*), min(lat_deg), max(lat_deg), min(lon_deg), max(hdop), "
                       "min(satellites), min(fix), max(fix) FROM positions WHERE fix >= 2");
    ASSERT_TRUE(with.step());
    EXPECT_GE(with.int64(0), 5);  // 5 a second for the seconds with a fix
    EXPECT_NEAR(with.real(1), kLat_deg, 1e-6);
    EXPECT_NEAR(with.real(2), kLat_deg, 1e-6);
    EXPECT_NEAR(with.real(3), kLon_deg, 1e-6);
    EXPECT_NEAR(with.real(4), 0.9, 1e-6);
    EXPECT_EQ(with.int64(5), 8);
    EXPECT_EQ(with.int64(6), mode == "3d" ? 3 : 2);
    history::Stmt without(db,
                          "SELECT count(*), count(lat_deg), count(lon_deg), count(hdop) FROM "
                          "positions WHERE fix = 0");
    ASSERT_TRUE(without.step());
    EXPECT_GE(without.int64(0), 5);
    EXPECT_EQ(without.int64(1), 0);  // nothing invented
    EXPECT_EQ(without.int64(2), 0);
    EXPECT_EQ(without.int64(3), 0);
    std::filesystem::remove_all(dir);
}
