// Abuse against the real daemon: floods, crowds and hostile input. For each, the control loop
// keeps its period (missed periods from `status`), the daemon's resident memory stays bounded
// (VmRSS from /proc) and the history loses nothing (rows_dropped, and the rows in the file).
// Each prints its figures; docs/BENCHMARKS.md quotes them.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include "daemon_process.hpp"
#include "history/sqlite.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::Raw;

namespace {
long rss_kib(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string key;
    while (in >> key) {
        if (key == "VmRSS:") {
            long v = 0;
            in >> v;
            return v;
        }
        in.ignore(1 << 12, '\n');
    }
    return -1;
}

// What the loop and the history did over an abuse, from two status replies; `idle` is the
// share of periods the loop missed over a second before it, the machine's own rate.
struct Window {
    json before, after;
    double idle = 0.0;
    long rss_before_kib = 0;
    double cycles() const {
        return after["rt"]["cycles"].get<double>() - before["rt"]["cycles"].get<double>();
    }
    double missed() const {
        return after["rt"]["overruns"].get<double>() - before["rt"]["overruns"].get<double>();
    }
};

json status(Raw& r) {
    r.send("{\"class\":\"status\"}\n");
    for (int i = 0; i < 100; ++i) {
        const json j = json::parse(r.line(), nullptr, false);
        if (j.is_object() && j.value("class", "") == "status") return j;
    }
    return json::object();
}

// A second of nothing, then the window starts.
Window start_window(Raw& r, pid_t r_pid) {
    const json a = status(r);
    std::this_thread::sleep_for(1s);
    Window w{status(r), {}, 0.0, rss_kib(r_pid)};
    const double c = w.before["rt"]["cycles"].get<double>() - a["rt"]["cycles"].get<double>();
    const double m =
        w.before["rt"]["overruns"].get<double>() - a["rt"]["overruns"].get<double>();
    w.idle = c > 0 ? m / c : 0.0;
    return w;
}

constexpr long kGrowthLimitKiB = 4 * 1024;  // over one abuse

// Under AddressSanitizer freed memory waits in a quarantine (256 MiB by default) before it is
// reused, so the resident size measures the sanitizer, not sprayd; leaks are its own report.
#ifdef __SANITIZE_ADDRESS__
constexpr bool kResidentSizeMeans = false;
#else
constexpr bool kResidentSizeMeans = true;
#endif

// The loop kept its period, nothing was dropped, the file holds the samples of the window.
void expect_unharmed(const DaemonProcess& d, const Window& w, long rss_limit_kib,
                     const char* what) {
    const long rss = rss_kib(d.pid());
    std::printf("%s: missed %.0f of %.0f periods, VmRSS %ld KiB\n", what, w.missed(), w.cycles(),
                rss);
    std::printf("%s: idle rate before it %.1f %%\n", what, 100.0 * w.idle);
    // Within the machine's own rate (a loaded machine misses periods with no abuse at all).
    EXPECT_LT(w.missed(), (2.0 * w.idle + 0.05) * w.cycles()) << what;
    EXPECT_GT(rss, 0);
    if (kResidentSizeMeans) {
        EXPECT_LT(rss, rss_limit_kib) << what;
        EXPECT_LT(rss - w.rss_before_kib, kGrowthLimitKiB)
            << what << ": grew from " << w.rss_before_kib;
    }
    ASSERT_TRUE(w.after.contains("history")) << w.after.dump();
    EXPECT_EQ(w.after["history"]["rows_dropped"], 0) << what;
}

// The samples stored between two loop times: the file, read after the writer caught up.
void expect_samples_kept(const DaemonProcess& d, const Window& w) {
    std::this_thread::sleep_for(1500ms);  // the writer commits about once a second
    sprayd::history::Db db(d.db(), SQLITE_OPEN_READONLY);
    const double span_s =
        w.after["uptime_s"].get<double>() - w.before["uptime_s"].get<double>();
    const auto n = db.scalar_int("SELECT count(*) FROM samples");
    const double hz = w.after["history"]["sample_hz"].get<double>();
    // Every stored-sample slot of the daemon's life, less at most one for each 1/hz of
    // periods the loop itself missed.
    const double expected = w.after["uptime_s"].get<double>() * hz -
                            w.after["rt"]["overruns"].get<double>() * hz / 1000.0;
    std::printf("samples in the file: %lld over %.1f s of abuse (%.0f expected in all)\n",
                static_cast<long long>(n), span_s, expected);
    EXPECT_GE(static_cast<double>(n), 0.97 * expected);
}

// The loop as the shipped unit runs it (SCHED_FIFO): what the abuse must not disturb is the
// real-time loop, not a normal thread competing for a loaded machine.
DaemonProcess realtime_daemon() {
    if (::geteuid() != 0) return DaemonProcess();
    return DaemonProcess("", {}, {}, "", {}, true);
}

// With mlockall every mapped page is resident, each thread's stack included: the daemon idles
// at about 39 MiB so (9 MiB with --no-rt).
constexpr long kRssLimitKiB = 48 * 1024;
}  // namespace

