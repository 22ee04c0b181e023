// The Theorem 4 gain bound follows the design the controllers run on (docs/PROTOCOL.md: status,
// set_gains): the real daemon with a stored calibration whose dead zone (c0, c1) differs from
// [design] shows the calibration's bound in status and judges set_gains by it; once the
// calibration is forgotten, [design]'s bound is back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "calibrate/result_io.hpp"
#include "daemon_process.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::Raw;

namespace {

// [design] with a dead zone of c0 2.2 V, c1 3.2 V, and Theorem 4 on (delta_max 0.5 V).
constexpr double kDesignC0 = 2.2, kDesignC1 = 3.2, kDeltaMax = 0.5, kHmax = 0.23;
// The calibration's: a narrower gap, so a lower bound.
constexpr double kCalC0 = 2.6, kCalC1 = 3.1;

double theorem4(double c0, double c1) {
    return std::numbers::pi * (c1 - c0) / (2.0 * kHmax * (c1 - c0 + kDeltaMax));  // (47)
}

std::string config_text(const std::string& h_max_line = "h_max_s = 0.23") {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    auto replace = [&text](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        if (at == std::string::npos) return false;
        text.replace(at, from.size(), to);
        return true;
    };
    const bool ok = replace("h_max_s = 0.23", h_max_line) &&
                    replace("delta_max_v = 0.0", "delta_max_v = 0.5") &&
                    replace("c0_v = 2.72", "c0_v = 2.2") && replace("c1_v = 2.72", "c1_v = 3.2");
    return ok ? text : "";
}

// A stored calibration as `sprayctl calibrate` confirms it, with only the dead zone measured.
void write_calibration(const std::string& dir, double c0 = kCalC0, double c1 = kCalC1) {
    sprayd::calibrate::Stored s;
    s.when = "2026-12-01T10:00:00.000Z";
    s.by = "technician";
    auto& r = s.result;
    for (auto* e : {&r.km_open, &r.km_close, &r.delay_open_s, &r.delay_close_s, &r.lag_s, &r.alpha,
                    &r.beta, &r.gamma, &r.ripple_hz})
        *e = sprayd::calibrate::Estimate::refuse("not measured");  // [design]'s is kept
    r.c0_open = r.c0_close = {c0, 0.01, {}};
    r.c1_open = r.c1_close = {c1, 0.01, {}};
    std::ofstream(dir + "/calibration.toml") << sprayd::calibrate::to_toml(s);
}

struct StateDir {
    StateDir() : path(sprayd::test::make_temp_dir()) {}
    ~StateDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    std::string path;
};

json request(Raw& c, const std::string& line) {
    return c.reply(line + "\n");
}

}  // namespace

TEST(GainBoundE2E, AStoredCalibrationGivesTheBoundAndForgettingItGivesDesignsBack) {
    const std::string cfg = config_text();
    ASSERT_FALSE(cfg.empty()) << "etc/sprayd.toml lacks delta_max_v = 0.0 or c0_v/c1_v = 2.72";
    const double e_design = theorem4(kDesignC0, kDesignC1);  // 4.55
    const double e_cal = theorem4(kCalC0, kCalC1);           // 3.41
    const double between = 0.5 * (e_design + e_cal);
    ASSERT_LT(e_cal, between);

    StateDir state;
    write_calibration(state.path);
    DaemonProcess d(cfg, {}, {}, state.path + "/history.db");
    Raw c(d.socket());
    ASSERT_TRUE(c.ok);
    (void)c.line();  // the banner
    const json st = request(c, R"({"class":"status"})");
    ASSERT_TRUE(st.contains("gain_bound")) << st.dump();
    EXPECT_NEAR(st["gain_bound"]["E_max"].get<double>(), e_cal, 1e-3) << st.dump();
    EXPECT_EQ(st["gain_bound"].value("design", ""), "calibration of 2026-12-01T10:00:00.000Z");
    EXPECT_NE(st["gain_bound"].value("why", "").find("c0 = 2.6 V, c1 = 3.1 V"), std::string::npos)
        << st["gain_bound"].dump();
    // Between the two bounds: beyond the calibration's, refused.
    const std::string gains = R"({"class":"set_gains","E":)" + std::to_string(between) + "}";
    const json refused = request(c, gains);
    EXPECT_EQ(refused.value("code", ""), "unstable_gains") << refused.dump();

    // Forgotten with the mode off: the controllers run on [design] again, and so does the bound.
    const json f = request(c, R"({"class":"calibrate","action":"forget"})");
    EXPECT_TRUE(f.value("ok", false)) << f.dump();
    json after;
    EXPECT_TRUE(sprayd::test::wait_for(
        [&] {
            after = request(c, R"({"class":"status"})");
            return after["gain_bound"].value("design", "") == "[design]";
        },
        5000ms))
        << after.dump();
    EXPECT_NEAR(after["gain_bound"]["E_max"].get<double>(), e_design, 1e-3) << after.dump();
    const json accepted = request(c, gains);
    EXPECT_TRUE(accepted.value("ok", false)) << accepted.dump();
}

