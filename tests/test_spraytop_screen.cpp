// spraytop's screen, drawn off-screen from a model and read as text: what the operator reads at
// 80x24 and larger, what each key sends, and how refusals and lost connections look.
#include <gtest/gtest.h>

#include <algorithm>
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
    R"({"actual_rate_lha":199.4,"alarms":[],"area_ha":1.2345,"class":"status","clients":1,"controller":"sprayd","controllers":["sprayd","paper-smc"],"gain_bound":{"E_max":6.8295,"why":"Theorem 2, E < pi/(2 h_max) with gains.h_max_s = 0.23 s"},"gains":{"E":1.6,"a":10.0,"hhat":0.0,"ud":6.84},"limits":{"nudge_pct":10.0,"rate_lha":{"max":2000.0,"min":1.0},"sections":{"max":6,"min":1},"setpoint_bar":{"max":5.0,"min":1.0},"speed_kmh":{"max":60.0,"min":0.0}},"mode":"pressure","nozzles_open":48,"plant":"sim","pressure_bar":2.9866,"pressure_raw_bar":2.9577,"pressure_setpoint_bar":3.0,"regulating":true,"rt":{"cycles":119718,"latency_us":{"max":4616.0,"p50":91.0,"p99":109.0,"p999":350.0},"overruns":0,"period_us":1000},"sections":[true,true,true,true,true,true],"setpoint_bar":3.0,"speed_kmh":6.0,"speed_source":"sim","target_rate_lha":200.0,"time":"2026-12-13T08:12:45.558Z","uptime_s":119.718,"valve_deg_est":71.4379,"valve_deg_sim":71.4362,"voltage_v":0.0,"volume_l":245.5})";
const char* kTooFast =
    R"({"code":"too_fast","since":"2026-12-13T08:12:40.000Z","message":"Too fast for this rate: the nozzles are at their highest pressure. Slow down or fit larger nozzles."})";

