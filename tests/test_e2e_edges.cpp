// End to end: the control socket's edges (docs/PROTOCOL.md), against the real daemon: request
// values nobody should send, clients that pipeline, stall or crowd the socket.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::test::Raw;

namespace {
std::string code_of(const json& j) {
    return j.value("code", std::string("(no error: ") + j.dump() + ")");
}

// Frames received on `r` in `d`.
int frames_in(Raw& r, std::chrono::milliseconds d) {
    int n = 0;
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end) {
        const std::string l = r.line(20);
        if (l.find("\"class\":\"sample\"") != std::string::npos) ++n;
    }
    return n;
}
}  // namespace

TEST(Edges, WatchRateOutsideItsRangeIsRefusedAndTheReplyGivesTheRateUsed) {
    DaemonProcess d;
    Raw r(d.socket());
    r.line();
    for (const char* hz : {"1e-10", "1e-300", "0.001", "-1"})
        EXPECT_EQ(code_of(r.reply(std::string("{\"class\":\"watch\",\"hz\":") + hz + "}\n")),
                  "out_of_range")
            << hz;
    EXPECT_EQ(frames_in(r, 300ms), 0) << "a refused watch must not stream";
    const json half = r.reply("{\"class\":\"watch\",\"hz\":0.5}\n");
    EXPECT_EQ(half["hz"], 0.5);
    EXPECT_LE(frames_in(r, 1200ms), 1) << "0.5 Hz: the first frame now, the next in 2 s";
    const json fast = r.reply("{\"class\":\"watch\",\"hz\":1e6}\n");
    EXPECT_EQ(fast["hz"], 100);
    r.send("{\"class\":\"watch\",\"hz\":0}\n");
    json off = json::object();
    for (int i = 0; i < 100 && off.value("class", "") != "watch"; ++i)
        off = json::parse(r.line(), nullptr, false);
    ASSERT_TRUE(off.is_object());
    EXPECT_EQ(off["enabled"], false);
}

TEST(Edges, TimesThatAreNotTimesAndFlagsThatAreNotBoolsAreRefused) {
    DaemonProcess d;
    Raw r(d.socket());
    r.line();
    for (const char* from : {"1e308", "\"1e308\"", "-1e308", "\"2026-12-13T08:00:nanZ\"",
                             "\"nan\"", "1e19"}) {
        const json j =
            r.reply(std::string(R"({"class":"export","table":"events","from":)") + from + "}\n");
        EXPECT_EQ(j["class"], "error") << from << ": " << j.dump();
        // An export that did start would stream its rows: end it before the next request.
        while (j["class"] == "export" && r.line(500).find("export_end") == std::string::npos) {
        }
    }
    // Real times still are times, as text or as numbers.
    for (const char* from : {"\"1765000000\"", "1765000000.5", "\"2026-12-13T08:00:00Z\""}) {
        const json j =
            r.reply(std::string(R"({"class":"export","table":"events","from":)") + from + "}\n");
        EXPECT_EQ(j["class"], "export") << from << ": " << j.dump();
        while (j["class"] == "export" && r.line(500).find("export_end") == std::string::npos) {
        }
    }
    EXPECT_EQ(code_of(r.reply("{\"class\":\"set_controller\",\"name\":\"paper-smc\",\"force\":\"yes\"}\n")),
              "bad_value");
    EXPECT_EQ(code_of(r.reply("{\"class\":\"set_gains\",\"E\":2,\"force\":\"yes\"}\n")), "bad_value");
}

TEST(Edges, JobNameLimitCountsCharactersNotBytes) {
    DaemonProcess d;
    Raw r(d.socket());
    r.line();
    std::string hundred, hundred_one;
    for (int i = 0; i < 100; ++i)
        hundred += "\xc3\xa9";  // é: 2 bytes, 1 character
    hundred_one = hundred + "e";
    const json ok = r.reply(json{{"class", "job"}, {"action", "start"}, {"name", hundred}}.dump() +
                            "\n");
    EXPECT_EQ(ok["ok"], true) << ok.dump();
    EXPECT_EQ(code_of(r.reply(
                  json{{"class", "job"}, {"action", "start"}, {"name", hundred_one}}.dump() + "\n")),
              "bad_value");
}

