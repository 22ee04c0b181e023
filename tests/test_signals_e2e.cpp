// The real sprayd and the signals it may get: SIGHUP is the reload request and never stops it;
// every other signal that would end the process goes through the safe stop (sections closed,
// the "stopped" line, socket and -wal removed, the shutdown in the history), with a non-zero
// exit status for the unexpected ones so that systemd starts it again.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::tui::Client;

namespace {
// The newest event of `kind` in the history, as "old -> new".
std::string last_event(const std::string& db, const std::string& kind) {
    sqlite3* h = nullptr;
    std::string out;
    if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
        sqlite3_stmt* st = nullptr;
        sqlite3_prepare_v2(h,
                           "SELECT coalesce(old,''), coalesce(new,'') FROM events WHERE kind = ?1 "
                           "ORDER BY id DESC LIMIT 1",
                           -1, &st, nullptr);
        sqlite3_bind_text(st, 1, kind.c_str(), -1, SQLITE_TRANSIENT);
        if (sqlite3_step(st) == SQLITE_ROW)
            out = std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0))) + " -> " +
                  reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
        sqlite3_finalize(st);
    }
    sqlite3_close(h);
    return out;
}

// Sections open in manual mode, the valve jogging: what the safe stop must undo.
void open_the_boom(const std::string& socket) {
    Client c(socket);
    ASSERT_EQ(c.request({{"class", "set_section"}, {"section", 1}, {"on", true}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_mode"}, {"mode", "manual"}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "jog"}, {"direction", "close"}, {"ms", 3000}})["ok"], true);
}

void expect_safe_stop(DaemonProcess& d, int sig, int want_status) {
    const std::string db = d.db();
    ASSERT_TRUE(std::filesystem::exists(db + "-wal"));  // so that its removal means something
    EXPECT_EQ(d.stop(sig), want_status) << d.log();
    const std::string log = d.log();
    EXPECT_NE(log.find("stopping on " + std::string("SIG") + sigabbrev_np(sig)), std::string::npos)
        << log;
    EXPECT_NE(log.find("stopped: valve holding, sections closed"), std::string::npos) << log;
    EXPECT_FALSE(std::filesystem::exists(d.socket()));
    EXPECT_FALSE(std::filesystem::exists(db + "-wal"));
    EXPECT_EQ(last_event(db, "shutdown"), "manual -> valve holding, sections closed");
}
}  // namespace

TEST(Signals, HangupIsAReloadRequestAndNeverStops) {
    DaemonProcess d;
    open_the_boom(d.socket());
    for (int k = 0; k < 3; ++k)
        ASSERT_EQ(::kill(d.pid(), SIGHUP), 0);
    std::this_thread::sleep_for(300ms);
    Client c(d.socket());
    const json st = c.request({{"class", "status"}});
    EXPECT_EQ(st["mode"], "manual");  // nothing changed
    EXPECT_EQ(st["sections"][0], true);
    EXPECT_NE(d.log().find("SIGHUP: reloading the configuration"), std::string::npos) << d.log();
    EXPECT_NE(d.log().find("has no change"), std::string::npos) << d.log();
    expect_safe_stop(d, SIGTERM, 0);
}

namespace {
template <class F>
bool eventually(F&& ok) {
    for (int i = 0; i < 200; ++i) {
        if (ok()) return true;
        std::this_thread::sleep_for(20ms);
    }
    return false;
}
}  // namespace

TEST(Signals, HangupAppliesWhatCanChangeLiveNamesTheRestAndKeepsAnInvalidFile) {
    const std::string base = "[gains]\nh_max_s = 0.23\n[history]\nmax_backlog_s = 600\n";
    DaemonProcess d(base);
    const std::string file = d.dir() + "/sprayd.toml";
    Client c(d.socket());
    const double e_max0 = c.request({{"class", "status"}})["gain_bound"]["E_max"].get<double>();
    // A delay bound that can change live, and the history's backlog that cannot.
    std::ofstream(file) << "[gains]\nh_max_s = 0.3\n[history]\nmax_backlog_s = 300\n";
    ASSERT_EQ(::kill(d.pid(), SIGHUP), 0);
    ASSERT_TRUE(eventually([&] { return d.log().find("reload: applied") != std::string::npos; }))
        << d.log();
    json st = c.request({{"class", "status"}});
    EXPECT_LT(st["gain_bound"]["E_max"].get<double>(), e_max0);  // pi/(2 h_max): smaller
    EXPECT_NE(d.log().find("reload: applied gains.h_max_s = 0.3 (was 0.23)"), std::string::npos)
        << d.log();
    EXPECT_NE(d.log().find("applied only by a restart (systemctl restart sprayd): "
                           "history.max_backlog_s"),
              std::string::npos)
        << d.log();
    // Recorded in the history (committed within the writer's interval).
    EXPECT_TRUE(eventually([&] { return last_event(d.db(), "config") == " -> reloaded"; }))
        << last_event(d.db(), "config");
    // An invalid file: the running configuration stays, and the log says why.
    std::ofstream(file) << "[gains]\nh_max_s = -1\n";
    ASSERT_EQ(::kill(d.pid(), SIGHUP), 0);
    ASSERT_TRUE(eventually([&] {
        return d.log().find("reload: the configuration was not changed") != std::string::npos;
    }))
        << d.log();
    EXPECT_NE(d.log().find("gains.h_max_s"), std::string::npos);
    st = c.request({{"class", "status"}});
    EXPECT_NEAR(st["gain_bound"]["E_max"].get<double>(), 3.14159265 / (2 * 0.3), 1e-3);
    EXPECT_EQ(st["mode"], "off");
    EXPECT_EQ(d.stop(SIGTERM), 0);
}

TEST(Signals, TermAndIntStopSafelyWithStatusZero) {
    for (int sig : {SIGTERM, SIGINT}) {
        DaemonProcess d;
        open_the_boom(d.socket());
        std::this_thread::sleep_for(100ms);
        expect_safe_stop(d, sig, 0);
    }
}

// A stop that comes right after a mode change records the mode the loop was in, not the one of
// the last sample the io thread had taken (the loop's last samples are taken before the record).
TEST(Signals, AStopRightAfterAModeChangeRecordsTheNewMode) {
    for (int k = 0; k < 3; ++k) {
        DaemonProcess d;
        open_the_boom(d.socket());
        expect_safe_stop(d, SIGTERM, 0);
    }
}

TEST(Signals, UnexpectedSignalsStopSafelyWithAFailureStatus) {
    for (int sig : {SIGUSR1, SIGUSR2, SIGALRM, SIGQUIT}) {
        DaemonProcess d;
        open_the_boom(d.socket());
        std::this_thread::sleep_for(100ms);
        expect_safe_stop(d, sig, 128 + sig);
    }
}
