// End to end: the real sprayd in rate mode on a sprayer whose valve is not the design's (its
// dead zone 1.5 times wider), following the tractor as it slows down. The controller must get
// the boom to the new rate's pressure, not hold the old one with the motor energised.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::tui::Client;

namespace {
// The shipped configuration with the valve's friction (its dead zone, c0 and c1 of (17)) 1.5
// times the design's and the speed typed in (no scenario).
std::string config_with_wide_dead_zone() {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    text = std::regex_replace(text, std::regex("\ncoulomb_nm = 0\\.272 "), "\ncoulomb_nm = 0.408 ");
    text =
        std::regex_replace(text, std::regex("\nstiction_nm = 0\\.272 "), "\nstiction_nm = 0.408 ");
    text = std::regex_replace(text, std::regex("\norder = \\[\"sim\", \"fixed\"\\]"),
                              "\norder = [\"fixed\"]");
    return text;
}

struct Held {
    double pressure_bar = 0, setpoint_bar = 0;
    bool off_target = false;
    bool ok = false;         // within 2 % of the set-point for a whole second ...
    double reached_s = 1e9;  // ... from this long after the wait began
};

// Polls the status until the pressure has been within 2 % of the set-point for 1 s, or `limit`.
Held wait_held(Client& c, std::chrono::seconds limit) {
    Held h;
    int inside = 0;
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < limit && inside < 10) {
        std::this_thread::sleep_for(100ms);
        const json st = c.request({{"class", "status"}});
        h.pressure_bar = st["pressure_bar"].get<double>();
        h.setpoint_bar = st["setpoint_bar"].get<double>();
        for (const auto& a : st["alarms"])
            h.off_target = h.off_target || a == "off_target";
        const bool in = std::abs(h.pressure_bar - h.setpoint_bar) <= 0.02 * h.setpoint_bar;
        if (in && inside == 0)
            h.reached_s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        inside = in ? inside + 1 : 0;
    }
    h.ok = inside >= 10;
    return h;
}
}  // namespace

TEST(SpraydRateE2E, WideDeadZoneFollowsASlowDown) {
    const std::string cfg = config_with_wide_dead_zone();
    ASSERT_NE(cfg.find("coulomb_nm = 0.408"), std::string::npos);
    ASSERT_NE(cfg.find("stiction_nm = 0.408"), std::string::npos);
    ASSERT_NE(cfg.find("order = [\"fixed\"]"), std::string::npos);
    DaemonProcess d(cfg);
    Client c(d.socket());
    ASSERT_EQ(c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_rate"}, {"lha", 180}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_speed"}, {"kmh", 12}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_mode"}, {"mode", "rate"}})["ok"], true);
    // 180 L/ha at 12 km/h with 04 nozzles at 0.5 m: 3.89 bar.
    const Held fast = wait_held(c, 8s);
    EXPECT_TRUE(fast.ok) << fast.pressure_bar << " bar against " << fast.setpoint_bar;
    EXPECT_NEAR(fast.setpoint_bar, 3.89, 0.05);
    // Slowing to 7 km/h: 1.32 bar.
    ASSERT_EQ(c.request({{"class", "set_speed"}, {"kmh", 7}})["ok"], true);
    // The set-point follows through the speed filter and its rate limit.
    const auto t0 = std::chrono::steady_clock::now();
    while (std::abs(c.request({{"class", "status"}})["setpoint_bar"].get<double>() - 1.325) >
               0.03 &&
           std::chrono::steady_clock::now() - t0 < 5s)
        std::this_thread::sleep_for(50ms);
    const Held slow = wait_held(c, 8s);
    EXPECT_TRUE(slow.ok) << slow.pressure_bar << " bar against " << slow.setpoint_bar;
    // A valve that the drive does not move (the design's dead zone is too narrow for it) held
    // the old pressure here for seconds (7.4-7.9 s); today's controller gets within 2 % in
    // 2.5-2.7 s of the set-point's arrival (status polled at 10 Hz): 4 s tells the two apart
    // on a loaded machine too.
    EXPECT_LT(slow.reached_s, 4.0);
    EXPECT_NEAR(slow.setpoint_bar, 1.325, 0.05);
    EXPECT_FALSE(slow.off_target);
}
