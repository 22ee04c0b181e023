// sprayd.toml as the daemon reads it: limits that only make sense in one order are refused
// with both keys and values named, and what start-up refuses --check-config refuses too.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "config/toml_reader.hpp"
#include "daemon_config.hpp"
#include "daemon_process.hpp"
#include "sim/scenario.hpp"

using namespace sprayd;
using namespace sprayd::daemon;

namespace {
// The problems of a configuration text, as one string ("" when it is accepted).
std::string problems_of(const std::string& text) {
    try {
        (void)parse_daemon_config(text, "test.toml");
        return "";
    } catch (const config::ConfigError& e) {
        return e.what();
    }
}
}  // namespace

TEST(DaemonConfig, TheDefaultsAreAccepted) {
    EXPECT_EQ(problems_of(""), "");
}

TEST(DaemonConfig, SignalMaxMustExceedTheOverpressureLimit) {
    // A blockage would then read as a short: the valve held at 0 V, the pressure on the relief
    // valve.
    const std::string p = problems_of("[safety]\nsignal_max_bar = 6.0\n");
    EXPECT_NE(p.find("safety.signal_max_bar is 6; must be above safety.overpressure_bar (6.5)"),
              std::string::npos)
        << p;
    EXPECT_EQ(problems_of("[safety]\nsignal_max_bar = 6.6\n"), "");
}

TEST(DaemonConfig, SpeedThresholdsAndRetentionsAreOrdered) {
    std::string p = problems_of("[regulation]\nsprayer_off_below_kmh = 2.0\n");
    EXPECT_NE(p.find("regulation.regulation_off_below_kmh is 1; must be at least "
                     "regulation.sprayer_off_below_kmh (2)"),
              std::string::npos)
        << p;
    p = problems_of("[history]\nsamples_days = 100\n");
    EXPECT_NE(p.find("history.seconds_days is 90; must be at least history.samples_days (100)"),
              std::string::npos)
        << p;
    p = problems_of("[history]\nseconds_days = 3000\nminutes_days = 2000\n");
    EXPECT_NE(p.find("history.minutes_days is 2000; must be at least history.seconds_days (3000)"),
              std::string::npos)
        << p;
}

TEST(DaemonConfig, TheOrderedPairsWithinATableStillHold) {
    EXPECT_NE(problems_of("[safety]\noverpressure_clear_bar = 6.5\n")
                  .find("overpressure_clear_bar is 6.5; must be below overpressure_bar (6.5)"),
              std::string::npos);
    EXPECT_NE(problems_of("[regulation]\nmax_bar = 6.5\n")
                  .find("max_bar is 6.5; must be below safety.overpressure_bar (6.5)"),
              std::string::npos);
}

TEST(DaemonConfig, ASocketPathTooLongForAUnixSocketIsRefused) {
    const std::string path = "/tmp/" + std::string(200, 's') + ".sock";
    const std::string p = problems_of("[daemon]\nsocket = \"" + path + "\"\n");
    EXPECT_NE(p.find("daemon.socket is 210 characters long; a Unix socket path holds at most 107"),
              std::string::npos)
        << p;
    EXPECT_FALSE(socket_path_problem("/run/sprayd/sprayd.sock").has_value());
    EXPECT_TRUE(socket_path_problem(std::string(108, 'x')).has_value());
    EXPECT_FALSE(socket_path_problem(std::string(107, 'x')).has_value());
}

TEST(DaemonConfig, AScenarioSectionBeyondTheBoomIsRefused) {
    const std::string text = "[[sections]]\nt_s = 0\non = [1, 7]\n";
    try {
        (void)sim::parse_scenario(text, model::PlantParams{}, "s.toml", 6);
        ADD_FAILURE() << "section 7 accepted on a 6-section boom";
    } catch (const config::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find(
                      "sections[0].on holds section 7; the boom has 6 sections (boom.sections)"),
                  std::string::npos)
            << e.what();
    }
    EXPECT_NO_THROW((void)sim::parse_scenario(text, model::PlantParams{}, "s.toml", 7));
}

// The command line, as an operator checks a configuration before installing it.
TEST(CheckConfig, RefusesWhatStartUpRefuses) {
    const std::string dir = test::make_temp_dir();
    auto check = [&](const std::string& text, std::string& err) {
        std::ofstream(dir + "/c.toml") << text;
        std::string out;
        return test::run_command({SPRAYD_BIN_DIR "/sprayd", "--check-config", dir + "/c.toml"},
                                 &out, &err, dir);
    };
    std::string err;
    EXPECT_EQ(check("[safety]\nsignal_max_bar = 6.0\n", err), 1);
    EXPECT_NE(err.find("safety.signal_max_bar is 6; must be above"), std::string::npos) << err;
    EXPECT_EQ(check("[daemon]\nsocket = \"/tmp/" + std::string(200, 's') + "\"\n", err), 1);
    EXPECT_NE(err.find("daemon.socket is 205 characters long"), std::string::npos) << err;
    std::ofstream(dir + "/s.toml") << "[[sections]]\nt_s = 0\non = [7]\n";
    EXPECT_EQ(check("[plant_io]\nscenario = \"" + dir + "/s.toml\"\n", err), 1);
    EXPECT_NE(err.find("sections[0].on holds section 7; the boom has 6"), std::string::npos) << err;
    EXPECT_EQ(check("[boom]\nsections = 8\nnozzles_per_section = 6\n[plant_io]\nscenario = \"" +
                        dir + "/s.toml\"\n",
                    err),
              0)
        << err;
    std::filesystem::remove_all(dir);
}

TEST(CheckConfig, StartUpRefusesASocketPathTooLongOnTheCommandLine) {
    const std::string dir = test::make_temp_dir();
    std::string out, err;
    const std::string socket = dir + "/" + std::string(150, 's');
    EXPECT_EQ(test::run_command({SPRAYD_BIN_DIR "/sprayd", "--sim", "--no-rt", "--socket", socket,
                                 "--db", dir + "/h.db"},
                                &out, &err, dir),
              1);
    EXPECT_NE(err.find("--socket is " + std::to_string(socket.size()) + " characters long"),
              std::string::npos)
        << err;
    std::filesystem::remove_all(dir);
}
