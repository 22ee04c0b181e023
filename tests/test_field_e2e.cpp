// End to end, as an operator and a script meet sprayd on the first day: the real daemon on the
// simulated sprayer, talked to through the real socket and through sprayctl as a user runs it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <regex>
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

bool ok(Client& c, const json& req) {
    return c.request(req).value("ok", false);
}

// The status once the control loop has applied what was sent (the next sample after ~50 ms).
json settled_status(Client& c) {
    std::this_thread::sleep_for(100ms);
    return c.request({{"class", "status"}});
}

}  // namespace

TEST(FieldE2E, SetPointTypedInRateModeIsRefusedAndNotRecorded) {
    DaemonProcess d;
    Client c(d.socket());
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "rate"}}));
    const json r = c.request({{"class", "set_pressure"}, {"bar", 3.5}});
    EXPECT_EQ(r.value("code", ""), "wrong_mode") << r.dump();
    EXPECT_NE(r.value("message", "").find("change the target rate instead, or switch to pressure "
                                          "mode first"),
              std::string::npos);
    EXPECT_NE(settled_status(c).value("pressure_setpoint_bar", 0.0), 3.5);
    // sprayctl: the same refusal, exit 1; with --json the error object on stdout.
    const CliRun text = sprayctl(d, {"set", "pressure", "3,5"});
    EXPECT_EQ(text.rc, 1);
    EXPECT_NE(text.err.find("wrong_mode: in rate mode the pressure follows the speed"),
              std::string::npos)
        << text.err;
    const CliRun as_json = sprayctl(d, {"--json", "set", "pressure", "3.5"});
    EXPECT_EQ(as_json.rc, 1);
    const json obj = json::parse(as_json.out, nullptr, false);
    ASSERT_TRUE(obj.is_object()) << as_json.out;
    EXPECT_EQ(obj.value("class", ""), "error");
    EXPECT_EQ(obj.value("code", ""), "wrong_mode");
    // In pressure mode the same number, with a decimal comma, is applied.
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "pressure"}}));
    const CliRun comma = sprayctl(d, {"set", "pressure", "3,5"});
    EXPECT_EQ(comma.rc, 0) << comma.err;
    EXPECT_EQ(settled_status(c).value("pressure_setpoint_bar", 0.0), 3.5);
}

TEST(FieldE2E, ANudgeAndItsOppositeCancel) {
    DaemonProcess d;
    Client c(d.socket());
    ASSERT_TRUE(ok(c, {{"class", "set_rate"}, {"lha", 200}}));
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "rate"}}));
    auto nudge = [&](const char* dir, const char* field) {
        return c.request({{"class", "nudge"}, {"direction", dir}})[field].get<double>();
    };
    EXPECT_DOUBLE_EQ(nudge("up", "target_rate_lha"), 220.0);
    EXPECT_DOUBLE_EQ(nudge("down", "target_rate_lha"), 200.0);
    EXPECT_DOUBLE_EQ(nudge("down", "target_rate_lha"), 181.8);
    EXPECT_DOUBLE_EQ(nudge("up", "target_rate_lha"), 200.0);
    // Where the limit clips a nudge, its opposite still goes back.
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "pressure"}}));
    ASSERT_TRUE(ok(c, {{"class", "set_pressure"}, {"bar", 4.8}}));
    EXPECT_DOUBLE_EQ(nudge("up", "setpoint_bar"), 5.0);
    EXPECT_DOUBLE_EQ(nudge("down", "setpoint_bar"), 4.8);
}

TEST(FieldE2E, StatusGivesTheLimitsAndWhatTheSectionValvesDo) {
    DaemonProcess d;
    Client c(d.socket());
    ASSERT_TRUE(ok(c, {{"class", "set_section"}, {"section", "all"}, {"on", true}}));
    json st = settled_status(c);
    EXPECT_EQ(st["limits"]["setpoint_bar"], (json{{"min", 1.0}, {"max", 5.0}}));
    EXPECT_EQ(st["limits"]["rate_lha"], (json{{"min", 1.0}, {"max", 2000.0}}));
    // Off: asked for, closed.
    EXPECT_EQ(st["sections"], json(std::vector<bool>(6, true)));
    EXPECT_EQ(st["sections_open"], json(std::vector<bool>(6, false)));
    EXPECT_EQ(st["nozzles_open"], 0);
    // Rate mode standing still: the boom is closed, and no nozzle is counted open.
    ASSERT_TRUE(ok(c, {{"class", "set_speed"}, {"kmh", 0.0}}));
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "rate"}}));
    st = settled_status(c);
    EXPECT_EQ(st["sections_open"], json(std::vector<bool>(6, false))) << st.dump();
    EXPECT_EQ(st["nozzles_open"], 0);
    ASSERT_TRUE(ok(c, {{"class", "set_mode"}, {"mode", "pressure"}}));
    st = settled_status(c);
    EXPECT_EQ(st["sections_open"], json(std::vector<bool>(6, true)));
    EXPECT_EQ(st["nozzles_open"], 48);
}