TEST(Abuse, HostileInputIsRefusedAndCostsNothing) {
    DaemonProcess d = realtime_daemon();
    Raw r(d.socket());
    r.line();
    Window w = start_window(r, d.pid());
    const long rss0 = rss_kib(d.pid());
    // A 100 MiB line with no newline: discarded as it comes, never held.
    {
        Raw big(d.socket());
        big.line();
        const std::string chunk(1 << 20, 'x');
        for (int i = 0; i < 100; ++i)
            big.send(chunk);
        big.send("\n");
        EXPECT_EQ(json::parse(big.line(), nullptr, false).value("code", ""), "line_too_long");
    }
    const std::vector<std::string> lines = {
        "{\"class\":\"status\",\"x\":\"\xff\xfe\"}",            // invalid UTF-8
        std::string(2000, '[') + std::string(2000, ']'),        // deeply nested
        "{\"class\":\"set_pressure\",\"bar\":NaN}",             // not JSON
        "{\"class\":\"set_pressure\",\"bar\":1e308}",           // out of range
        "{\"class\":\"set_pressure\",\"bar\":-1e308}",
        "{\"class\":\"set_pressure\",\"bar\":123456789012345678901234567890}",
        "{\"class\":\"set_rate\",\"lha\":Infinity}",
        "{\"class\":\"set_section\",\"section\":-1,\"on\":true}",
        "{\"class\":\"set_section\",\"section\":0,\"on\":true}",
        "{\"class\":\"set_section\",\"section\":1000,\"on\":true}",
        "{\"class\":\"set_section\",\"section\":2147483648,\"on\":true}",
        "{\"class\":\"watch\",\"hz\":1e-300}",
        "{\"class\":\"watch\",\"count\":1e308}",
        "{\"class\":\"export\",\"table\":\"samples\",\"from\":1e308}",
    };
    for (const auto& l : lines) {
        const json j = r.reply(l + "\n");
        EXPECT_EQ(j.value("class", ""), "error") << l.substr(0, 80) << " -> " << j.dump();
    }
    std::string name = "\"quoted\"\nnew line <6>fake journal line é ü 中";
    while (name.size() < 4000)
        name += name;
    const json job = r.reply(json{{"class", "job"}, {"action", "start"}, {"name", name}}.dump() +
                             "\n");
    // Refused: over 100 characters (bad_value), or with its escapes over 4096 bytes.
    EXPECT_EQ(job.value("class", ""), "error") << job.dump();
    w.after = status(r);
    EXPECT_EQ(w.after["mode"], "off") << "no hostile request changed anything";
    EXPECT_EQ(w.after["sections"], json::array({false, false, false, false, false, false}));
    std::printf("VmRSS before %ld KiB\n", rss0);
    expect_unharmed(d, w, kRssLimitKiB, "hostile input");
}