// A client that sends many requests at once and reads all the replies is served in full,
// however far it is ahead: the daemon stops reading it while its replies wait.
TEST(Edges, AClientThatReadsIsNeverDroppedWhateverItPipelines) {
    DaemonProcess d;
    Raw r(d.socket());
    r.line();
    constexpr int kRequests = 3000;
    std::string burst;
    for (int i = 0; i < kRequests; ++i)
        burst += "{\"class\":\"status\",\"id\":" + std::to_string(i) + "}\n";
    const auto t0 = std::chrono::steady_clock::now();
    std::thread writer([&] { r.send(burst); });
    int replies = 0, last_id = -1;
    while (replies < kRequests) {
        const std::string l = r.line(3000);
        if (l.empty()) break;
        const json j = json::parse(l);
        if (j["class"] != "status") continue;
        EXPECT_EQ(j["id"].get<int>(), last_id + 1);
        last_id = j["id"].get<int>();
        ++replies;
    }
    writer.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(replies, kRequests) << "dropped after " << replies << " replies";
    std::printf("status requests answered: %d in %.3f s, %.0f/s\n", replies, s, replies / s);
}

// A crowd of read-only connections each holding half a line: root still gets in, no user takes
// every slot, and the half lines are closed after slow_client_timeout_s.
TEST(Edges, HalfWrittenLinesLeaveRoomForWritersAndRootAndTimeOut) {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to become other users";
    DaemonProcess d("[daemon]\nslow_client_timeout_s = 1.0\n");
    // Each child: a user that opens 40 connections, each with half a request, and reports how
    // many got the banner and how many were closed by the daemon within 4 s.
    auto crowd = [&](uid_t uid, int fds[2]) {
        if (::pipe(fds) != 0) return pid_t(-1);
        const pid_t pid = ::fork();
        if (pid != 0) return pid;
        ::close(fds[0]);
        if (::setresgid(uid, uid, uid) != 0 || ::setresuid(uid, uid, uid) != 0) ::_exit(2);
        std::vector<std::unique_ptr<Raw>> conns;
        int admitted = 0;
        for (int i = 0; i < 40; ++i) {
            auto r = std::make_unique<Raw>(d.socket());
            if (r->line(2000).find("\"class\":\"version\"") == std::string::npos) continue;
            ++admitted;
            r->send("{\"class\":\"sta");
            conns.push_back(std::move(r));
        }
        std::string report = std::to_string(admitted) + "\n";
        (void)!::write(fds[1], report.data(), report.size());
        int closed = 0;
        const auto end = std::chrono::steady_clock::now() + 4s;
        for (auto& c : conns) {
            while (!c->eof && std::chrono::steady_clock::now() < end)
                c->line(50);
            closed += c->eof ? 1 : 0;
        }
        report = std::to_string(closed) + "\n";
        (void)!::write(fds[1], report.data(), report.size());
        ::_exit(0);
    };
    auto read_number = [](int fd) {
        std::string s;
        char c = 0;
        while (::read(fd, &c, 1) == 1 && c != '\n')
            s.push_back(c);
        return s.empty() ? -1 : std::stoi(s);
    };
    int a[2], b[2];
    const pid_t pa = crowd(65534, a);
    const int admitted_a = read_number(a[0]);
    const pid_t pb = crowd(65533, b);
    const int admitted_b = read_number(b[0]);
    ASSERT_GT(pa, 0);
    ASSERT_GT(pb, 0);
    EXPECT_LE(admitted_a, 32) << "one user took more than its share";
    EXPECT_LE(admitted_a + admitted_b, 56) << "read-only peers took the writers' room";
    EXPECT_GE(admitted_a + admitted_b, 50);
    // Root, while the half lines are held.
    Raw root(d.socket());
    EXPECT_NE(root.line().find("\"writable\":true"), std::string::npos);
    EXPECT_EQ(root.reply("{\"class\":\"status\"}\n")["class"], "status");
    // And the half lines go after the timeout (1 s here).
    EXPECT_EQ(read_number(a[0]), admitted_a);
    EXPECT_EQ(read_number(b[0]), admitted_b);
    int st = 0;
    ::waitpid(pa, &st, 0);
    ::waitpid(pb, &st, 0);
    for (int fd : {a[0], a[1], b[0], b[1]})
        ::close(fd);
    EXPECT_EQ(root.reply("{\"class\":\"status\"}\n")["clients"], 1);
}

