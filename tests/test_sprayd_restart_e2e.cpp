// End to end: the real sprayd on the simulated sprayer, stopped after the operator set 3.5 bar
// and started again on the same history, which restores that set-point. Before, the simulated
// sprayer started with the valve at the restored set-point's angle and the boom closed, which
// dead-heads it at 7 bar: overpressure within 5 ms of the start. Neither the start nor the
// first moves once the boom opens in pressure mode may trip it.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::tui::Client;

namespace {
bool overpressure_shown(const json& status) {
    for (const auto& a : status["alarms"])
        if (a["code"] == "overpressure") return true;  // active or latched
    return false;
}
}  // namespace

TEST(SpraydRestartE2E, RestoredSetpointTripsNoOverpressure) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    {
        DaemonProcess first("", {}, {}, db);
        Client c(first.socket());
        ASSERT_EQ(c.request({{"class", "set_pressure"}, {"bar", 3.5}})["ok"], true);
        ASSERT_EQ(first.stop(SIGTERM), 0) << first.log();
    }
    DaemonProcess d("", {}, {}, db);
    Client c(d.socket());
    json st = c.request({{"class", "status"}});
    EXPECT_NEAR(st["setpoint_bar"].get<double>(), 3.5, 1e-9) << d.log();
    bool over = overpressure_shown(st);
    // In off (the boom closed) for a second, then the boom opens in pressure mode.
    for (int i = 0; i < 10 && !over; ++i) {
        std::this_thread::sleep_for(100ms);
        over = overpressure_shown(c.request({{"class", "status"}}));
    }
    EXPECT_FALSE(over) << "in off, the boom closed: " << d.log();
    ASSERT_EQ(c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_mode"}, {"mode", "pressure"}})["ok"], true);
    int inside = 0;  // polls in a row within 2 % of the set-point
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < 8s && inside < 10) {
        std::this_thread::sleep_for(100ms);
        st = c.request({{"class", "status"}});
        over = over || overpressure_shown(st);
        const double bar = st["pressure_bar"].get<double>();
        inside = std::abs(bar - 3.5) <= 0.02 * 3.5 ? inside + 1 : 0;
    }
    EXPECT_FALSE(over) << d.log();
    EXPECT_EQ(d.log().find("alarm overpressure"), std::string::npos) << d.log();
    EXPECT_GE(inside, 10) << st["pressure_bar"] << " bar against 3.5";
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}