TEST(FieldE2E, JobStartWhileOneRunsIsRefusedNamingItUnlessSwitch) {
    DaemonProcess d;
    const CliRun first = sprayctl(d, {"job", "start", "North", "field"});
    ASSERT_EQ(first.rc, 0) << first.err;
    const CliRun second = sprayctl(d, {"job", "start", "South"});
    EXPECT_EQ(second.rc, 1);
    EXPECT_NE(second.err.find("the job \"North field\" is running"), std::string::npos)
        << second.err;
    EXPECT_NE(second.err.find("--switch"), std::string::npos);
    EXPECT_EQ(second.err.find("\"switch\""), std::string::npos);
    // When it started, in local time with the zone, as a person reads it.
    EXPECT_TRUE(std::regex_search(
        second.err, std::regex(R"(\(started \d{4}-\d\d-\d\d \d\d:\d\d:\d\d [+-]\d\d:\d\d\))")))
        << second.err;
    const CliRun still = sprayctl(d, {"--json", "job"});
    EXPECT_NE(still.out.find("North field"), std::string::npos);
    const CliRun switched = sprayctl(d, {"job", "start", "South", "--switch"});
    EXPECT_EQ(switched.rc, 0) << switched.err;
    EXPECT_NE(sprayctl(d, {"--json", "job"}).out.find("\"South\""), std::string::npos);
}

TEST(FieldE2E, RefusalsNameTheFlagsAndWordsTheUserTyped) {
    DaemonProcess d;
    const CliRun gains = sprayctl(d, {"gains", "E=7"});
    EXPECT_EQ(gains.rc, 1);
    EXPECT_NE(gains.err.find("add --force"), std::string::npos) << gains.err;
    EXPECT_EQ(gains.err.find("\"force\""), std::string::npos);
    const CliRun section = sprayctl(d, {"section", "0", "on"});
    EXPECT_EQ(section.rc, 1);
    EXPECT_NE(section.err.find("section 0 is outside the allowed range 1 to 6"), std::string::npos)
        << section.err;
    EXPECT_EQ(section.err.find("(section number)"), std::string::npos);
    const CliRun pressure = sprayctl(d, {"set", "pressure", "9"});
    EXPECT_NE(pressure.err.find("pressure 9 bar is outside the allowed range 1 to 5 bar"),
              std::string::npos)
        << pressure.err;
    const CliRun typo = sprayctl(d, {"staus"});
    EXPECT_EQ(typo.rc, 2);
    EXPECT_NE(typo.err.find("did you mean \"status\"?"), std::string::npos) << typo.err;
}

TEST(FieldE2E, TimesAreReadInLocalTimeAndTakenWithAnOffset) {
    DaemonProcess d;
    ::setenv("TZ", "XYZ-1", 1);  // one hour east of UTC, as sprayctl's user would be
    const CliRun job = sprayctl(d, {"job", "start", "East"});
    const CliRun shown = sprayctl(d, {"job"});
    ::unsetenv("TZ");
    ASSERT_EQ(job.rc, 0) << job.err;
    EXPECT_NE(shown.out.find("+01:00"), std::string::npos) << shown.out;
    // The export takes the offset: the same instant as UTC gives the same rows. (The history
    // commits every 0.5 s.)
    // Half an hour ago, written as UTC and as the time one hour east: an offset ignored would
    // read half an hour ahead, after the job's event.
    std::this_thread::sleep_for(1200ms);
    auto written = [](std::time_t t, const char* zone) {
        std::tm tm{};
        gmtime_r(&t, &tm);
        char text[40];
        std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
        return std::string(text) + zone;
    };
    const std::time_t half_hour_ago = std::time(nullptr) - 1800;
    const CliRun utc =
        sprayctl(d, {"export", "--table", "events", "--from", written(half_hour_ago, "Z")});
    const CliRun east = sprayctl(
        d, {"export", "--table", "events", "--from", written(half_hour_ago + 3600, "+01:00")});
    EXPECT_EQ(east.rc, 0) << east.err;
    EXPECT_EQ(utc.out, east.out);
    EXPECT_NE(east.out.find("East"), std::string::npos) << east.out;
}

TEST(FieldE2E, WaitReturnsOnceTheDaemonAnswers) {
    DaemonProcess d;
    const CliRun up = sprayctl(d, {"wait", "--timeout", "5"});
    EXPECT_EQ(up.rc, 0) << up.err;
    const auto t0 = std::chrono::steady_clock::now();
    const int none = sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayctl", "--socket",
                                                d.dir() + "/absent.sock", "wait", "--timeout",
                                                "0.3"},
                                               nullptr, nullptr, d.dir());
    EXPECT_EQ(none, 2);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
}

TEST(FieldE2E, TheSimulatedSprayerSaysSoInStatusInSprayctlAndInTheLog) {
    DaemonProcess d;
    Client c(d.socket());
    EXPECT_EQ(c.request({{"class", "status"}})["plant"], "sim");
    const CliRun st = sprayctl(d, {"status"});
    ASSERT_EQ(st.rc, 0) << st.err;
    EXPECT_EQ(st.out.rfind("plant       SIMULATOR: the simulated sprayer, no valve is driven\n", 0),
              0u)
        << st.out;
    // The start-up line a technician reads in the journal.
    EXPECT_NE(d.log().find("serving " + d.socket() + "; plant SIMULATOR (the simulated sprayer"),
              std::string::npos)
        << d.log();
}
