// sprayctl as a new user types it: a socket path that is not a socket, a command without its
// words, a number with its unit, and what status says of the job and the position.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "sprayctl_run.hpp"

using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::make_temp_dir;
using sprayd::test::run_command;
using sprayd::test::sprayctl;

namespace {

// sprayctl without a daemon: the exit code and what it printed.
CliRun offline(const std::string& dir, std::vector<std::string> args) {
    std::vector<std::string> argv = {SPRAYD_BIN_DIR "/sprayctl"};
    argv.insert(argv.end(), args.begin(), args.end());
    CliRun r;
    r.rc = run_command(argv, &r.out, &r.err, dir);
    return r;
}

struct TempDir {
    std::string path = make_temp_dir();
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

}  // namespace

TEST(WalkSprayctl, ASocketPathThatIsADirectoryOrAFileIsNamedSo) {
    TempDir t;
    const CliRun dir = offline(t.path, {"--socket", t.path, "status"});
    EXPECT_EQ(dir.rc, 2);
    EXPECT_NE(dir.err.find("cannot connect to " + t.path +
                           ": it is a directory, not sprayd's socket: give the socket's own "
                           "path (for example --socket " +
                           t.path + "/sprayd.sock)"),
              std::string::npos)
        << dir.err;
    const std::string file = t.path + "/history.db";
    std::ofstream(file) << "not a socket";
    const CliRun plain = offline(t.path, {"--socket", file, "set", "pressure", "3"});
    EXPECT_EQ(plain.rc, 2);
    EXPECT_NE(plain.err.find("it is a file, not sprayd's socket"), std::string::npos) << plain.err;
    // Nothing there at all: sprayd is not running.
    const CliRun none = offline(t.path, {"--socket", t.path + "/none.sock", "status"});
    EXPECT_EQ(none.rc, 2);
    EXPECT_NE(none.err.find("No such file or directory (is sprayd running?"), std::string::npos)
        << none.err;
}

TEST(WalkSprayctl, ACommandWithoutItsWordsSaysWhatItTakes) {
    TempDir t;
    const std::string sock = t.path + "/none.sock";  // a usage error needs no daemon
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"set", "usage: sprayctl set pressure BAR | set rate LHA | set speed KMH"},
        {"mode", "usage: sprayctl mode off|manual|pressure|rate"},
        {"gains", "usage: sprayctl gains E=VALUE a=VALUE hhat=VALUE"},
        {"section", "usage: sprayctl section N|all on|off"},
        {"jog", "usage: sprayctl jog open|close MS"},
        {"nudge", "usage: sprayctl nudge up|down"},
        {"controller", "usage: sprayctl controller NAME"},
    };
    for (const auto& [cmd, usage] : cases) {
        const CliRun r = offline(t.path, {"--socket", sock, cmd});
        EXPECT_EQ(r.rc, 2) << cmd;
        EXPECT_NE(r.err.find("sprayctl " + cmd + ": " + usage), std::string::npos)
            << cmd << ": " << r.err;
        EXPECT_EQ(r.err.find("args is required"), std::string::npos) << cmd << ": " << r.err;
    }
}

TEST(WalkSprayctl, ANumberMayCarryItsUnitAndAnotherUnitIsConverted) {
    TempDir t;
    const std::string sock = t.path + "/none.sock";
    const CliRun psi = offline(t.path, {"--socket", sock, "set", "pressure", "45psi"});
    EXPECT_EQ(psi.rc, 2);
    EXPECT_NE(psi.err.find("pressure: \"45psi\" is in psi; sprayctl takes the pressure in bar "
                           "(45 psi = 3.103 bar): type that number alone"),
              std::string::npos)
        << psi.err;
    const CliRun mph = offline(t.path, {"--socket", sock, "set", "speed", "5", "mph"});
    EXPECT_EQ(mph.rc, 2);
    EXPECT_NE(mph.err.find("(5 mph = 8.047 km/h)"), std::string::npos) << mph.err;
    const CliRun furlongs = offline(t.path, {"--socket", sock, "set", "rate", "200furlongs"});
    EXPECT_EQ(furlongs.rc, 2);
    EXPECT_NE(furlongs.err.find("rate: \"200furlongs\" is not a number in L/ha"), std::string::npos)
        << furlongs.err;

    DaemonProcess d;
    ASSERT_EQ(sprayctl(d, {"mode", "pressure"}).rc, 0);
    for (const auto& typed :
         std::vector<std::vector<std::string>>{{"set", "pressure", "3bar"},
                                               {"set", "pressure", "3,5", "bar"},
                                               {"set", "speed", "6km/h"},
                                               {"set", "rate", "150", "L/ha"}}) {
        const CliRun r = sprayctl(d, typed);
        EXPECT_EQ(r.rc, 0) << typed[2] << ": " << r.err;
    }
    const CliRun status = sprayctl(d, {"--json", "status"});
    const auto st = nlohmann::json::parse(status.out, nullptr, false);
    ASSERT_TRUE(st.is_object()) << status.out;
    EXPECT_DOUBLE_EQ(st.value("pressure_setpoint_bar", 0.0), 3.5) << status.out;
    EXPECT_DOUBLE_EQ(st.value("target_rate_lha", 0.0), 150.0) << status.out;
}

TEST(WalkSprayctl, StatusGivesTheJobsStartInLocalTimeAndThePositionsHemispheres) {
    ::setenv("TZ", "UTC", 1);  // sprayctl inherits it: local time is UTC here
    DaemonProcess d("", {"--scenario", SPRAYD_SOURCE_DIR "/etc/scenarios/field-track.toml"});
    ASSERT_EQ(sprayctl(d, {"job", "start", "North"}).rc, 0);
    const CliRun st = sprayctl(d, {"status"});
    ASSERT_EQ(st.rc, 0) << st.err;
    const std::regex job(R"(job +"North" since \d{4}-\d\d-\d\d \d\d:\d\d:\d\d \+00:00: )");
    EXPECT_TRUE(std::regex_search(st.out, job)) << st.out;
    const std::regex position(R"(position +\d+\.\d{7} deg N, \d+\.\d{7} deg E  3d fix)");
    EXPECT_TRUE(std::regex_search(st.out, position)) << st.out;
}

TEST(WalkSprayctl, ACalibrateRefusalNamesTheCommand) {
    DaemonProcess d;
    const CliRun r = sprayctl(d, {"calibrate", "--discard"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("sprayctl calibrate: bad_value: no result waits for confirmation"),
              std::string::npos)
        << r.err;
}