TEST(Abuse, TenThousandConnectsAndDisconnects) {
    DaemonProcess d = realtime_daemon();
    Raw r(d.socket());
    r.line();
    Window w = start_window(r, d.pid());
    const auto t0 = std::chrono::steady_clock::now();
    int connected = 0;
    for (int i = 0; i < 10000; ++i) {
        const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", d.socket().c_str());
        if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) ++connected;
        ::close(fd);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("10000 connects in %.2f s (%d accepted by the kernel)\n", s, connected);
    EXPECT_EQ(connected, 10000);
    // The daemon may still be taking the last of them from the kernel's backlog (each peer is
    // looked up off the io thread, one after the other): every one must be let go, however
    // loaded the machine, within a bound.
    const auto t1 = std::chrono::steady_clock::now();
    do {
        std::this_thread::sleep_for(100ms);
        w.after = status(r);
    } while (w.after.value("clients", -1) != 1 && std::chrono::steady_clock::now() - t1 < 10s);
    std::printf("all let go %.2f s after the last close\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    EXPECT_EQ(w.after["clients"], 1) << "every closed connection was let go";
    // The machine's own rate, taken on both sides of the storm: on a shared machine it moves
    // from second to second, and one second before is not enough to judge a storm of one or
    // two. The storm must still cost no more than what the machine does on its own then.
    const json quiet0 = status(r);
    std::this_thread::sleep_for(2s);
    const json quiet1 = status(r);
    const double qc = quiet1["rt"]["cycles"].get<double>() - quiet0["rt"]["cycles"].get<double>();
    const double qm =
        quiet1["rt"]["overruns"].get<double>() - quiet0["rt"]["overruns"].get<double>();
    std::printf("idle rate after the storm %.1f %%\n", qc > 0 ? 100.0 * qm / qc : 0.0);
    if (qc > 0) w.idle = std::max(w.idle, qm / qc);
    expect_unharmed(d, w, kRssLimitKiB, "10000 connects");
}

// 10 000 status requests a second from one client, reading its replies; the suite runs it for
// 2 s, SPRAYD_ABUSE_SECONDS=10 for the figure in docs/BENCHMARKS.md.
TEST(Abuse, TenThousandRequestsASecondFromOneClient) {
    const char* env = std::getenv("SPRAYD_ABUSE_SECONDS");
    const double seconds = env ? std::atof(env) : 2.0;
    DaemonProcess d = realtime_daemon();
    Raw r(d.socket());
    r.line();
    Window w = start_window(r, d.pid());
    Raw flood(d.socket());
    flood.line();
    std::atomic<bool> done{false};
    long sent = 0;
    std::thread writer([&] {
        const std::string batch = [] {
            std::string b;
            for (int i = 0; i < 100; ++i)
                b += "{\"class\":\"status\"}\n";
            return b;
        }();
        auto next = std::chrono::steady_clock::now();
        const auto end = next + std::chrono::duration<double>(seconds);
        while (next < end) {
            flood.send(batch);  // 100 every 10 ms
            sent += 100;
            next += 10ms;
            std::this_thread::sleep_until(next);
        }
        done = true;
    });
    long replies = 0;
    const auto t0 = std::chrono::steady_clock::now();
    while (!(done && replies >= sent)) {
        const std::string l = flood.line(3000);
        if (l.empty()) break;
        ++replies;
    }
    writer.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("status: %ld requests sent, %ld answered in %.2f s: %.0f/s held\n", sent, replies,
                s, static_cast<double>(replies) / s);
    EXPECT_EQ(replies, sent) << "the flooding client was dropped or lost replies";
    w.after = status(r);
    expect_unharmed(d, w, kRssLimitKiB, "10000 status/s");
    expect_samples_kept(d, w);
}
