// A safety alarm latches until the operator acknowledges it, as a sprayer console's does: the
// real daemon on the simulated sprayer, overpressure made in manual mode as an operator would
// make it (jogging the return valve closed with the sections shut).
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "client.hpp"
#include "daemon_process.hpp"
#include "sprayctl_run.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::sprayctl;
using sprayd::tui::Client;

namespace {
// The status's entry for alarm `code`, or null.
json alarm_in(const json& status, const std::string& code) {
    for (const auto& a : status.value("alarms", json::array()))
        if (a.value("code", "") == code) return a;
    return nullptr;
}

// Polls the status until `pred` holds (up to `timeout`); returns the last status.
template <class Pred>
json status_when(Client& c, Pred pred, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    json st;
    do {
        st = c.request({{"class", "status"}});
        if (pred(st)) return st;
        std::this_thread::sleep_for(20ms);
    } while (std::chrono::steady_clock::now() < end);
    return st;
}
}  // namespace

TEST(FieldAlarms, OverpressureInManualModeLatchesUntilAcknowledged) {
    DaemonProcess d;
    Client c(d.socket());
    ASSERT_TRUE(c.request({{"class", "set_mode"}, {"mode", "manual"}}).value("ok", false));
    ASSERT_TRUE(c.request({{"class", "jog"}, {"direction", "close"}, {"ms", 5000}})
                    .value("ok", false));
    const json raised =
        status_when(c, [](const json& s) { return !alarm_in(s, "overpressure").is_null(); }, 8s);
    ASSERT_FALSE(alarm_in(raised, "overpressure").is_null()) << raised.dump();
    // The protection drives the valve open; the pressure falls under the clearing threshold
    // (6 bar for 0.1 s) and the condition is gone: the alarm stays, no longer active.
    const json gone = status_when(
        c,
        [](const json& s) {
            const json a = alarm_in(s, "overpressure");
            return !a.is_null() && !a.value("active", true);
        },
        8s);
    const json latched = alarm_in(gone, "overpressure");
    ASSERT_FALSE(latched.is_null()) << "the alarm went without an ack: " << gone.dump();
    ASSERT_FALSE(latched.value("active", true)) << gone.dump();
    EXPECT_LT(gone.value("pressure_bar", 99.0), 6.0);
    std::this_thread::sleep_for(1500ms);  // the banner lost it within a second
    const json later = c.request({{"class", "status"}});
    EXPECT_FALSE(alarm_in(later, "overpressure").is_null()) << later.dump();
    EXPECT_EQ(later.value("mode", ""), "manual");
    // A script sees it latched in sprayctl's status and acknowledges it with sprayctl.
    const CliRun status = sprayctl(d, {"status"});
    EXPECT_NE(status.out.find("its condition has gone: sprayctl ack clears it"), std::string::npos)
        << status.out;
    const CliRun ack = sprayctl(d, {"ack"});
    EXPECT_EQ(ack.rc, 0) << ack.err;
    EXPECT_EQ(ack.out, "cleared: overpressure\n") << ack.err;
    const json after =
        status_when(c, [](const json& s) { return alarm_in(s, "overpressure").is_null(); }, 2s);
    EXPECT_TRUE(alarm_in(after, "overpressure").is_null()) << after.dump();
    const CliRun again = sprayctl(d, {"ack"});
    EXPECT_EQ(again.out, "no safety alarm to acknowledge\n") << again.err;
    const CliRun as_json = sprayctl(d, {"--json", "ack"});
    ASSERT_EQ(as_json.rc, 0) << as_json.err;
    const json reply = json::parse(as_json.out);
    EXPECT_TRUE(reply.value("ok", false)) << as_json.out;
    EXPECT_EQ(reply["cleared"], json::array()) << as_json.out;
}
