// End to end: what a new user, a technician and an administrator meet on the first day, against
// the real daemon: the simulator's first screen, the log's level, the paths given on the
// command line.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "daemon_process.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::Raw;

namespace {
json status(Raw& r) {
    return r.reply("{\"class\":\"status\"}\n");
}
bool has_alarm(const json& st, const std::string& code) {
    for (const auto& a : st["alarms"])
        if (a["code"] == code) return true;
    return false;
}
}  // namespace

TEST(Field, TheSimulatorWithoutAScenarioStartsWithoutAFalseAlarm) {
    // sprayd --sim and nothing else: no scenario gives a speed, and none is typed yet.
    DaemonProcess d;
    Raw r(d.socket());
    r.line();
    std::this_thread::sleep_for(1500ms);  // past every source's staleness
    json st = status(r);
    EXPECT_FALSE(has_alarm(st, "speed_fallback")) << st["alarms"].dump();
    EXPECT_EQ(st["speed_source"], "none");
    ASSERT_EQ(r.reply("{\"class\":\"set_speed\",\"kmh\":6}\n").value("ok", false), true);
    std::this_thread::sleep_for(300ms);
    st = status(r);
    EXPECT_EQ(st["speed_source"], "fixed");
    EXPECT_NEAR(st["speed_kmh"].get<double>(), 6.0, 1e-9);
    EXPECT_FALSE(has_alarm(st, "speed_fallback")) << st["alarms"].dump();
}

TEST(Field, ATypoInTheSocketPathIsRefusedNotMadeIntoDirectories) {
    const std::string dir = sprayd::test::make_temp_dir();
    std::string out, err;
    EXPECT_EQ(
        sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--sim", "--no-rt", "--socket",
                                   dir + "/rnu/sprayd/sprayd.sock", "--db", dir + "/history.db"},
                                  &out, &err, dir),
        1);
    EXPECT_NE(err.find(dir + "/rnu does not exist"), std::string::npos) << err;
    EXPECT_NE(err.find("only the last directory"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir + "/rnu"));
    std::filesystem::remove_all(dir);
}

TEST(Field, TheLastDirectoryOfTheSocketAndTheDatabaseIsMadeAndSaidSo) {
    const std::string dir = sprayd::test::make_temp_dir();
    std::string out, err;
    // Two seconds of running, then timeout's SIGTERM: the safe stop, exit 0.
    EXPECT_EQ(
        sprayd::test::run_command(
            {"timeout", "--preserve-status", "2", SPRAYD_BIN_DIR "/sprayd", "--sim", "--no-rt",
             "--socket", dir + "/run/sprayd.sock", "--db", dir + "/state/history.db"},
            &out, &err, dir),
        0)
        << err;
    EXPECT_NE(err.find("made the directory " + dir + "/run for the control socket"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("made the directory " + dir + "/state for the history"), std::string::npos)
        << err;
    struct stat st {};
    ASSERT_EQ(::stat((dir + "/run").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 07777, 0755u);
    EXPECT_TRUE(std::filesystem::exists(dir + "/state/history.db"));
    std::filesystem::remove_all(dir);
}

TEST(Field, ATypoInTheDatabasePathMakesNoDirectoriesAndIsNamed) {
    const std::string dir = sprayd::test::make_temp_dir();
    DaemonProcess d("", {}, {}, dir + "/vra/lib/sprayd/history.db");
    Raw r(d.socket());
    r.line();
    const json st = status(r);
    EXPECT_FALSE(std::filesystem::exists(dir + "/vra"));
    EXPECT_NE(d.log().find(dir + "/vra/lib does not exist"), std::string::npos) << d.log();
    EXPECT_EQ(st["history"].value("ok", true), false) << st["history"].dump();
    std::filesystem::remove_all(dir);
}

TEST(Field, LogLevelLeavesOutTheLessImportantMessages) {
    DaemonProcess quiet("", {"--log-level", "warning"});
    DaemonProcess chatty;
    for (DaemonProcess* d : {&quiet, &chatty}) {
        Raw r(d->socket());
        r.line();
        r.reply("{\"class\":\"set_mode\",\"mode\":\"manual\"}\n");  // an info message
    }
    std::this_thread::sleep_for(200ms);
    EXPECT_NE(chatty.log().find("mode manual by"), std::string::npos) << chatty.log();
    EXPECT_EQ(quiet.log().find("mode manual by"), std::string::npos) << quiet.log();
    EXPECT_EQ(quiet.log().find("serving "), std::string::npos) << quiet.log();
    std::string out, err;
    EXPECT_NE(
        sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--log-level", "loud"}, &out, &err),
        0);
    EXPECT_NE((out + err).find("--log-level"), std::string::npos) << out << err;
}
