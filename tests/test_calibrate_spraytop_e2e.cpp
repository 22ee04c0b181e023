// spraytop's calibration screen in a tmux terminal against the real sprayd on a simulated
// sprayer whose valve is not the [design] one: started from the screen (after its question),
// its progress, the result beside the design, kept with y as `sprayctl calibrate --yes` keeps
// it; and Esc aborting a running one (the valve holds, the mode goes off).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "model/plant_params.hpp"
#include "tmux_session.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::have_tmux;
using sprayd::test::run_command;
using sprayd::test::Tmux;

namespace {

// K_m x1.25 and the dead zone x0.8, the mount's delays 0.20 / 0.12 s, and a shorter angle
// reference and holds than the defaults (as test_calibrate_e2e.cpp), so that it takes a minute.
std::string perturbed_config() {
    const auto plant = sprayd::model::perturbed(sprayd::model::PlantParams{}, 1.25, 0.8);
    char b[600];
    std::snprintf(b, sizeof b,
                  "[plant.motor]\nviscous_nm_s_per_rad = %.10g\ncoulomb_nm = %.10g\n"
                  "stiction_nm = %.10g\n[plant.valve]\ndelay_closing_s = 0.20\n"
                  "delay_opening_s = 0.12\n[calibrate]\nopen_stop_s = 6.0\npulse_hold_s = 1.3\n"
                  "max_s = 110.0\n",
                  plant.motor.viscous_nm_s_per_rad, plant.motor.coulomb_nm,
                  plant.motor.stiction_nm);
    return b;
}

json calibration(const DaemonProcess& d) {
    sprayd::tui::Client c(d.socket());
    return c.request({{"class", "status"}}).value("calibration", json::object());
}

}  // namespace

TEST(CalibrateSpraytopE2E, StartedFromTheScreenShowsProgressResultsAndKeepsThem) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d(perturbed_config());
    Tmux t(d.socket(), 80, 24);
    ASSERT_TRUE(t.shows({"sprayd 0.1.0", " OFF "}));
    t.key("C");
    ASSERT_TRUE(t.shows({"calibration: the valve and the circuit", "Enter starts a calibration",
                         "no calibration is stored", "Enter Start calibration"}));
    // It asks first: nothing moves on Enter alone.
    t.key("Enter");
    ASSERT_TRUE(t.shows({"Start a calibration? The boom must be open", "y Start"}));
    EXPECT_EQ(calibration(d).value("state", ""), "idle");
    t.key("y");
    ASSERT_TRUE(t.shows({"running", "phase ", "measuring: ", "%", "Esc Abort calibration"}));
    EXPECT_EQ(calibration(d).value("state", ""), "running");
    // The result beside the design, each estimate with its sd.
    ASSERT_TRUE(t.shows({"result, waiting", "measured", "sd", "design", "km_close", "delay_open_s",
                         "ripple_hz", "Theorem 2: E <", "y Keep result", "d Discard"},
                        150s));
    const json pending = calibration(d)["pending"];
    ASSERT_TRUE(pending.contains("km_close")) << pending.dump();
    // K_m x1.25 of Table II's 1.71 deg/(V s): the screen shows what sprayd measured.
    EXPECT_NEAR(pending["km_close"].get<double>(), 1.25 * 1.71, 0.05 * 1.25 * 1.71);
    char shown[32];
    std::snprintf(shown, sizeof shown, "%.5g", pending["km_close"].get<double>());
    EXPECT_NE(t.capture().find(shown), std::string::npos) << shown << "\n" << t.capture();
    t.key("y");
    ASSERT_TRUE(t.shows({"kept in ", "calibration.toml", "stored ", "by "}));
    std::string out, err;
    ASSERT_EQ(
        run_command({SPRAYD_BIN_DIR "/sprayctl", "--socket", d.socket(), "calibrate", "--show"},
                    &out, &err, d.dir()),
        0)
        << err;
    EXPECT_NE(out.find("km_close"), std::string::npos) << out;
    EXPECT_NE(out.find(shown), std::string::npos) << out;
    EXPECT_FALSE(calibration(d).contains("pending"));
    // The last run's line says what became of it, not "confirm to keep it" any more.
    EXPECT_EQ(calibration(d).value("outcome", "").rfind("kept: stored in ", 0), 0u)
        << calibration(d).dump();
    EXPECT_TRUE(t.shows({"last run: kept: stored in "})) << t.capture();
}

TEST(CalibrateSpraytopE2E, EscAbortsARunningCalibration) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d(perturbed_config());
    Tmux t(d.socket(), 100, 30);
    ASSERT_TRUE(t.shows({"sprayd 0.1.0", " OFF ", "C Calibrate"}));
    t.key("C");
    t.key("Enter");
    t.key("y");
    ASSERT_TRUE(t.shows({"running", "Esc Abort calibration"}));
    t.key("Escape");
    ASSERT_TRUE(t.shows({"aborted: the valve holds and the mode is off"}));
    sprayd::tui::Client c(d.socket());
    json st;
    for (int i = 0; i < 50; ++i) {
        st = c.request({{"class", "status"}});
        if (st["calibration"].value("state", "") == "idle") break;
        std::this_thread::sleep_for(100ms);
    }
    EXPECT_EQ(st["calibration"].value("state", ""), "idle") << st.dump();
    EXPECT_EQ(st.value("mode", ""), "off");
    EXPECT_EQ(st.value("voltage_v", 1.0), 0.0);
    EXPECT_NE(st["calibration"].value("outcome", "").find("operator"), std::string::npos)
        << st["calibration"].dump();
    // Closed with Esc: the main screen again.
    t.key("Escape");
    ASSERT_TRUE(t.shows({"recent events", "C Calibrate"}));
}
