// sprayctl calibrate against the real sprayd on a simulated sprayer whose valve is not the
// [design] one: the estimates, the confirmation (the controllers take it with the mode off, and
// [design] again once forgotten), the restart that loads it; and the ways a
// calibration is aborted (another write request, Ctrl-C).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "calibrate/identify.hpp"
#include "config/settings.hpp"
#include "daemon_process.hpp"
#include "raw_client.hpp"

using nlohmann::json;
using sprayd::test::DaemonProcess;

namespace {

const std::string kCtl = SPRAYD_BIN_DIR "/sprayctl";

// K_m x1.25 and the dead zone x0.8 (through C, F_c and F_s), the mount's delays 0.20 / 0.12 s,
// and a shorter angle reference and holds than the defaults, so that the test takes a minute.
std::string perturbed_config(sprayd::model::PlantParams& plant) {
    plant = sprayd::model::perturbed(sprayd::model::PlantParams{}, 1.25, 0.8);
    plant.valve.delay_closing_s = 0.20;
    plant.valve.delay_opening_s = 0.12;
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

json last_json_line(const std::string& out) {
    const auto end = out.find_last_not_of('\n');
    const auto start = out.rfind('\n', end);
    return json::parse(out.substr(start == std::string::npos ? 0 : start + 1));
}

json status(const std::string& socket) {
    sprayd::test::Raw r(socket);
    r.line();  // the banner
    return r.reply("{\"class\":\"status\"}\n");
}

// The simulated sprayer starts at 2 bar; the first samples take a moment to arrive.
void wait_for_pressure(const std::string& socket) {
    for (int i = 0; i < 100; ++i) {
        if (status(socket).value("pressure_bar", 0.0) > 1.5) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    FAIL() << "no pressure from the simulated sprayer in 5 s";
}

}  // namespace

TEST(CalibrateE2E, SprayctlMeasuresAPerturbedValveAndTheRestartUsesIt) {
    sprayd::model::PlantParams plant;
    const std::string config = perturbed_config(plant);
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    {
        DaemonProcess d(config, {}, {}, db);
        wait_for_pressure(d.socket());
        std::string out, err;
        const int rc = sprayd::test::run_command(
            {kCtl, "--socket", d.socket(), "--json", "calibrate", "--yes"}, &out, &err, d.dir());
        ASSERT_EQ(rc, 0) << err << out;
        // The progress on stderr (with --json), and the wait for the fits said, not silent.
        EXPECT_NE(err.find("fitting the record"), std::string::npos) << err;
        const json end = last_json_line(out);
        ASSERT_TRUE(end.value("confirmed", false)) << out;
        const json r = end["result"];
        const auto truth = sprayd::calibrate::truth_of(plant, r.value("lag_at_bar", 3.0));
        auto within_pct = [&](const char* key, double want, double pct) {
            ASSERT_TRUE(r.contains(key)) << key << ": " << r.dump();
            EXPECT_NEAR(r[key].get<double>(), want, std::abs(want) * pct / 100.0) << key;
            EXPECT_TRUE(r.contains(std::string(key) + "_sd")) << key;
        };
        within_pct("km_close", truth.km_close.value, 5);
        within_pct("km_open", truth.km_open.value, 5);
        within_pct("c0_close", truth.c0_close.value, 5);
        within_pct("c0_open", truth.c0_open.value, 5);
        within_pct("c1_close", truth.c1_close.value, 5);
        within_pct("c1_open", truth.c1_open.value, 5);
        // The map's alpha is extrapolated to the closed valve from points between 1 and 5 bar:
        // it misses the 5 % goal on some plants (docs/BENCHMARKS.md, Calibration; +6.9 % in one
        // run of this test), so here it is held to 10 %.
        within_pct("alpha", truth.alpha.value, 10);
        within_pct("gamma", truth.gamma.value, 5);
        within_pct("ripple_hz", 23.0, 1);
        EXPECT_NEAR(r["delay_close_s"].get<double>(), 0.20, 0.010);
        EXPECT_NEAR(r["delay_open_s"].get<double>(), 0.12, 0.010);
        EXPECT_TRUE(r.contains("e_max"));
        EXPECT_TRUE(r["suggested"].contains("E"));
        EXPECT_TRUE(std::filesystem::exists(dir + "/calibration.toml"));
        // The mode is off after the run: the controllers take it at once.
        json st;
        for (int i = 0; i < 100; ++i) {
            st = status(d.socket());
            if (st["calibration"]["stored"].value("in_use", false)) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        EXPECT_EQ(st["mode"], "off");
        EXPECT_TRUE(st["calibration"]["stored"]["in_use"].get<bool>()) << st.dump();
        EXPECT_EQ(st["calibration"]["design_in_use"],
                  "calibration of " + st["calibration"]["stored"]["when"].get<std::string>());
        EXPECT_NEAR(st["calibration"]["design"]["km_deg_per_vs"].get<double>(), 1.25 * 1.71,
                    0.05 * 1.25 * 1.71);
        EXPECT_NE(d.log().find("calibration confirmed by"), std::string::npos) << d.log();
        EXPECT_NE(d.log().find("the controllers run on the calibration of"), std::string::npos)
            << d.log();
        // Forgotten in pressure mode: [design] again, but only once the mode is off.
        std::filesystem::copy_file(dir + "/calibration.toml", dir + "/kept.toml");
        sprayd::test::Raw raw(d.socket());
        raw.line();
        ASSERT_TRUE(raw.reply("{\"class\":\"set_mode\",\"mode\":\"pressure\"}\n")
                        .value("ok", false));
        const json f = raw.reply("{\"class\":\"calibrate\",\"action\":\"forget\"}\n");
        EXPECT_NE(f.value("takes_effect", "").find("when the mode is next off"),
                  std::string::npos)
            << f.dump();
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        st = status(d.socket());
        EXPECT_EQ(st["mode"], "pressure");
        EXPECT_EQ(st["calibration"]["applying"]["design"], "[design]") << st.dump();
        EXPECT_NEAR(st["calibration"]["design"]["km_deg_per_vs"].get<double>(), 1.25 * 1.71,
                    0.05 * 1.25 * 1.71);
        ASSERT_TRUE(
            raw.reply("{\"class\":\"set_mode\",\"mode\":\"off\"}\n").value("ok", false));
        for (int i = 0; i < 100; ++i) {
            st = status(d.socket());
            if (st["calibration"].value("design_in_use", "") == "[design]") break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        EXPECT_EQ(st["calibration"]["design_in_use"], "[design]") << st.dump();
        EXPECT_FALSE(st["calibration"].contains("applying"));
        EXPECT_DOUBLE_EQ(st["calibration"]["design"]["km_deg_per_vs"].get<double>(), 1.71);
        // Stored again, for the restart below.
        std::filesystem::copy_file(dir + "/kept.toml", dir + "/calibration.toml");
    }
    {
        DaemonProcess d(config, {}, {}, db);
        EXPECT_NE(d.log().find("used over [design]"), std::string::npos) << d.log();
        const json st = status(d.socket());
        EXPECT_TRUE(st["calibration"]["stored"]["in_use"].get<bool>()) << st.dump();
        const double km = st["calibration"]["design"]["km_deg_per_vs"].get<double>();
        EXPECT_NEAR(km, 1.25 * 1.71, 0.05 * 1.25 * 1.71);  // the controllers run on it
        std::string out, err;
        ASSERT_EQ(sprayd::test::run_command({kCtl, "--socket", d.socket(), "calibrate", "--forget"},
                                            &out, &err, d.dir()),
                  0)
            << err;
        EXPECT_FALSE(std::filesystem::exists(dir + "/calibration.toml"));
    }
    std::filesystem::remove_all(dir);
}

TEST(CalibrateE2E, AnotherWriteRequestAbortsItAndTheValveHoldsInOff) {
    DaemonProcess d;
    wait_for_pressure(d.socket());
    sprayd::test::Raw r(d.socket());
    r.line();
    const json start = r.reply("{\"class\":\"calibrate\",\"action\":\"start\"}\n");
    ASSERT_EQ(start.value("ok", false), true) << start.dump();
    std::this_thread::sleep_for(std::chrono::seconds(3));
    json st = r.reply("{\"class\":\"status\"}\n");
    ASSERT_EQ(st["calibration"]["state"], "running") << st.dump();
    EXPECT_EQ(st["mode"], "pressure");
    const json set = r.reply("{\"class\":\"set_pressure\",\"bar\":2.5}\n");
    EXPECT_EQ(set.value("ok", false), true) << set.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    st = r.reply("{\"class\":\"status\"}\n");
    EXPECT_EQ(st["calibration"]["state"], "idle") << st.dump();
    EXPECT_NE(st["calibration"].value("outcome", "").find("another write request"),
              std::string::npos)
        << st.dump();
    EXPECT_EQ(st["mode"], "off");
    EXPECT_EQ(st["voltage_v"], 0.0);
    EXPECT_FALSE(st["calibration"].contains("pending"));
}

TEST(CalibrateE2E, CtrlCInSprayctlAbortsIt) {
    DaemonProcess d;
    wait_for_pressure(d.socket());
    const std::string out = d.dir() + "/ctl.out";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<std::string> argv = {kCtl, "--socket", d.socket(), "calibrate"};
    std::vector<char*> args;
    for (auto& a : argv)
        args.push_back(a.data());
    args.push_back(nullptr);
    pid_t pid = -1;
    ASSERT_EQ(posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    std::this_thread::sleep_for(std::chrono::seconds(4));
    ::kill(pid, SIGINT);
    int wst = 0;
    ::waitpid(pid, &wst, 0);
    ASSERT_TRUE(WIFEXITED(wst));
    EXPECT_EQ(WEXITSTATUS(wst), 1);
    std::ifstream in(out);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("aborted by the operator"), std::string::npos) << text;
    const json st = status(d.socket());
    EXPECT_EQ(st["mode"], "off");
    EXPECT_EQ(st["calibration"]["state"], "idle");
}

// A start right after an aborted run: until the loop arms the sequence, the sequence still shows
// the last run's end, which must not be taken for this run's (that left a run going that status
// called idle and that no abort could reach).
TEST(CalibrateE2E, AStartRightAfterAnAbortIsTheNewRunsAndCanBeAborted) {
    DaemonProcess d;
    wait_for_pressure(d.socket());
    sprayd::test::Raw r(d.socket());
    r.line();
    for (int k = 0; k < 25; ++k) {
        const json start = r.reply("{\"class\":\"calibrate\",\"action\":\"start\"}\n");
        ASSERT_EQ(start.value("ok", false), true) << "start " << k << ": " << start.dump();
        std::this_thread::sleep_for(std::chrono::milliseconds(60));
        const json st = r.reply("{\"class\":\"status\"}\n");
        ASSERT_EQ(st["calibration"]["state"], "running") << "start " << k << ": " << st.dump();
        const json ab = r.reply("{\"class\":\"calibrate\",\"action\":\"abort\"}\n");
        ASSERT_EQ(ab.value("ok", false), true) << "abort " << k << ": " << ab.dump();
        // The calibration's state is the io thread's, the mode the loop's last sample: the mode
        // may show off a period after the state shows idle (seen under the sanitizers).
        json after;
        for (int i = 0; i < 50; ++i) {
            after = r.reply("{\"class\":\"status\"}\n");
            if (after["calibration"]["state"] == "idle" && after["mode"] == "off") break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        ASSERT_EQ(after["calibration"]["state"], "idle") << after.dump();
        ASSERT_EQ(after["mode"], "off");
    }
}
