// spraytop as an operator uses it, off-screen: keys typed ahead of sprayd's replies, a daemon
// that restarted under a running spraytop, the units of the technician's rows and the words of
// a refusal the operator answers with y or n.
#include <gtest/gtest.h>

#include <cstdlib>
#include <ctime>
#include <string>

#include "frame.hpp"
#include "input.hpp"
#include "model.hpp"
#include "screen.hpp"

using nlohmann::json;
using namespace sprayd::spraytop;

namespace {

// Lines as the daemon sends them (docs/PROTOCOL.md).
const char* kBanner =
    R"({"class":"version","plant":"sim","proto_major":1,"proto_minor":0,"release":"0.1.0","user":"root","writable":true})";
const char* kStatus =
    R"({"actual_rate_lha":199.4,"alarms":[],"area_ha":1.2345,"class":"status","clients":1,"controller":"sprayd","controllers":["sprayd","paper-smc"],"gain_bound":{"E_max":6.8295,"why":"Theorem 2, E < pi/(2 h_max) with gains.h_max_s = 0.23 s"},"gains":{"E":1.6,"a":10.0,"hhat":0.0,"ud":6.84},"limits":{"nudge_pct":10.0,"rate_lha":{"max":2000.0,"min":1.0},"sections":{"max":6,"min":1},"setpoint_bar":{"max":5.0,"min":1.0},"speed_kmh":{"max":60.0,"min":0.0}},"mode":"rate","nozzles_open":48,"plant":"sim","pressure_bar":2.9866,"pressure_raw_bar":2.9577,"pressure_setpoint_bar":3.0,"regulating":true,"rt":{"cycles":119718,"latency_us":{"max":4616.0,"p50":91.0,"p99":109.0,"p999":350.0},"overruns":6000,"period_us":1000},"sections":[true,true,true,true,true,true],"setpoint_bar":3.0,"speed_kmh":6.0,"speed_source":"sim","target_rate_lha":200.0,"time":"2026-12-13T08:12:45.558Z","uptime_s":119.718,"valve_deg_est":71.4379,"valve_deg_sim":71.4362,"voltage_v":0.0,"volume_l":245.5})";

class Walk : public ::testing::Test {
  protected:
    void SetUp() override {
        ::setenv("TZ", "UTC", 1);
        ::tzset();
        model.socket_path = "/run/sprayd/sprayd.sock";
        on_connected(model, json::parse(kBanner), at(0));
        apply_status(model, json::parse(kStatus), at(0));
        settle(1.0);
    }
    static Now at(double s) { return {1000.0 + s, 1.8e9 + s}; }
    void settle(double s) {
        model.now = at(s);
        model.clock = clock_text(model.now.epoch_s);
    }
    std::string screen(int w = 80, int h = 24) { return render(model, ui, w, h).text(); }
    std::vector<json> press(const std::string& keys) {
        std::vector<json> sent;
        for (const char c : keys)
            for (auto& r : handle_key(ui, model, c, model.now))
                sent.push_back(r);
        return sent;
    }
    static std::string row_with(const std::string& text, const std::string& needle) {
        std::size_t start = 0;
        while (start < text.size()) {
            const auto end = text.find('\n', start);
            const std::string line = text.substr(start, end - start);
            if (line.find(needle) != std::string::npos) return line;
            if (end == std::string::npos) break;
            start = end + 1;
        }
        return "";
    }

