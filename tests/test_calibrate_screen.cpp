// spraytop's calibration screen without a terminal or a daemon: the keys and the requests they
// make, and the screen drawn from a status.calibration, read as text.
#include <gtest/gtest.h>

#include <cstdlib>

#include "calibrate_keys.hpp"
#include "input.hpp"
#include "screen.hpp"

using nlohmann::json;
using namespace sprayd::spraytop;

namespace {

Model with_calibration(json cal) {
    Model m;
    m.have_status = true;
    m.link = Link::connected;
    m.calibration = std::move(cal);
    return m;
}

json pending_result() {
    return json::parse(R"({"km_close":2.1351,"km_close_sd":0.00284,"km_open":2.13,
        "km_open_sd":0.003,"c0_open":2.2,"c0_open_sd":0.01,
        "refused":{"delay_close_s":"no closing pulse followed another one"},
        "e_max":6.8,"suggested":{"E":1.6,"a":10,"hhat":0.23},"duration_s":81.0})");
}

}  // namespace

TEST(CalibrateScreen, StartAsksFirstThenSendsStart) {
    Ui ui;
    Model m = with_calibration({{"state", "idle"}, {"design", {{"km_deg_per_vs", 1.71}}}});
    const Now now{};
    EXPECT_TRUE(handle_key(ui, m, kCalibrateKey, now).empty());
    ASSERT_TRUE(ui.calibrate.open);
    EXPECT_TRUE(handle_key(ui, m, key::enter, now).empty()) << "Enter alone must not start it";
    EXPECT_TRUE(ui.calibrate.confirm_start);
    EXPECT_NE(render(m, ui, 80, 24).text().find("Start a calibration?"), std::string::npos);
    const auto sent = handle_key(ui, m, 'y', now);
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_EQ(sent[0], (json{{"class", "calibrate"}, {"action", "start"}}));
    // n instead of y: nothing is sent.
    Ui other;
    handle_key(other, m, kCalibrateKey, now);
    handle_key(other, m, key::enter, now);
    EXPECT_TRUE(handle_key(other, m, 'n', now).empty());
    EXPECT_FALSE(other.calibrate.confirm_start);
}

TEST(CalibrateScreen, EscAbortsARunningOneAndOtherKeysDoNothing) {
    Ui ui;
    Model m = with_calibration({{"state", "running"},
                                {"phase", "speed"},
                                {"percent", 38.2},
                                {"elapsed_s", 21.4},
                                {"measuring", "pulses at two voltages each way"},
                                {"by", "root"}});
    const Now now{};
    handle_key(ui, m, kCalibrateKey, now);
    const std::string screen = render(m, ui, 80, 24).text();
    for (const char* want :
         {"phase speed", " 38 %", "measuring: pulses at two voltages", "Esc Abort calibration"})
        EXPECT_NE(screen.find(want), std::string::npos) << want << "\n" << screen;
    EXPECT_TRUE(handle_key(ui, m, 'q', now).empty());
    EXPECT_FALSE(ui.quit) << "q must not leave a running calibration unwatched";
    const auto sent = handle_key(ui, m, key::escape, now);
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_EQ(sent[0], (json{{"class", "calibrate"}, {"action", "abort"}}));
    EXPECT_TRUE(ui.calibrate.open);
}

TEST(CalibrateScreen, AResultBesideTheDesignWithItsSdAndRefusalsIsKeptWithY) {
    ::setenv("TZ", "XYZ-1", 1);
    ::tzset();
    Ui ui;
    Model m = with_calibration({{"state", "idle"},
                                {"pending", pending_result()},
                                {"design", {{"km_deg_per_vs", 1.71}, {"delay_closing_s", 0.23}}}});
    const Now now{};
    handle_key(ui, m, kCalibrateKey, now);
    const auto lines = render(m, ui, 80, 24).lines();
    auto line_with = [&](const std::string& key) {
        for (const auto& l : lines)
            if (l.find("│ " + key + " ") != std::string::npos) return l;
        return std::string();
    };
    const std::string km = line_with("km_close");
    EXPECT_NE(km.find("2.1351"), std::string::npos) << km;
    EXPECT_NE(km.find("0.00284"), std::string::npos) << km;
    EXPECT_NE(km.find("1.71"), std::string::npos) << km;
    const std::string delay = line_with("delay_close_s");
    EXPECT_NE(delay.find("refused"), std::string::npos) << delay;
    EXPECT_NE(delay.find("0.23"), std::string::npos) << delay;
    EXPECT_NE(delay.find("no closing pulse"), std::string::npos) << delay;
    const std::string text = render(m, ui, 80, 24).text();
    EXPECT_NE(text.find("Theorem 2: E < 6.8"), std::string::npos) << text;
    EXPECT_NE(text.find("y Keep result"), std::string::npos) << text;

    const auto sent = handle_key(ui, m, 'y', now);
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_EQ(sent[0], (json{{"class", "calibrate"}, {"action", "confirm"}}));
    handle_reply(
        ui, m, sent[0],
        {{"class", "calibrate"},
         {"ok", true},
         {"stored", "/var/lib/sprayd/calibration.toml"},
         {"takes_effect", "at the next start of sprayd"},
         {"calibration",
          {{"when", "2026-12-17T12:00:00Z"}, {"by", "root"}, {"values", pending_result()}}}},
        now);
    EXPECT_FALSE(calibrate_pending(m));
    const std::string after = render(m, ui, 80, 24).text();
    EXPECT_NE(after.find("kept in /var/lib/sprayd/calibration.toml"), std::string::npos) << after;
    // In local time with the zone, as sprayctl shows it (TZ one hour east of UTC here).
    EXPECT_NE(after.find("stored 2026-12-17 13:00:00 +01:00 by root"), std::string::npos) << after;
}

TEST(CalibrateScreen, DiscardAndTheDaemonsRefusalAreShownOnTheScreen) {
    Ui ui;
    Model m = with_calibration({{"state", "idle"}, {"pending", pending_result()}});
    const Now now{};
    handle_key(ui, m, kCalibrateKey, now);
    const auto sent = handle_key(ui, m, 'd', now);
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_EQ(sent[0]["action"], "discard");
    handle_reply(ui, m, sent[0], {{"class", "calibrate"}, {"ok", true}, {"discarded", true}}, now);
    EXPECT_FALSE(calibrate_pending(m));
    handle_key(ui, m, key::enter, now);
    const auto start = handle_key(ui, m, 'y', now);
    ASSERT_EQ(start.size(), 1u);
    handle_reply(ui, m, start[0],
                 {{"class", "error"},
                  {"code", "wrong_mode"},
                  {"message", "the pressure 0.4 bar is outside [calibrate]'s 1 to 5 bar"}},
                 now);
    const std::string text = render(m, ui, 80, 24).text();
    EXPECT_NE(text.find("calibrate start refused: the pressure 0.4 bar"), std::string::npos)
        << text;
}

TEST(CalibrateScreen, TheHelpNamesTheKey) {
    Ui ui;
    Model m = with_calibration({{"state", "idle"}});
    ui.help = true;
    const std::string text = render(m, ui, 80, 24).text();
    EXPECT_NE(text.find("calibrate the valve"), std::string::npos) << text;
    ui.help = false;
    EXPECT_NE(render(m, ui, 100, 30).text().find("C Calibrate"), std::string::npos);
}
