// End to end: spraytop in a tmux terminal against the real sprayd on the simulated sprayer.
// Keys go in with `tmux send-keys`; what a person would read comes out of `capture-pane -p`,
// and the daemon's own status says whether the request really arrived.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <memory>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::make_temp_dir;
using sprayd::test::run_command;

namespace {

bool have_tmux() {
    return run_command({"tmux", "-V"}) == 0;
}

// One tmux server of its own (its socket in a temporary directory), one session running
// spraytop. The socket spraytop is given is a symbolic link, so that a restarted daemon in a new
// directory is found at the same path.
class Screen {
  public:
    Screen(const std::string& daemon_socket, int width, int height) : dir_(make_temp_dir()) {
        link_ = dir_ + "/sprayd.sock";
        point_at(daemon_socket);
        const std::string command = "env LANG=C.UTF-8 LC_ALL=C.UTF-8 TZ=UTC " SPRAYD_BIN_DIR
                                    "/spraytop --socket " +
                                    link_ + " 2>" + dir_ + "/spraytop.err";
        const int rc = tmux({"new-session", "-d", "-s", "top", "-x", std::to_string(width), "-y",
                             std::to_string(height), command});
        if (rc != 0) throw std::runtime_error("tmux new-session failed");
    }
    ~Screen() {
        tmux({"kill-server"});
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    void point_at(const std::string& daemon_socket) {
        std::error_code ec;
        std::filesystem::remove(link_, ec);
        std::filesystem::create_symlink(daemon_socket, link_);
    }
    int tmux(std::vector<std::string> args) {
        args.insert(args.begin(), {"tmux", "-S", dir_ + "/tmux.sock", "-f", "/dev/null"});
        return run_command(args, &last_out_, nullptr, dir_);
    }
    std::string capture() {
        tmux({"capture-pane", "-p", "-t", "top"});
        return last_out_;
    }
    void keys(const std::vector<std::string>& keys) {
        for (const auto& k : keys) {
            tmux({"send-keys", "-t", "top", k});
            std::this_thread::sleep_for(30ms);  // as a person types: one key at a time
        }
    }
    void resize(int width, int height) {
        tmux({"resize-window", "-t", "top", "-x", std::to_string(width), "-y",
              std::to_string(height)});
    }
    bool running() { return tmux({"has-session", "-t", "top"}) == 0; }
    /// Waits until the screen shows every one of `texts`; returns the last capture.
    ::testing::AssertionResult shows(const std::vector<std::string>& texts,
                                     std::chrono::milliseconds timeout = 10s) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        std::string screen;
        for (;;) {
            screen = capture();
            bool all = true;
            for (const auto& t : texts)
                all = all && screen.find(t) != std::string::npos;
            if (all) return ::testing::AssertionSuccess();
            if (std::chrono::steady_clock::now() > deadline) break;
            std::this_thread::sleep_for(100ms);
        }
        std::string wanted;
        for (const auto& t : texts)
            wanted += " \"" + t + "\"";
        return ::testing::AssertionFailure() << "the screen never showed" << wanted << ":\n"
                                             << screen;
    }
    ::testing::AssertionResult hides(const std::string& text,
                                     std::chrono::milliseconds timeout = 10s) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        std::string screen;
        do {
            screen = capture();
            if (screen.find(text) == std::string::npos) return ::testing::AssertionSuccess();
            std::this_thread::sleep_for(100ms);
        } while (std::chrono::steady_clock::now() < deadline);
        return ::testing::AssertionFailure() << "the screen still shows \"" << text << "\":\n"
                                             << screen;
    }
    static int widest_line(const std::string& screen) {
        int widest = 0, current = 0;
        for (std::size_t i = 0; i < screen.size(); ++i) {
            if (screen[i] == '\n') {
                widest = std::max(widest, current);
                current = 0;
            } else if ((static_cast<unsigned char>(screen[i]) & 0xC0) != 0x80) {
                ++current;  // count code points, not bytes
            }
        }
        return std::max(widest, current);
    }

