// Switching the boom off from a high pressure: the real daemon on the simulated sprayer, whose
// section valves shut the flow, so that the pump's whole flow goes through the regulating valve.
// The boom closes only once the valve has opened far enough (docs/CONTROL.md: switching the
// boom): no overpressure, and the pressure stays under the limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "daemon_process.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::Raw;

namespace {
bool has_alarm(const json& status, const std::string& code) {
    for (const auto& a : status.value("alarms", json::array()))
        if (a.value("code", "") == code) return true;
    return false;
}

std::string shipped_config_with(const std::string& key_line, const std::string& replacement) {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const auto at = text.find(key_line);
    if (at == std::string::npos) return "";
    text.replace(at, key_line.size(), replacement);
    return text;
}

struct OffResult {
    double peak_bar = 0.0;        // the highest reading of any frame after the switch
    bool overpressure = false;    // raised (an alarm message) or shown in the status
    int nozzles_open = -1;        // after the switch
    double pressure_bar = 0.0;    // after the switch (the 50 ms mean)
    double restart_s = -1.0;      // back in pressure mode: until within 5 % of the set-point
};

// At 3.5 bar in pressure mode with the whole boom open, switched to off; then back on.
OffResult switch_off_from(DaemonProcess& d, double bar) {
    OffResult r;
    Raw c(d.socket());
    EXPECT_TRUE(c.ok);
    (void)c.line();  // the banner
    auto ok = [&c](const std::string& req) {
        const json rep = c.reply(req + "\n");
        EXPECT_TRUE(rep.value("ok", false)) << req << " -> " << rep.dump();
    };
    ok(R"({"class":"set_section","section":"all","on":true})");
    ok(R"({"class":"set_pressure","bar":)" + std::to_string(bar) + "}");
    ok(R"({"class":"set_mode","mode":"pressure"})");
    auto settled = [&](std::chrono::milliseconds timeout) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto end = t0 + timeout;
        int in_band = 0;
        while (std::chrono::steady_clock::now() < end) {
            const json st = c.reply("{\"class\":\"status\"}\n");
            const double p = st.value("pressure_bar", 0.0);
            in_band = std::abs(p - bar) < 0.05 * bar ? in_band + 1 : 0;
            if (in_band >= 5)  // 0.25 s in the band
                return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                           .count();
            std::this_thread::sleep_for(50ms);
        }
        return -1.0;
    };
    EXPECT_GE(settled(20s), 0.0) << "the boom did not reach " << bar << " bar";
    std::this_thread::sleep_for(1s);
    const json before = c.reply("{\"class\":\"status\"}\n");
    EXPECT_EQ(before.value("nozzles_open", 0), 48) << before.dump();
    EXPECT_FALSE(has_alarm(before, "overpressure")) << before.dump();

    const json w = c.reply("{\"class\":\"watch\",\"hz\":100}\n");
    EXPECT_TRUE(w.value("enabled", false)) << w.dump();
    c.send("{\"class\":\"set_mode\",\"mode\":\"off\",\"id\":\"off\"}\n");
    // Every frame for 3 s: the reading of its period (the frames come every 10 ms).
    const auto end = std::chrono::steady_clock::now() + 3s;
    while (std::chrono::steady_clock::now() < end) {
        const std::string l = c.line(500);
        if (l.empty()) continue;
        const json m = json::parse(l, nullptr, false);
        if (m.is_discarded()) continue;
        const std::string cls = m.value("class", "");
        if (cls == "sample" && m.value("mode", "") == "off")
            r.peak_bar = std::max(r.peak_bar, m.value("pressure_raw_bar", 0.0));
        if (cls == "alarm" && m.value("code", "") == "overpressure") r.overpressure = true;
        if (cls == "set_mode") {
            EXPECT_TRUE(m.value("ok", false)) << l;
        }
    }
    c.send("{\"class\":\"watch\",\"hz\":0}\n");
    std::this_thread::sleep_for(100ms);
    c.buf.clear();
    while (!c.line(100).empty()) {
    }
    const json after = c.reply("{\"class\":\"status\"}\n");
    r.overpressure = r.overpressure || has_alarm(after, "overpressure");
    r.nozzles_open = after.value("nozzles_open", -1);
    r.pressure_bar = after.value("pressure_bar", 0.0);
    EXPECT_EQ(after.value("mode", ""), "off") << after.dump();
    // Back on: the valve was left where the boom restarts quickly.
    ok(R"({"class":"set_mode","mode":"pressure"})");
    r.restart_s = settled(10s);
    return r;
}
}  // namespace

TEST(BoomSwitchE2E, OffFromThreePointFiveBarClosesTheBoomWithoutOverpressure) {
    DaemonProcess d;
    const OffResult r = switch_off_from(d, 3.5);
    EXPECT_FALSE(r.overpressure) << "peak " << r.peak_bar << " bar";
    EXPECT_GT(r.peak_bar, 3.0);  // frames came and the closed boom was read
    EXPECT_LT(r.peak_bar, 6.5);
    EXPECT_EQ(r.nozzles_open, 0);
    EXPECT_LT(r.pressure_bar, 6.5);
    // Restarting from where off left the valve: within 5 % of the set-point in under 3 s.
    EXPECT_GE(r.restart_s, 0.0);
    EXPECT_LT(r.restart_s, 3.0);
    RecordProperty("peak_bar", std::to_string(r.peak_bar));
    RecordProperty("restart_s", std::to_string(r.restart_s));
    std::printf("off from 3.5 bar: peak %.3f bar, closed boom %.3f bar, back within 5 %% in %.2f s\n",
                r.peak_bar, r.pressure_bar, r.restart_s);
}

// The same switch with the strategy off (the boom closes at once): the physics the test stands
// on, so that the test above cannot pass on a sprayer that would not have overpressured anyway.
TEST(BoomSwitchE2E, WithTheSectionsSwitchingAtOnceTheSameSwitchPassesTheLimit) {
    const std::string cfg =
        shipped_config_with("switch_limit_bar = 6.0", "switch_limit_bar = 0.0");
    ASSERT_FALSE(cfg.empty()) << "etc/sprayd.toml has no 'switch_limit_bar = 6.0'";
    DaemonProcess d(cfg);
    const OffResult r = switch_off_from(d, 3.5);
    EXPECT_TRUE(r.overpressure) << "peak " << r.peak_bar << " bar";
    EXPECT_GT(r.peak_bar, 6.5);
    std::printf("off from 3.5 bar, sections at once: peak %.3f bar\n", r.peak_bar);
}