class Screen : public ::testing::Test {
  protected:
    void SetUp() override {
        ::setenv("TZ", "UTC", 1);  // the times shown are local: make them predictable
        ::tzset();
        model.socket_path = "/run/sprayd/sprayd.sock";
        on_connected(model, json::parse(kBanner), at(0));
        apply_status(model, json::parse(kStatus), at(0));
        // 30 s of samples at 10 Hz, settling on 3 bar.
        for (int i = 0; i <= 300; ++i) {
            const double t = i * 0.1;
            json s = {{"class", "sample"},     {"t", 100.0 + t},
                      {"mode", "pressure"},    {"pressure_bar", 3.0 - std::exp(-t) * 1.0},
                      {"setpoint_bar", 3.0},   {"speed_kmh", 6.0},
                      {"valve_deg_est", 71.4}, {"voltage_v", 0.0},
                      {"sections", 63},        {"alarms", json::array()}};
            apply_message(model, s, at(t));
        }
        settle(30.0);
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
    std::vector<json> press_key(int k) { return handle_key(ui, model, k, model.now); }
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

TEST_F(Screen, EightyByTwentyFourShowsWhatTheOperatorReads) {
    const Frame f = render(model, ui, 80, 24);
    const auto lines = f.lines();
    ASSERT_EQ(lines.size(), 24u);
    for (const auto& l : lines)
        EXPECT_LE(columns(l), 80) << l;
    const std::string text = f.text();
    EXPECT_NE(lines[0].find("spraytop"), std::string::npos);
    EXPECT_NE(lines[0].find("PRESSURE"), std::string::npos);
    EXPECT_NE(lines[0].find("sprayd 0.1.0"), std::string::npos);
    EXPECT_NE(lines[1].find("no alarms"), std::string::npos);
    // The big pressure (3.00, drawn in blocks) beside its set-point.
    EXPECT_NE(row_with(text, "set-point").find("set-point"), std::string::npos);
    EXPECT_NE(row_with(text, "█▀█ █▀█").find("set-point"), std::string::npos) << text;
    EXPECT_NE(text.find("3.00 bar"), std::string::npos);
    EXPECT_NE(row_with(text, "mode").find("PRESSURE regulating"), std::string::npos);
    EXPECT_NE(row_with(text, "speed").find("6.0 km/h (sim)"), std::string::npos);
    EXPECT_NE(row_with(text, "target").find("200 L/ha target"), std::string::npos);
    EXPECT_NE(row_with(text, "actual").find("199 L/ha actual"), std::string::npos);
    EXPECT_NE(text.find("[1][2][3][4][5][6]"), std::string::npos);
    EXPECT_NE(row_with(text, "sections").find("6/6 open, 48 nozzles"), std::string::npos);
    // The job and what was sprayed come before the technician's rows (gains, latency).
    EXPECT_NE(row_with(text, "job").find("none (j starts one)"), std::string::npos) << text;
    EXPECT_NE(row_with(text, "sprayed").find("1.23 ha, 246 L in all"), std::string::npos);
    EXPECT_NE(row_with(text, "valve").find("71.4°  motor +0.00 V"), std::string::npos)
        << text;
    EXPECT_NE(row_with(text, "control").find("sprayd"), std::string::npos);
    EXPECT_NE(row_with(text, "RT").find("ok, p99 109 µs"), std::string::npos);
    EXPECT_NE(text.find("60 s (v)"), std::string::npos);
    EXPECT_NE(text.find("-60 s"), std::string::npos);
    EXPECT_NE(text.find("recent events"), std::string::npos);
    EXPECT_NE(text.find("connected to sprayd"), std::string::npos);
    EXPECT_NE(lines[23].find("? Help"), std::string::npos);
    EXPECT_NE(lines[23].find("q Quit"), std::string::npos);
}

// The bottom line's words, split at the spaces.
std::vector<std::string> key_bar_words(const Frame& f) {
    const std::string line = f.lines().back();
    std::vector<std::string> words;
    std::size_t start = 0;
    while (start < line.size()) {
        const auto end = line.find(' ', start);
        if (end != start) words.push_back(line.substr(start, end - start));
        if (end == std::string::npos) break;
        start = end + 1;
    }
    return words;
}

bool has_word(const std::vector<std::string>& words, const std::string& w) {
    return std::find(words.begin(), words.end(), w) != words.end();
}

TEST_F(Screen, KeyBarNamesEveryKeyAtEightyColumnsAndTheWordsWhereThereIsRoom) {
    const std::vector<std::string> every = {"?", "p/r/m/o", "s", "t", "+-", "1-9/a/n", "j",
                                            "g", "C", "f", "v", "u", "q"};
    for (const int width : {80, 90, 100, 120, 200}) {
        const Frame f = render(model, ui, width, 24);
        const auto words = key_bar_words(f);
        EXPECT_LE(columns(f.lines().back()), width);
        for (const auto& k : every)
            EXPECT_TRUE(has_word(words, k)) << "key " << k << " missing at " << width << ":\n"
                                            << f.lines().back();
    }
    // At 80 the words of the keys an operator reaches for first stay.
    const std::string at80 = render(model, ui, 80, 24).lines().back();
    for (const char* w : {"? Help", "p/r/m/o Mode", "C Calib", "f Field", "g Gains", "q Quit"})
        EXPECT_NE(at80.find(w), std::string::npos) << w << " at 80:\n" << at80;
    // With room, every key's full words.
    const std::string wide = render(model, ui, 200, 24).lines().back();
    for (const char* w : {"? Help", "s Set", "t Rate", "+- Nudge", "1-9/a/n Sections", "j Job",
                          "g Gains", "C Calibrate", "f Field", "v Span", "u Units", "q Quit"})
        EXPECT_NE(wide.find(w), std::string::npos) << w << " at 200:\n" << wide;
    EXPECT_NE(render(model, ui, 100, 24).lines().back().find("C Calibrate"), std::string::npos);
    // An alarm adds Space, manual mode the arrows: still every key at 80.
    json status = json::parse(kStatus);
    status["alarms"] = json::array({json::parse(kTooFast)});
    status["mode"] = "manual";
    apply_status(model, status, at(31));
    settle(31);
    model.mode = "manual";
    const Frame f = render(model, ui, 80, 24);
    const auto words = key_bar_words(f);
    EXPECT_LE(columns(f.lines().back()), 80);
    for (const char* k : {"?", "p/r/m/o", "s", "t", "↑↓", "1-9/a/n", "j", "g", "C", "f", "Space",
                          "v", "u", "q"})
        EXPECT_TRUE(has_word(words, k)) << "key " << k << " missing:\n" << f.lines().back();
}

TEST_F(Screen, PlotDrawsPressureSolidAndSetPointDottedOnABarScale) {
    const Frame f = render(model, ui, 80, 24);
    int pressure_cells = 0, setpoint_cells = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            const Cell& c = f.at(x, y);
            if (c.glyph < 0x2801 || c.glyph > 0x28FF) continue;
            if (c.role == Role::pressure) ++pressure_cells;
            if (c.role == Role::setpoint) ++setpoint_cells;
        }
    EXPECT_GT(pressure_cells, 20);  // half the plot's width holds 30 s of samples
    EXPECT_GT(setpoint_cells, 0);
    const std::string text = f.text();
    EXPECT_NE(row_with(text, "4┤").find("│"), std::string::npos) << text;  // 0..4 bar for 3 bar
    EXPECT_NE(text.find("0┤"), std::string::npos);
    // The newest column is at the right edge, at 3 bar: on the row of the "3" tick or next to it.
    ui.span = Span::ten_seconds;
    const std::string ten = screen();
    EXPECT_NE(ten.find("10 s (v)"), std::string::npos);
    EXPECT_NE(ten.find("-10 s"), std::string::npos);
}

TEST_F(Screen, BelowEightyByTwentyFourSaysTheTerminalIsTooSmall) {
    const std::string text = screen(79, 24);
    EXPECT_NE(text.find("terminal too small"), std::string::npos);
    EXPECT_NE(text.find("79x24; spraytop needs at least 80x24"), std::string::npos);
    EXPECT_NE(screen(80, 23).find("terminal too small"), std::string::npos);
    EXPECT_EQ(screen(80, 24).find("terminal too small"), std::string::npos);
}

TEST_F(Screen, TwoHundredBySixtyUsesTheRoom) {
    const Frame f = render(model, ui, 200, 60);
    const std::string text = f.text();
    ASSERT_EQ(f.lines().size(), 60u);
    EXPECT_NE(text.find("simulated sprayer"), std::string::npos);
    EXPECT_NE(row_with(text, "sprayed").find("1.23 ha, 246 L"), std::string::npos);
    EXPECT_NE(row_with(text, "sim ").find("valve at 71.4°"), std::string::npos);
    EXPECT_NE(row_with(text, "RT ").find("ok, p99 109 µs, max 4.6 ms"), std::string::npos) << text;
    EXPECT_NE(row_with(text, "gains").find("E 1.6  a 10  hhat 0"), std::string::npos);
    EXPECT_NE(row_with(text, "bound").find("E < 6.83 margin 5.23"), std::string::npos);
    EXPECT_NE(row_with(text, "latency").find("p50 91 µs p99.9 350 µs"),
              std::string::npos)
        << text;
    // The big digits grow with the terminal: taller than the 3 rows of 80x24.
    int digit_rows = 0;
    for (const auto& line : f.lines())
        if (line.find("███") != std::string::npos) ++digit_rows;
    EXPECT_GE(digit_rows, 5) << text;
    EXPECT_NE(row_with(text, "set-point 3.00 bar").find("bar"), std::string::npos) << text;
    EXPECT_NE(text.find("v Span"), std::string::npos);
    // The plot is taller: more tick rows than at 80x24.
    int braille_rows = 0;
    for (const auto& line : f.lines())
        if (line.find("┤") != std::string::npos) ++braille_rows;
    EXPECT_GE(braille_rows, 5);
}

TEST_F(Screen, UsAndImperialUnitsShowPsiMphAndTheirGallonsPerAcre) {
    ui.units = Units(UnitSystem::imperial);
    // 200 L/ha in imperial (UK) gallons of 4.54609 L per acre.
    EXPECT_NE(row_with(screen(), "target").find("17.8 UK gal/ac target"), std::string::npos);
    EXPECT_EQ(press("u").size(), 0u);  // imperial -> metric -> us
    EXPECT_NE(screen().find("units metric"), std::string::npos);
    press("u");
    EXPECT_EQ(ui.units.system(), UnitSystem::us);
    const std::string text = screen();
    EXPECT_NE(text.find("43.5 psi"), std::string::npos);  // 3 bar
    EXPECT_NE(row_with(text, "speed").find("3.7 mph"), std::string::npos);
    EXPECT_NE(row_with(text, "target").find("21.4 US gal/ac target"), std::string::npos);
    EXPECT_NE(text.find("  psi "), std::string::npos);  // the plot's scale
    // Typed in psi, sent in bar.
    const auto sent = press("s45\n");
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_NEAR(sent[0]["bar"].get<double>(), 45.0 / 14.503773773, 1e-4);
}

TEST_F(Screen, AlarmBannerExplainsAndAcknowledges) {
    json status = json::parse(kStatus);
    status["alarms"] = json::array({json::parse(kTooFast)});
    apply_status(model, status, at(31));
    settle(31);
    EXPECT_TRUE(model.new_alarm);  // spraytop rings the bell once
    std::string text = screen();
    EXPECT_NE(text.find("ALARM too_fast: Too fast for this rate: the nozzles are at their"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("Slow down or fit larger nozzles."), std::string::npos);
    EXPECT_NE(text.find("Space acknowledges"), std::string::npos);
    EXPECT_NE(screen(200, 60).find("Space Ack"), std::string::npos);
    EXPECT_NE(text.find("alarm too_fast raised"), std::string::npos);  // in the events
    press(" ");
    text = screen();
    EXPECT_NE(text.find("alarm (acknowledged) too_fast"), std::string::npos);
    // Cleared, and raised again: not acknowledged any more.
    apply_alarm(model, json{{"class", "alarm"}, {"code", "too_fast"}, {"state", "cleared"}},
                at(32));
    EXPECT_NE(screen().find("no alarms"), std::string::npos);
    apply_alarm(model,
                json{{"class", "alarm"},
                     {"code", "too_fast"},
                     {"state", "raised"},
                     {"message", "Too fast."},
                     {"time", "2026-12-13T08:13:00.000Z"}},
                at(33));
    text = screen();
    EXPECT_NE(text.find("ALARM too_fast: Too fast. Since 08:13:00."), std::string::npos) << text;
}

TEST_F(Screen, DisconnectedShowsRetryingAndNoStaleValues) {
    on_connection_failed(model, "sprayd closed the connection", at(31));
    on_connection_failed(model, "cannot connect to /run/sprayd/sprayd.sock: No such file", at(32));
    settle(32);
    const std::string text = screen();
    EXPECT_NE(text.find("DISCONNECTED from sprayd, retrying every second (attempt 2): cannot"),
              std::string::npos)
        << text;
    EXPECT_NE(row_with(text, "speed").find("--"), std::string::npos);
    EXPECT_EQ(text.find("3.00 bar"), std::string::npos);  // no old set-point shown as if live
    EXPECT_NE(text.find("lost the connection to sprayd"), std::string::npos);
    // A write while away says why it was not sent.
    handle_not_sent(ui, json{{"class", "set_mode"}, {"mode", "rate"}}, "not connected",
                    model.now.monotonic_s);
    EXPECT_NE(screen().find("mode rate not sent: not connected"), std::string::npos);
    // Back: the values return and the event says so.
    on_connected(model, json::parse(kBanner), at(33));
    apply_status(model, json::parse(kStatus), at(33));
    settle(33);
    const std::string back = screen();
    EXPECT_NE(back.find("reconnected to sprayd"), std::string::npos);
    EXPECT_NE(back.find("no alarms"), std::string::npos);
    EXPECT_NE(row_with(back, "speed").find("6.0 km/h"), std::string::npos);
}

TEST_F(Screen, ReadOnlyBadgeFromTheBannerAndFromARefusal) {
    EXPECT_EQ(screen().find("READ-ONLY"), std::string::npos);
    const json request = press("o").at(0);
    handle_reply(ui, model, request,
                 json{{"class", "error"},
                      {"code", "not_authorized"},
                      {"message",
                       "user nobody may only read; \"set_mode\" needs root or "
                       "membership of group sprayd"}},
                 model.now);
    const std::string text = screen();
    EXPECT_NE(text.find("READ-ONLY"), std::string::npos);
    EXPECT_NE(text.find("mode off refused: user nobody may only read"), std::string::npos);
    json banner = json::parse(kBanner);
    banner["writable"] = false;
    on_connected(model, banner, at(31));
    EXPECT_NE(screen().find("READ-ONLY"), std::string::npos);
}

TEST_F(Screen, ModeKeysSetPointAndRateAreSentAsTheProtocolSays) {
    EXPECT_EQ(press("p").at(0), (json{{"class", "set_mode"}, {"mode", "pressure"}}));
    EXPECT_EQ(press("r").at(0), (json{{"class", "set_mode"}, {"mode", "rate"}}));
    EXPECT_EQ(press("m").at(0), (json{{"class", "set_mode"}, {"mode", "manual"}}));
    EXPECT_EQ(press("o").at(0), (json{{"class", "set_mode"}, {"mode", "off"}}));
    EXPECT_TRUE(press("s2,5").empty());  // typing sends nothing yet
    // The range is the daemon's, from its status.
    EXPECT_NE(screen().find("set-point in bar (1.00 to 5.00): 2.5_"), std::string::npos);
    EXPECT_EQ(press("\n").at(0), (json{{"class", "set_pressure"}, {"bar", 2.5}}));
    EXPECT_EQ(press("t180\n").at(0), (json{{"class", "set_rate"}, {"lha", 180.0}}));
    EXPECT_EQ(press("+").at(0), (json{{"class", "nudge"}, {"direction", "up"}}));
    EXPECT_EQ(press("-").at(0), (json{{"class", "nudge"}, {"direction", "down"}}));
    // The reply is what the screen then shows.
    handle_reply(ui, model, json{{"class", "set_pressure"}, {"bar", 2.5}},
                 json{{"class", "set_pressure"}, {"ok", true}, {"setpoint_bar", 2.5}}, model.now);
    EXPECT_NE(screen().find("set-point 2.50 bar"), std::string::npos);
    EXPECT_NE(screen().find("set-point 3.00 → 2.50 bar"), std::string::npos);  // an event
}

TEST_F(Screen, TypedValuesAreCheckedBeforeSending) {
    // The range is not spraytop's to check: the daemon refuses, in the words sprayctl shows.
    EXPECT_EQ(press("s9\n").at(0), (json{{"class", "set_pressure"}, {"bar", 9.0}}));
    EXPECT_TRUE(press("s\n").empty());
    EXPECT_NE(screen().find("nothing typed: nothing sent"), std::string::npos);
    EXPECT_TRUE(press("s1..2\n").empty());
    EXPECT_NE(screen().find("\"1..2\" is not a number"), std::string::npos);
    EXPECT_TRUE(press("sx").empty());
    EXPECT_NE(screen().find("type a number (digits and a point)"), std::string::npos);
    press_key(key::escape);
    EXPECT_NE(screen().find("set-point unchanged"), std::string::npos);
    EXPECT_EQ(press("t5000\n").at(0), (json{{"class", "set_rate"}, {"lha", 5000.0}}));
    // The daemon's own refusal, readable.
    const json request = press("s6\n").at(0);
    handle_reply(ui, model, request,
                 json{{"class", "error"},
                      {"code", "out_of_range"},
                      {"message",
                       "bar = 6 bar is outside the allowed range 1 to 5 bar (the "
                       "nozzles' range: regulation.min_bar to regulation.max_bar)"}},
                 model.now);
    const std::string text = screen();
    EXPECT_NE(text.find("set-point 6.00 bar refused: pressure 6 bar is outside the allowed range"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("regulation.max_bar)"), std::string::npos);  // wrapped, not cut
}

TEST_F(Screen, SectionsToggleAndAllOnOff) {
    EXPECT_EQ(press("3").at(0), (json{{"class", "set_section"}, {"section", 3}, {"on", false}}));
    handle_reply(ui, model, json{{"class", "set_section"}, {"section", 3}, {"on", false}},
                 json{{"class", "set_section"},
                      {"ok", true},
                      {"sections", {true, true, false, true, true, true}}},
                 model.now);
    EXPECT_NE(screen().find("[1][2] 3 [4][5][6]"), std::string::npos);
    EXPECT_NE(screen().find("section 3 off; open: 1-2 4-6"), std::string::npos);
    EXPECT_EQ(press("3").at(0), (json{{"class", "set_section"}, {"section", 3}, {"on", true}}));
    EXPECT_EQ(press("a").at(0), (json{{"class", "set_section"}, {"section", "all"}, {"on", true}}));
    EXPECT_EQ(press("n").at(0),
              (json{{"class", "set_section"}, {"section", "all"}, {"on", false}}));
    EXPECT_TRUE(press("7").empty());
    EXPECT_NE(screen().find("there is no section 7: this boom has 6 (1 to 6)"), std::string::npos);
}

TEST_F(Screen, ArrowsJogTheValveInManualModeOnly) {
    EXPECT_TRUE(press_key(key::up).empty());
    EXPECT_NE(screen().find("the arrow keys jog the valve in manual mode only (press m)"),
              std::string::npos);
    // m, and the reply says manual: the arrows work at once, before the next sample.
    const json request = press("m").at(0);
    handle_reply(ui, model, request, json{{"class", "set_mode"}, {"mode", "manual"}, {"ok", true}},
                 model.now);
    EXPECT_NE(screen().find("↑↓ Jog"), std::string::npos);
    EXPECT_EQ(press_key(key::up).at(0),
              (json{{"class", "jog"}, {"direction", "close"}, {"ms", 150}}));
    EXPECT_EQ(press_key(key::down).at(0),
              (json{{"class", "jog"}, {"direction", "open"}, {"ms", 150}}));
}

TEST_F(Screen, GainsEditorShowsTheBoundLiveAndAsksBeforeForcing) {
    EXPECT_TRUE(press("g").empty());
    std::string text = screen();
    EXPECT_NE(text.find("gains of the paper's controller"), std::string::npos);
    EXPECT_NE(text.find("E must stay below 6.8295 1/s: Theorem 2"), std::string::npos) << text;
    EXPECT_NE(text.find("margin 5.23 1/s"), std::string::npos);
    press("7");  // replaces 1.6
    text = screen();
    EXPECT_NE(text.find("[7_"), std::string::npos);
    EXPECT_NE(text.find("E = 7 is BEYOND the bound by 0.17"), std::string::npos) << text;
    const auto sent = press("\n");
    ASSERT_EQ(sent.size(), 1u);
    EXPECT_EQ(sent[0], (json{{"class", "set_gains"}, {"E", 7.0}}));  // no force yet
    const std::string refusal =
        "E = 7 is not below 6.82955 (Theorem 2, E < pi/(2 h_max) with gains.h_max_s = 0.23 s); "
        "send \"force\":true to apply it anyway";
    handle_reply(ui, model, sent[0],
                 json{{"class", "error"}, {"code", "unstable_gains"}, {"message", refusal}},
                 model.now);
    text = screen();
    EXPECT_NE(text.find("sprayd refused: E = 7 is not below 6.82955"), std::string::npos) << text;
    EXPECT_NE(text.find("Apply anyway, beyond the bound?"), std::string::npos);
    EXPECT_NE(text.find("y: yes, force it    n: no, back to editing"), std::string::npos);
    EXPECT_NE(text.find("y Apply anyway (force, recorded)"), std::string::npos);
    // n goes back without sending; y sends it again with force.
    EXPECT_TRUE(press("n").empty());
    EXPECT_EQ(screen().find("Apply anyway, beyond"), std::string::npos);
    press("\n");
    handle_reply(ui, model, sent[0],
                 json{{"class", "error"}, {"code", "unstable_gains"}, {"message", refusal}},
                 model.now);
    const auto forced = press("y");
    ASSERT_EQ(forced.size(), 1u);
    EXPECT_EQ(forced[0], (json{{"class", "set_gains"}, {"E", 7.0}, {"force", true}}));
    handle_reply(ui, model, forced[0],
                 json{{"class", "set_gains"},
                      {"ok", true},
                      {"forced", true},
                      {"gains", {{"E", 7.0}, {"a", 10.0}, {"hhat", 0.0}, {"ud", 6.84}}}},
                 model.now);
    text = screen();
    EXPECT_FALSE(ui.gains.open);
    EXPECT_NE(text.find("applied BEYOND the stability bound"), std::string::npos);
    // At 80x24 the control row says it; with more rows, the bound's own row too.
    EXPECT_NE(row_with(text, "control").find("sprayd, E 7 ≥ 6.83"), std::string::npos) << text;
    EXPECT_NE(row_with(screen(100, 40), "bound").find("margin -0.17"), std::string::npos);
}

TEST_F(Screen, GainsEditorChecksWhatIsTyped) {
    press("g");
    press_key(key::tab);
    press("2000\n");
    EXPECT_NE(screen().find("a = 2000 is outside 0 to 1000 1/s"), std::string::npos);
    press_key(key::escape);
    EXPECT_FALSE(ui.gains.open);
    EXPECT_NE(screen().find("gains unchanged"), std::string::npos);
}

TEST_F(Screen, TenMinutesWithoutHistorySaysWhatItNeeds) {
    ui.span = Span::ten_minutes;
    apply_history(model,
                  json{{"class", "error"},
                       {"code", "unknown_command"},
                       {"message", "unknown request \"history\""}},
                  at(30));
    const std::string text = screen();
    EXPECT_NE(text.find("10 min needs the history database"), std::string::npos) << text;
    EXPECT_NE(text.find("10 min (v)"), std::string::npos);
    EXPECT_NE(text.find("-10 min"), std::string::npos);
    EXPECT_NE(text.find("recent events (as spraytop saw them"), std::string::npos);
}

TEST_F(Screen, DaemonHistoryFillsThePlotAndTheEvents) {
    json reply = {{"class", "history"}, {"to", "2026-12-13T08:12:45.558Z"}, {"every_s", 2.0}};
    for (int i = 299; i >= 0; --i) {
        reply["t"].push_back(-2.0 * i);
        reply["pressure_bar"].push_back(2.0);
        reply["setpoint_bar"].push_back(2.0);
    }
    reply["events"] = json::array({{{"time", "2026-12-13T08:12:40.000Z"},
                                    {"kind", "setpoint"},
                                    {"actor", "root"},
                                    {"old", "2"},
                                    {"new", "3"}},
                                   {{"time", "2026-12-13T08:10:00.000Z"},
                                    {"kind", "mode"},
                                    {"actor", "operator"},
                                    {"old", "off"},
                                    {"new", "pressure"}}});
    apply_history(model, reply, at(30));
    ui.span = Span::ten_minutes;
    std::string text = screen();
    EXPECT_EQ(text.find("needs the history database"), std::string::npos);
    EXPECT_EQ(text.find("as spraytop saw them"), std::string::npos);
    EXPECT_NE(text.find("08:12:40  set-point 2.00 → 3.00 bar  by root"), std::string::npos) << text;
    EXPECT_NE(text.find("08:10:00  mode off → pressure  by operator"), std::string::npos);
    // Pushed events come in on top.
    apply_message(model,
                  json{{"class", "event"},
                       {"time", "2026-12-13T08:12:50.000Z"},
                       {"kind", "rate"},
                       {"actor", "root"},
                       {"old", "200"},
                       {"new", "220"}},
                  at(31));
    text = screen();
    EXPECT_LT(text.find("target rate 200 → 220 L/ha"), text.find("set-point 2.00 → 3.00"));
    // And samples no longer make events of their own for what the daemon records.
    apply_sample(model, json{{"class", "sample"}, {"t", 131.0}, {"mode", "rate"}}, at(31));
    EXPECT_EQ(screen().find("mode pressure → rate"), std::string::npos);
}

TEST_F(Screen, EventsSpraytopSawWithoutTheDaemonsHistory) {
    apply_sample(model, json{{"class", "sample"}, {"t", 131.0}, {"mode", "rate"}, {"sections", 15}},
                 at(31));
    apply_speed_source(
        model,
        json{{"class", "speed_source"}, {"source", "fixed"}, {"time", "2027-01-15T08:00:31.120Z"}},
        at(32));
    settle(32);
    const std::string text = screen();
    EXPECT_NE(text.find("mode pressure → rate"), std::string::npos) << text;
    EXPECT_NE(text.find("sections 1-6 → 1-4"), std::string::npos);
    EXPECT_NE(text.find("08:00:31  speed source sim -> fixed"), std::string::npos);
    // Once the daemon keeps a history it records speed sources itself.
    apply_history(model, json{{"class", "history"}, {"events", json::array()}}, at(33));
    apply_speed_source(model, json{{"class", "speed_source"}, {"source", "sim"}}, at(34));
    EXPECT_EQ(screen().find("speed source fixed -> sim"), std::string::npos);
    EXPECT_NE(row_with(text, "speed ").find("(fixed)"), std::string::npos);
}

TEST_F(Screen, HelpListsTheKeysAndUnknownKeysSaySo) {
    press("?");
    std::string text = screen();
    EXPECT_NE(text.find("spraytop help"), std::string::npos);
    EXPECT_NE(text.find("jog the valve closed (more pressure)"), std::string::npos);
    EXPECT_NE(text.find("acknowledge the alarms"), std::string::npos);
    press_key(key::escape);
    EXPECT_EQ(screen().find("spraytop help"), std::string::npos);
    press_key(key::f1);
    EXPECT_TRUE(ui.help);
    press("q");  // closes the help, does not quit
    EXPECT_FALSE(ui.quit);
    press("Z");
    EXPECT_NE(screen().find("the key Z does nothing here; ? shows the keys"), std::string::npos);
    press("q");
    EXPECT_TRUE(ui.quit);
}

TEST_F(Screen, ClassesSpraytopDoesNotKnowAreIgnored) {
    const std::string before = screen();
    apply_message(model, json{{"class", "weather"}, {"rain_mm", 3}}, at(30));
    apply_message(model, json{{"class", "status"}, {"pressure_bar", "high"}}, at(30));
    EXPECT_EQ(screen(), before);
}

TEST_F(Screen, SetPointInRateModeIsRefusedSayingWhatToDo) {
    json status = json::parse(kStatus);
    status["mode"] = "rate";
    apply_status(model, status, at(30));
    EXPECT_TRUE(press("s").empty());
    EXPECT_EQ(ui.entry, Entry::none);
    EXPECT_NE(screen().find("in rate mode the pressure follows the speed and the target rate: "
                            "press t"),
              std::string::npos)
        << screen();
    EXPECT_TRUE(press("t").empty());
    EXPECT_EQ(ui.entry, Entry::rate);
}

TEST_F(Screen, SectionsAreDrawnAsTheValvesAre) {
    json status = json::parse(kStatus);
    status["mode"] = "off";
    status["sections_open"] = json::array({false, false, false, false, false, false});
    status["nozzles_open"] = 0;
    apply_status(model, status, at(30));
    std::string text = screen();
    EXPECT_NE(text.find("(1)(2)(3)(4)(5)(6)"), std::string::npos) << text;
    EXPECT_EQ(text.find("[1]"), std::string::npos);
    EXPECT_NE(row_with(text, "sections").find("0/6 open: off"), std::string::npos);
    // Rate mode at 0 km/h: the boom is closed although the sections are asked for.
    status["mode"] = "rate";
    status["speed_kmh"] = 0.0;
    apply_status(model, status, at(31));
    text = screen();
    EXPECT_NE(row_with(text, "sections").find("0/6 open: stopped"), std::string::npos) << text;
    status["sections_open"] = json::array({true, true, false, false, false, false});
    status["sections"] = json::array({true, true, false, false, false, false});
    status["nozzles_open"] = 16;
    apply_status(model, status, at(32));
    text = screen();
    EXPECT_NE(text.find("[1][2] 3  4  5  6"), std::string::npos) << text;
    EXPECT_NE(row_with(text, "sections").find("2/6 open, 16 nozzles"), std::string::npos);
}

TEST_F(Screen, EscapeOnTheMainScreenOnlyClearsTheMessage) {
    EXPECT_TRUE(press("x").empty());
    EXPECT_NE(screen().find("the key x does nothing here"), std::string::npos);
    EXPECT_TRUE(press_key(key::escape).empty());
    const std::string text = screen();
    EXPECT_EQ(text.find("does nothing here"), std::string::npos) << text;
    EXPECT_EQ(text.find("27"), std::string::npos) << text;
}

TEST_F(Screen, JobKeyStartsAJobAndStopsItOnlyWhenPressedTwice) {
    EXPECT_NE(screen().find("j Job"), std::string::npos);
    const auto start = press("j");
    ASSERT_EQ(start.size(), 1u);
    EXPECT_EQ(start[0], (json{{"class", "job"}, {"action", "start"}}));
    handle_reply(ui, model, start[0],
                 json{{"class", "job"},
                      {"ok", true},
                      {"job",
                       {{"name", "North field"},
                        {"started", "2026-12-13T08:12:00.000Z"},
                        {"area_ha", 0.0},
                        {"volume_l", 0.0}}}},
                 model.now);
    std::string text = screen();
    EXPECT_NE(row_with(text, "job").find("North field"), std::string::npos) << text;
    EXPECT_NE(row_with(text, "sprayed").find("0.00 ha, 0 L"), std::string::npos);
    EXPECT_TRUE(press("j").empty());  // the first j only asks
    EXPECT_NE(screen().find("job \"North field\" is running: press j again to stop it"),
              std::string::npos);
    const auto stop = press("j");
    ASSERT_EQ(stop.size(), 1u);
    EXPECT_EQ(stop[0], (json{{"class", "job"}, {"action", "stop"}}));
}

TEST_F(Screen, WithoutUtf8TheDigitsAreSevenSegmentAndThePlotMarksDiffer) {
    ui.ascii = true;
    const Frame f = render(model, ui, 80, 24);
    const std::string text = f.text();
    EXPECT_NE(text.find(" _| . |_| |_|"), std::string::npos) << text;  // 3.00, bottom row
    EXPECT_NE(text.find("pressure * set-point --"), std::string::npos);
    int pressure = 0, setpoint = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            const Cell& c = f.at(x, y);
            EXPECT_FALSE(c.glyph >= 0x2800 && c.glyph <= 0x28FF) << x << "," << y;
            if (c.glyph == U'*' && c.role == Role::pressure) ++pressure;
            if (c.glyph == U'-' && c.role == Role::setpoint) ++setpoint;
        }
    EXPECT_GT(pressure, 20);
    EXPECT_GT(setpoint, 0);
}

TEST_F(Screen, TheModeLineIsWholeAtEightyColumnsInEveryMode) {
    for (const char* mode : {"manual", "off", "pressure", "rate"}) {
        json status = json::parse(kStatus);
        status["mode"] = mode;
        apply_status(model, status, at(30));
        const std::string row = row_with(screen(), "mode ");
        const std::string want = std::string(mode) == "manual" ? "MANUAL ↑↓ jog"
                                 : std::string(mode) == "off"  ? "OFF valves closed"
                                                               : "regulating";
        EXPECT_NE(row.find(want), std::string::npos) << row;
    }
}

TEST_F(Screen, MissedPeriodsAreThoseOfTheLastMinute) {
    json status = json::parse(kStatus);
    status["rt"]["overruns"] = 5;
    apply_status(model, status, at(31));
    EXPECT_NE(row_with(screen(), "RT").find("5 missed in 1 min"), std::string::npos) << screen();
    apply_status(model, status, at(95));  // no new miss for over a minute
    settle(95);
    EXPECT_NE(row_with(screen(), "RT").find("ok, p99"), std::string::npos) << screen();
}

TEST(Frame, WrapsAtSpacesAndFallsBackToAscii) {
    EXPECT_EQ(wrap("the quick brown fox", 10),
              (std::vector<std::string>{"the quick", "brown fox"}));
    EXPECT_EQ(wrap("abcdefghijkl", 5), (std::vector<std::string>{"abcde", "fghij", "kl"}));
    EXPECT_EQ(columns("3.0 °C ⣿"), 8);
    EXPECT_EQ(ascii_fallback(U'⣿'), '*');
    EXPECT_EQ(ascii_fallback(U'┌'), '+');
    EXPECT_EQ(ascii_fallback(U'a'), 'a');
    EXPECT_EQ(sections_text({true, true, false, true, false, true}), "1-2 4 6");
    EXPECT_EQ(sections_text({false, false}), "none");
    EXPECT_DOUBLE_EQ(*parse_iso_time("1970-01-01T00:01:40.500Z"), 100.5);
    EXPECT_FALSE(parse_iso_time("yesterday"));
}

}  // namespace

TEST_F(Screen, TheSimulatedSprayerIsMarkedInTheTopBarAtEveryWidth) {
    for (const int w : {80, 120, 200}) {
        const std::string text = screen(w, 24);
        EXPECT_NE(text.substr(0, text.find('\n')).find(" SIMULATOR "), std::string::npos)
            << w << " columns:\n"
            << text;
    }
    json banner = json::parse(kBanner);
    banner["plant"] = "can";
    on_connected(model, banner, at(31));
    EXPECT_EQ(screen().find("SIMULATOR"), std::string::npos);
}
