// systemd integration: READY=1, STATUS= and WATCHDOG=1 on a NOTIFY_SOCKET of our own, and the
// watchdog withheld while the control loop is stalled.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"

using namespace std::chrono;
using sprayd::test::DaemonProcess;

namespace {
struct Note {
    double t;  // seconds since the daemon was started
    std::string text;
};

struct NotifySocket {
    NotifySocket() : dir(sprayd::test::make_temp_dir()) {
        path = dir + "/notify.sock";
        fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
        EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    }
    ~NotifySocket() {
        ::close(fd);
        std::filesystem::remove_all(dir);
    }
    std::vector<Note> collect(double seconds, steady_clock::time_point t0) {
        std::vector<Note> notes;
        const auto end =
            steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(seconds));
        while (steady_clock::now() < end) {
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, 20) <= 0) continue;
            char buf[4096];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            if (n <= 0) continue;
            const double t = duration<double>(steady_clock::now() - t0).count();
            std::string msg(buf, static_cast<std::size_t>(n));
            // One datagram may carry several assignments, one per line.
            std::size_t start = 0;
            while (start < msg.size()) {
                auto nl = msg.find('\n', start);
                if (nl == std::string::npos) nl = msg.size();
                notes.push_back({t, msg.substr(start, nl - start)});
                start = nl + 1;
            }
        }
        return notes;
    }
    std::string dir, path;
    int fd;
};
}  // namespace

TEST(Notify, ReadyStatusAndWatchdogWithheldDuringAStall) {
    NotifySocket ns;
    const std::string scenario = ns.dir + "/stall.toml";
    std::ofstream(scenario)
        << "name = \"stall\"\n[[fault]]\nt_s = 1.5\nduration_s = 1.0\nkind = \"rt_stall\"\n";
    const auto t0 = steady_clock::now();
    DaemonProcess d("[daemon]\nstatus_period_s = 0.2\n", {"--scenario", scenario},
                    {"NOTIFY_SOCKET=" + ns.path, "WATCHDOG_USEC=200000"});
    const auto notes = ns.collect(4.0, t0);
    bool ready = false, status = false;
    std::vector<double> wd;
    for (const auto& n : notes) {
        if (n.text == "READY=1") ready = true;
        // The simulated sprayer says so in `systemctl status` too.
        if (n.text.rfind("STATUS=SIMULATOR, mode off", 0) == 0) status = true;
        if (n.text == "WATCHDOG=1") wd.push_back(n.t);
    }
    EXPECT_TRUE(ready);
    EXPECT_TRUE(status);
    ASSERT_GE(wd.size(), 10u);
    // Every WatchdogSec/2 = 100 ms while the loop runs; a gap of about the stall's length.
    double longest = 0, longest_at = 0;
    int regular = 0;
    for (std::size_t i = 1; i < wd.size(); ++i) {
        const double gap = wd[i] - wd[i - 1];
        if (gap > longest) {
            longest = gap;
            longest_at = wd[i - 1];
        }
        if (gap > 0.07 && gap < 0.13) ++regular;
    }
    EXPECT_GT(regular, static_cast<int>(wd.size()) / 2);
    EXPECT_GT(longest, 0.8);
    EXPECT_LT(longest, 1.4);
    EXPECT_GT(longest_at, 1.2);
    EXPECT_LT(longest_at, 2.2);
    EXPECT_GT(wd.back(), longest_at + longest);  // and it comes back
    EXPECT_NE(d.log().find("control loop stalled"), std::string::npos);
}

TEST(Notify, TheWaitForTheCanAdapterIsInTheUnitsStatus) {
    // No CAN on this machine: the interface never comes, the wait is bounded and said.
    NotifySocket ns;
    const std::string dir = ns.dir;
    std::ofstream(dir + "/can.toml")
        << "[plant_io]\nbackend = \"can\"\n[can]\ninterface = \"can7\"\ninterface_wait_s = 1.0\n";
    ::setenv("NOTIFY_SOCKET", ns.path.c_str(), 1);
    const auto t0 = steady_clock::now();
    int rc = -1;
    std::string err;
    std::thread run([&] {
        rc = sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--no-rt", "--config",
                                        dir + "/can.toml", "--socket", dir + "/s.sock", "--db",
                                        dir + "/h.db"},
                                       nullptr, &err, dir);
    });
    const auto notes = ns.collect(2.5, t0);
    run.join();
    ::unsetenv("NOTIFY_SOCKET");
    const double gave_up_s = duration<double>(steady_clock::now() - t0).count();
    EXPECT_EQ(rc, 1) << err;
    std::vector<std::string> waiting;
    bool ready = false;
    for (const auto& n : notes) {
        if (n.text.rfind("STATUS=waiting for CAN interface can7 (", 0) == 0)
            waiting.push_back(n.text);
        if (n.text == "READY=1") ready = true;
    }
    EXPECT_FALSE(ready);
    ASSERT_GE(waiting.size(), 2u);  // every 250 ms of the second
    EXPECT_EQ(waiting.front(), "STATUS=waiting for CAN interface can7 (0 s of 1 s)");
    EXPECT_EQ(waiting.back(), "STATUS=waiting for CAN interface can7 (1 s of 1 s)");
    EXPECT_GT(gave_up_s, 0.9);
    EXPECT_NE(err.find("waited 1 s for it"), std::string::npos) << err;
}
