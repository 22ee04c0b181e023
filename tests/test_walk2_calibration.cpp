// A stored calibration as a technician reads it back: `sprayctl calibrate --show` gives the
// suggested gains each with its unit (and the command that sets them), and spraytop's
// calibration screen gives the time it was stored in local time with the zone, as sprayctl
// does, and the same units.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/result_io.hpp"
#include "daemon_process.hpp"
#include "sprayctl_run.hpp"
#include "tmux_session.hpp"

using namespace std::chrono_literals;
using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::make_temp_dir;
using sprayd::test::run_command;
using sprayd::test::sprayctl;
using sprayd::test::Tmux;

namespace {

constexpr const char* kEast = "XYZ-1";  // one hour east of UTC, no daylight saving

// A stored calibration as `sprayctl calibrate --yes` keeps it, confirmed at 10:00 UTC, with
// the dead zone measured and Theorem 2's bound and gains.
void write_calibration(const std::string& dir) {
    sprayd::calibrate::Stored s;
    s.when = "2026-12-01T10:00:00.000Z";
    s.by = "technician";
    auto& r = s.result;
    for (auto* e : {&r.km_open, &r.km_close, &r.delay_open_s, &r.delay_close_s, &r.lag_s, &r.alpha,
                    &r.beta, &r.gamma, &r.ripple_hz})
        *e = sprayd::calibrate::Estimate::refuse("not measured");
    r.c0_open = r.c0_close = {2.6, 0.01, {}};
    r.c1_open = r.c1_close = {2.8, 0.01, {}};
    r.e_max = 6.83;
    r.suggested = {1.6, 10.0, 0.23};
    std::ofstream(dir + "/calibration.toml") << sprayd::calibrate::to_toml(s);
}

struct StateDir {
    std::string path = make_temp_dir();
    ~StateDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

}  // namespace

TEST(Walk2Calibration, SprayctlShowsTheSuggestedGainsEachWithItsUnit) {
    StateDir state;
    write_calibration(state.path);
    DaemonProcess d("", {}, {}, state.path + "/history.db");
    ::setenv("TZ", kEast, 1);
    const CliRun show = sprayctl(d, {"calibrate", "--show"});
    const CliRun json_show = sprayctl(d, {"--json", "calibrate", "--show"});
    ::unsetenv("TZ");
    ASSERT_EQ(show.rc, 0) << show.err;
    EXPECT_NE(show.out.find("stored calibration of 2026-12-01 11:00:00 +01:00 by technician"),
              std::string::npos)
        << show.out;
    EXPECT_NE(show.out.find("suggested for paper-smc: E = 1.6 1/s, a = 10 1/s, hhat = 0.23 s "
                            "(to use them: sprayctl gains E=1.6 a=10 hhat=0.23)"),
              std::string::npos)
        << show.out;
    // The JSON keeps its keys.
    ASSERT_EQ(json_show.rc, 0) << json_show.err;
    const auto j = nlohmann::json::parse(json_show.out);
    const auto& s = j["stored"]["values"]["suggested"];
    EXPECT_EQ(s, (nlohmann::json{{"E", 1.6}, {"a", 10.0}, {"hhat", 0.23}})) << j.dump();
}

TEST(Walk2Calibration, SpraytopShowsTheStoredTimeInLocalTimeWithItsZone) {
    if (run_command({"tmux", "-V"}) != 0) GTEST_SKIP() << "tmux is not installed";
    StateDir state;
    write_calibration(state.path);
    DaemonProcess d("", {}, {}, state.path + "/history.db");
    Tmux t(d.socket(), 80, 24, kEast);
    ASSERT_TRUE(t.shows({"sprayd 0.1.0", " OFF "}));
    t.key("C");
    ASSERT_TRUE(t.shows({"calibration: the valve and the circuit",
                         "stored 2026-12-01 11:00:00 +01:00 by technician",
                         "Theorem 2: E < 6.83 1/s; suggested E=1.6 1/s a=10 1/s hhat=0.23 s"}));
    EXPECT_EQ(t.capture().find("2026-12-01T10:00:00"), std::string::npos) << t.capture();
}