// An export whose client stops reading ends after slow_client_timeout_s, which closes its read
// transaction (an open one holds back every checkpoint: the WAL would grow without end).
TEST(Edges, AStalledExportEndsAndLetsGoOfTheDatabase) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    {
        auto o = sprayd::history::open_for_writing(db, 1000);
        o.db.exec("BEGIN");
        sprayd::history::Stmt ins(o.db,
                                  "INSERT INTO samples VALUES (?1, 3.0, 3.0, 8.0, 71.5, 0.0, 2, "
                                  "63, 200.0, 198.5)");
        const std::int64_t t0 = 1'765'000'000'000;
        for (std::int64_t i = 0; i < 20000; ++i) {
            ins.bind(1, t0 + 10 * i).run();
        }
        o.db.exec("COMMIT");
    }
    {
        DaemonProcess d("[daemon]\nslow_client_timeout_s = 1.0\n", {}, {}, db);
        Raw r(d.socket());
        r.line();
        const json head = r.reply("{\"class\":\"export\",\"table\":\"samples\",\"id\":7}\n");
        ASSERT_EQ(head["class"], "export") << head.dump();
        std::this_thread::sleep_for(2500ms);  // reads nothing
        json end;
        int rows = 0;
        for (;;) {
            const std::string l = r.line(2000);
            if (l.empty()) break;
            const json j = json::parse(l);
            if (j["class"] == "rows") rows += static_cast<int>(j["rows"].size());
            if (j["class"] == "export_end") {
                end = j;
                break;
            }
        }
        ASSERT_TRUE(end.is_object()) << "no export_end after " << rows << " rows";
        EXPECT_NE(end.value("error", "").find("stalled"), std::string::npos) << end.dump();
        EXPECT_EQ(end["rows"].get<int>(), rows);
        EXPECT_LT(rows, 20000);
        EXPECT_EQ(r.reply("{\"class\":\"status\"}\n")["class"], "status") << "the client stays";
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}

namespace {
// A history file with `rows` samples at 100 Hz, an hour before now.
void fill_samples(const std::string& db, std::int64_t rows) {
    auto o = sprayd::history::open_for_writing(db, 1000);
    o.db.exec("BEGIN");
    sprayd::history::Stmt ins(o.db,
                              "INSERT INTO samples VALUES (?1, 3.0, 3.0, 8.0, 71.5, 0.0, 2, 63, "
                              "200.0, 198.5)");
    const std::int64_t t0 = 1'765'000'000'000;
    for (std::int64_t i = 0; i < rows; ++i)
        ins.bind(1, t0 + 10 * i).run();
    o.db.exec("COMMIT");
}
}  // namespace

// A long export (an interval that is not whole seconds reads the raw rows) runs beside the io
// thread: `status` is answered at once meanwhile (it waited 0.4 s per chunk on the io thread).
TEST(Edges, ALongExportDoesNotDelayStatus) {
    const std::string dir = sprayd::test::make_temp_dir();
    const std::string db = dir + "/history.db";
    fill_samples(db, 1'000'000);
    {
        DaemonProcess d("", {}, {}, db);
        Raw ex(d.socket()), ctl(d.socket());
        ex.line();
        ctl.line();
        ex.send("{\"class\":\"export\",\"table\":\"samples\",\"every_s\":86399.999}\n");
        std::this_thread::sleep_for(50ms);
        double worst_ms = 0;
        const auto end = std::chrono::steady_clock::now() + 1500ms;
        while (std::chrono::steady_clock::now() < end) {
            const auto t0 = std::chrono::steady_clock::now();
            EXPECT_EQ(ctl.reply("{\"class\":\"status\"}\n")["class"], "status");
            worst_ms = std::max(worst_ms, std::chrono::duration<double, std::milli>(
                                              std::chrono::steady_clock::now() - t0)
                                              .count());
            std::this_thread::sleep_for(20ms);
        }
        std::printf("slowest status during the export: %.1f ms\n", worst_ms);
        EXPECT_LT(worst_ms, 250.0);
        // The export itself completes.
        bool ended = false;
        for (int i = 0; i < 200 && !ended; ++i)
            ended = ex.line(5000).find("export_end") != std::string::npos;
        EXPECT_TRUE(ended);
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}