  private:
    std::string dir_, link_, last_out_;
};

// The shipped configuration with gpsd first and no gpsd to be found (port 9 on loopback has no
// listener): the speed falls back at once and the alarm says so, which these tests look for.
std::string config_without_gps() {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto replace = [&text](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        if (at == std::string::npos) throw std::runtime_error("etc/sprayd.toml has no " + from);
        text.replace(at, from.size(), to);
    };
    replace("order = [\"sim\", \"fixed\"]", "order = [\"gpsd\", \"fixed\"]");
    replace("port = 2947", "port = 9");
    return text;
}

json status(const DaemonProcess& d) {
    sprayd::tui::Client c(d.socket());
    return c.request({{"class", "status"}});
}

// The daemon applies a write at its next period: wait a little for the status to agree.
template <typename Check>
bool eventually(const DaemonProcess& d, Check check) {
    for (int i = 0; i < 50; ++i) {
        if (check(status(d))) return true;
        std::this_thread::sleep_for(50ms);
    }
    return false;
}

}  // namespace

TEST(E2E, OperatorSetsPressureRateSectionAndIsRefusedAnUnstableGain) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d(config_without_gps());
    Screen s(d.socket(), 80, 24);
    // gpsd is preferred and not there: an alarm says so at once.
    ASSERT_TRUE(s.shows({"sprayd 0.1.0", " OFF ", "ALARM speed_fallback: The preferred speed",
                         "Space acknowledges", "? Help", "q Quit"}));
    EXPECT_EQ(Screen::widest_line(s.capture()), 80);
    s.keys({"Space"});
    ASSERT_TRUE(s.shows({"alarm (acknowledged) speed_fallback"}));

    // Pressure mode, and 3 bar typed in.
    s.keys({"p"});
    ASSERT_TRUE(s.shows({" PRESSURE ", "mode pressure"}));
    s.keys({"s"});
    ASSERT_TRUE(s.shows({"set-point in bar (1.00 to 5.00): _", "Enter sends, Esc cancels"}));
    s.keys({"3", "Enter"});
    ASSERT_TRUE(s.shows({"set-point 3.00 bar"}));
    EXPECT_TRUE(eventually(d, [](const json& st) {
        return st["mode"] == "pressure" && st["pressure_setpoint_bar"] == 3.0;
    }));
    // The range is sprayd's, shown while typing; what it refuses is shown in its words, as
    // sprayctl shows them.
    s.keys({"s", "6"});
    ASSERT_TRUE(s.shows({"set-point in bar (1.00 to 5.00): 6_"}));
    s.keys({"Enter"});
    ASSERT_TRUE(s.shows({"set-point 6.00 bar refused: pressure 6 bar is outside the allowed range"}));

    // Rate mode.
    s.keys({"r"});
    ASSERT_TRUE(s.shows({" RATE ", "mode rate"}));
    EXPECT_TRUE(eventually(d, [](const json& st) { return st["mode"] == "rate"; }));

    // Section 3 on (it starts with all closed), then all on. In rate mode without a speed the
    // boom stays closed: the sections are drawn asked for, (n), not open.
    s.keys({"3"});
    ASSERT_TRUE(s.shows({" 1  2 (3) 4  5  6", "section 3 on; open: 3"}));
    EXPECT_TRUE(eventually(d, [](const json& st) { return st["sections"][2] == true; }));
    s.keys({"a"});
    ASSERT_TRUE(s.shows({"(1)(2)(3)(4)(5)(6)", "0/6 open: stopped"}));
    // A set-point typed in rate mode is refused, saying what to do.
    s.keys({"s"});
    ASSERT_TRUE(s.shows({"in rate mode the pressure follows the speed"}));
    // Back in pressure mode the valves open.
    s.keys({"p"});
    ASSERT_TRUE(s.shows({"[1][2][3][4][5][6]", "6/6 open, 48 nozzles"}));
    s.keys({"r"});
    ASSERT_TRUE(s.shows({" RATE "}));

    // The gains editor: E = 7 is beyond the bound for the 0.23 s delay; sprayd refuses, and
    // spraytop asks before forcing it. No: nothing changes.
    s.keys({"g"});
    ASSERT_TRUE(s.shows({"gains of the paper's controller", "E must stay below 6.8295 1/s"}));
    s.keys({"7"});
    ASSERT_TRUE(s.shows({"E = 7 is BEYOND the bound by 0.17"}));
    s.keys({"Enter"});
    ASSERT_TRUE(s.shows({"sprayd refused: E = 7 is not below 6.82955", "(Theorem 2, E <",
                         "Apply anyway, beyond the bound?", "y: yes, force it",
                         "y Apply anyway (force, recorded)"}));
    s.keys({"n", "Escape"});
    ASSERT_TRUE(s.hides("gains of the paper's controller"));
    EXPECT_EQ(status(d)["gains"]["E"], 1.6);

    // A stable E goes through.
    s.keys({"g", "2", "Enter"});
    ASSERT_TRUE(s.shows({"gains E=2 a=10 hhat=0 applied"}));
    EXPECT_EQ(status(d)["gains"]["E"], 2.0);

    // q quits; sprayd goes on.
    s.keys({"q"});
    for (int i = 0; i < 50 && s.running(); ++i)
        std::this_thread::sleep_for(100ms);
    EXPECT_FALSE(s.running());
    EXPECT_EQ(status(d)["mode"], "rate");
}