// Without a calibration the bound is [design]'s from the start: the test above's first figure
// is the calibration's doing, not the configuration's.
TEST(GainBoundE2E, WithoutACalibrationTheBoundIsDesigns) {
    const std::string cfg = config_text();
    ASSERT_FALSE(cfg.empty());
    DaemonProcess d(cfg);
    Raw c(d.socket());
    ASSERT_TRUE(c.ok);
    (void)c.line();
    const json st = request(c, R"({"class":"status"})");
    EXPECT_NEAR(st["gain_bound"]["E_max"].get<double>(), theorem4(kDesignC0, kDesignC1), 1e-3)
        << st.dump();
    EXPECT_EQ(st["gain_bound"].value("design", ""), "[design]");
}

// A calibration whose dead zone puts the configured E (1.6) beyond the bound: start-up says so
// (the configuration's check was against [design]), and status shows the lower bound. With
// h_max 0.5 s: [design]'s bound is pi / (2 0.5) x 1/1.5 = 2.09, the calibration's (a 0.5 V gap)
// pi / (2 0.5) x 0.5/1.0 = 1.57.
TEST(GainBoundE2E, StartUpWarnsWhereTheCalibrationPutsTheConfiguredGainBeyondTheBound) {
    const std::string cfg = config_text("h_max_s = 0.5");
    ASSERT_FALSE(cfg.empty());
    StateDir state;
    write_calibration(state.path, kCalC0, kCalC1);
    DaemonProcess d(cfg, {}, {}, state.path + "/history.db");
    Raw c(d.socket());
    ASSERT_TRUE(c.ok);
    (void)c.line();
    const json st = request(c, R"({"class":"status"})");
    const double bound =
        std::numbers::pi * (kCalC1 - kCalC0) / (2.0 * 0.5 * (kCalC1 - kCalC0 + kDeltaMax));  // (47)
    EXPECT_NEAR(st["gain_bound"]["E_max"].get<double>(), bound, 1e-3) << st.dump();
    EXPECT_LT(st["gain_bound"]["E_max"].get<double>(), st["gains"]["E"].get<double>());
    EXPECT_NE(d.log().find("controller.paper-smc.E = 1.6 is not below the bound"),
              std::string::npos)
        << d.log();
}

// A calibration whose gap c1 - c0 (0.2 V) is narrower than delta_max (0.5 V) is outside Theorem
// 4's (42). The bound must not fall back to Theorem 2's (pi / (2 0.23) = 6.83, above [design]'s
// 4.55 although the dead zone is less certain): it goes on falling with the gap, and says why.
TEST(GainBoundE2E, ACalibrationWithAGapBelowDeltaMaxLowersTheBoundAndSaysNoTheoremApplies) {
    const std::string cfg = config_text();
    ASSERT_FALSE(cfg.empty());
    StateDir state;
    write_calibration(state.path, 2.9, 3.1);
    DaemonProcess d(cfg, {}, {}, state.path + "/history.db");
    Raw c(d.socket());
    ASSERT_TRUE(c.ok);
    (void)c.line();
    const json st = request(c, R"({"class":"status"})");
    const double bound = std::numbers::pi * 0.2 / (2.0 * kHmax * (0.2 + kDeltaMax));  // 1.95
    EXPECT_NEAR(st["gain_bound"]["E_max"].get<double>(), bound, 1e-3) << st.dump();
    EXPECT_LT(st["gain_bound"]["E_max"].get<double>(), theorem4(kDesignC0, kDesignC1));
    const std::string why = st["gain_bound"].value("why", "");
    EXPECT_NE(why.find("outside Theorem 4's (42)"), std::string::npos) << why;
    EXPECT_NE(why.find("delta_max_v to at most c1 - c0"), std::string::npos) << why;
    const json refused = request(c, R"({"class":"set_gains","E":3.0})");
    EXPECT_EQ(refused.value("code", ""), "unstable_gains") << refused.dump();
}