    Model model;
    Ui ui;
};

TEST_F(Walk, KeysTypedRightAfterAModeKeyActOnTheModeAskedFor) {
    // In rate mode, "p s 3 Enter" typed in one go, before sprayd answers the p: the s opens the
    // set-point, the 3 is typed into it (it toggled section 3 before), Enter sends it.
    const auto sent = press("ps3\n");
    ASSERT_EQ(sent.size(), 2u) << screen();
    EXPECT_EQ(sent[0], (json{{"class", "set_mode"}, {"mode", "pressure"}}));
    EXPECT_EQ(sent[1], (json{{"class", "set_pressure"}, {"bar", 3.0}}));
    // sprayd refuses the mode: the keys act on its mode again.
    handle_reply(ui, model, sent[0],
                 json{{"class", "error"}, {"code", "not_authorized"}, {"message", "read-only"}},
                 model.now);
    EXPECT_TRUE(press("s").empty());
    EXPECT_EQ(ui.entry, Entry::none);
    // m then an arrow, before the reply: the jog goes out.
    const auto jog = press("m");
    ASSERT_EQ(jog.size(), 1u);
    const auto moved = handle_key(ui, model, key::up, model.now);
    ASSERT_EQ(moved.size(), 1u) << screen();
    EXPECT_EQ(moved[0].value("class", ""), "jog");
    // A mode key that could not be sent leaves sprayd's mode in charge.
    handle_not_sent(ui, jog[0], "not connected", model.now.monotonic_s);
    EXPECT_TRUE(handle_key(ui, model, key::up, model.now).empty());
}

TEST_F(Walk, TheMissedPeriodsStartAnewWithARestartedDaemon) {
    json status = json::parse(kStatus);
    status["rt"]["overruns"] = 6100;
    apply_status(model, status, at(20));
    settle(20);
    EXPECT_NE(row_with(screen(), "RT").find("100 missed in 1 min"), std::string::npos) << screen();
    // sprayd restarts: its count begins again from 0.
    on_connection_failed(model, "sprayd closed the connection", at(21));
    on_connected(model, json::parse(kBanner), at(22));
    status["rt"]["overruns"] = 10;
    apply_status(model, status, at(22));
    status["rt"]["overruns"] = 12;
    apply_status(model, status, at(23));
    settle(23);
    const std::string rt = row_with(screen(), "RT");
    EXPECT_NE(rt.find("2 missed in 1 min"), std::string::npos) << rt;
    EXPECT_EQ(rt.substr(0, 30).find('-'), std::string::npos) << rt;  // left of the plot
}

TEST_F(Walk, TheGainsRowsCarryTheirUnits) {
    const std::string text = screen(120, 40);
    EXPECT_NE(row_with(text, "gains").find("hhat 0 s"), std::string::npos) << text;
    EXPECT_NE(row_with(text, "bound").find("margin 5.23 1/s"), std::string::npos) << text;
    press("?");
    EXPECT_NE(screen(120, 40).find("E and a in 1/s, hhat (its delay estimate) in s"),
              std::string::npos)
        << screen(120, 40);
}

TEST_F(Walk, WhatWasSprayedFollowsTheUnits) {
    EXPECT_NE(row_with(screen(), "sprayed").find("1.23 ha, 246 L in all"), std::string::npos)
        << screen();
    ui.units = Units(UnitSystem::us);  // 1.2345 ha, 245.5 L
    EXPECT_NE(row_with(screen(), "sprayed").find("3.05 ac, 65 US gal"), std::string::npos)
        << screen();
    ui.units = Units(UnitSystem::imperial);
    EXPECT_NE(row_with(screen(), "sprayed").find("3.05 ac, 54 UK gal"), std::string::npos)
        << screen();
}

TEST_F(Walk, AGainRefusalAsksYesOrNoWithoutTheProtocolsWords) {
    press("g");
    press("7");
    EXPECT_NE(screen(120, 40).find("E = 7 is BEYOND the bound by 0.17 1/s"), std::string::npos)
        << screen(120, 40);
    const auto sent = press("\n");
    ASSERT_EQ(sent.size(), 1u);
    handle_reply(ui, model, sent[0],
                 json{{"class", "error"},
                      {"code", "unstable_gains"},
                      {"message",
                       "E = 7 is not below 6.82955 (Theorem 2, E < pi/(2 h_max) with "
                       "gains.h_max_s = 0.23 s); send \"force\":true to apply it anyway"}},
                 model.now);
    const std::string text = screen(120, 40);
    EXPECT_NE(text.find("sprayd refused: E = 7 is not below 6.82955"), std::string::npos) << text;
    EXPECT_EQ(text.find("\"force\""), std::string::npos) << text;
    EXPECT_NE(text.find("y: yes, force it"), std::string::npos) << text;
}

}  // namespace