TEST(E2E, FitsEightyByTwentyFourAndTwoHundredBySixtyAndSaysWhenTooSmall) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d(config_without_gps());
    Screen s(d.socket(), 200, 60);
    ASSERT_TRUE(
        s.shows({"simulated sprayer", "ALARM speed_fallback", "sprayed", "latency", "v Span"}));
    EXPECT_EQ(Screen::widest_line(s.capture()), 200);
    s.resize(70, 20);
    ASSERT_TRUE(s.shows({"terminal too small", "70x20; spraytop needs at least 80x24"}));
    s.resize(80, 24);
    ASSERT_TRUE(s.shows({"speed_fallback", "? Help", "RT"}));
    ASSERT_TRUE(s.hides("terminal too small"));
    const std::string screen = s.capture();
    EXPECT_EQ(Screen::widest_line(screen), 80);
    EXPECT_EQ(screen.find("simulated sprayer"), std::string::npos);  // that is for wide ones
    EXPECT_NE(screen.substr(0, screen.find('\n')).find(" SIMULATOR "), std::string::npos)
        << screen;  // in the top bar
}

TEST(E2E, DaemonKilledShowsDisconnectedAndRestartedReconnects) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    auto d = std::make_unique<DaemonProcess>(config_without_gps());
    Screen s(d->socket(), 80, 24);
    ASSERT_TRUE(s.shows({"sprayd 0.1.0", "connected to sprayd"}));
    d->stop(SIGKILL);
    ASSERT_TRUE(
        s.shows({"DISCONNECTED from sprayd, retrying every second", "lost the connection"}));
    s.keys({"p"});
    ASSERT_TRUE(s.shows({"mode pressure not sent: not connected to sprayd"}));

    d = std::make_unique<DaemonProcess>(config_without_gps());
    s.point_at(d->socket());
    ASSERT_TRUE(s.shows({"reconnected to sprayd", "sprayd 0.1.0", "speed_fallback"}));
    ASSERT_TRUE(s.hides("DISCONNECTED"));
    s.keys({"p"});
    ASSERT_TRUE(s.shows({" PRESSURE "}));
    EXPECT_TRUE(eventually(*d, [](const json& st) { return st["mode"] == "pressure"; }));
}
