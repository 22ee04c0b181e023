// End to end: the real sprayd on the simulated sprayer, a real socket, talked to as a user would.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <thread>

#include "can/candump.hpp"
#include "can/j1939.hpp"
#include "client.hpp"
#include "daemon_process.hpp"
#include "raw_client.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::test::DaemonProcess;
using sprayd::tui::Client;

namespace {
using sprayd::test::Raw;

double status_pressure(Client& c) {
    return c.request({{"class", "status"}})["pressure_bar"].get<double>();
}
}  // namespace

TEST(E2E, BannerOnConnect) {
    DaemonProcess d;
    Raw r(d.socket());
    ASSERT_TRUE(r.ok);
    const json b = json::parse(r.line());
    EXPECT_EQ(b["class"], "version");
    EXPECT_EQ(b["proto_major"], 1);
    EXPECT_EQ(b["plant"], "sim");
    EXPECT_TRUE(b.contains("writable"));
}

TEST(E2E, StartsInOffAndReachesThreeBarInPressureMode) {
    DaemonProcess d;
    Client c(d.socket());
    const json st = c.request({{"class", "status"}});
    EXPECT_EQ(st["mode"], "off");
    for (bool s : st["sections"])
        EXPECT_FALSE(s);
    ASSERT_EQ(c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_mode"}, {"mode", "pressure"}})["ok"], true);
    ASSERT_EQ(c.request({{"class", "set_pressure"}, {"bar", 3.0}})["ok"], true);
    const auto t0 = std::chrono::steady_clock::now();
    int inside = 0;
    double p = 0;
    while (std::chrono::steady_clock::now() - t0 < 8s && inside < 10) {
        std::this_thread::sleep_for(100ms);
        p = status_pressure(c);
        inside = std::abs(p - 3.0) <= 0.06 ? inside + 1 : 0;  // 2 %, held for 1 s
    }
    EXPECT_GE(inside, 10) << "pressure " << p;
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(took, 4.0);
}

TEST(E2E, EveryErrorCode) {
    DaemonProcess d;
    Raw r(d.socket());
    r.line();  // banner
    auto code = [&](const std::string& req) {
        return r.reply(req).value("code", std::string("-"));
    };
    EXPECT_EQ(code("this is not json\n"), "bad_json");
    EXPECT_EQ(code("[1,2]\n"), "bad_json");
    EXPECT_EQ(code("{\"class\":\"fly\",\"id\":1}\n"), "unknown_command");
    EXPECT_EQ(code("{\"id\":2}\n"), "missing_field");
    EXPECT_EQ(code("{\"class\":\"set_pressure\",\"id\":3}\n"), "missing_field");
    EXPECT_EQ(code("{\"class\":\"set_pressure\",\"id\":4,\"bar\":\"three\"}\n"), "bad_value");
    EXPECT_EQ(code("{\"class\":\"set_mode\",\"id\":5,\"mode\":\"turbo\"}\n"), "bad_value");
    const json oor = r.reply("{\"class\":\"set_pressure\",\"id\":6,\"bar\":9}\n");
    EXPECT_EQ(oor["code"], "out_of_range");
    EXPECT_EQ(oor["id"], 6);
    EXPECT_NE(oor["message"].get<std::string>().find("1 to 5 bar"), std::string::npos);
    const json ug = r.reply("{\"class\":\"set_gains\",\"id\":7,\"E\":7}\n");
    EXPECT_EQ(ug["code"], "unstable_gains");
    EXPECT_NE(ug["message"].get<std::string>().find("Theorem 2"), std::string::npos);
    EXPECT_NE(ug["message"].get<std::string>().find("6.8"), std::string::npos);
    EXPECT_EQ(code("{\"class\":\"jog\",\"id\":8,\"direction\":\"open\",\"ms\":100}\n"),
              "wrong_mode");
    EXPECT_EQ(code(std::string(5000, 'x') + "\n"), "line_too_long");
    // The connection survives all of that.
    EXPECT_EQ(r.reply("{\"class\":\"status\",\"id\":9}\n")["class"], "status");
    // A forced override is accepted and says so.
    const json forced = r.reply("{\"class\":\"set_gains\",\"id\":10,\"E\":7,\"force\":true}\n");
    EXPECT_EQ(forced["forced"], true);
    EXPECT_NE(d.log().find("FORCED"), std::string::npos);
}

TEST(E2E, ReadOnlyPeerReadsButIsRefusedEveryWrite) {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to become another user";
    DaemonProcess d;
    const std::string ctl = SPRAYD_BIN_DIR "/sprayctl";
    auto as_nobody = [&](std::vector<std::string> args, std::string* err) {
        std::vector<std::string> argv = {
            "setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
            ctl,       "--socket",      d.socket()};
        argv.insert(argv.end(), args.begin(), args.end());
        return sprayd::test::run_command(argv, nullptr, err, d.dir());
    };
    std::string err;
    EXPECT_EQ(as_nobody({"status"}, &err), 0) << err;
    for (const auto& w : std::vector<std::vector<std::string>>{{"mode", "pressure"},
                                                               {"set", "pressure", "3"},
                                                               {"set", "rate", "150"},
                                                               {"set", "speed", "6"},
                                                               {"gains", "E=2"},
                                                               {"section", "1", "on"},
                                                               {"jog", "open", "50"},
                                                               {"nudge", "up"},
                                                               {"controller", "paper-smc"}}) {
        EXPECT_EQ(as_nobody(w, &err), 1) << w[0];
        EXPECT_NE(err.find("not_authorized"), std::string::npos) << w[0] << ": " << err;
    }
}

TEST(E2E, SixtyFourClientsWatchingWhileTheLoopKeepsItsPeriod) {
    // The loop as the shipped unit runs it (SCHED_FIFO, mlockall; needs root): what 64 watchers
    // must not disturb is the real-time loop. As a normal thread on a loaded 2-core machine it
    // misses as many periods with no watcher at all (docs/BENCHMARKS.md).
    DaemonProcess d("", {}, {}, "", {}, ::geteuid() == 0);
    Client ctl(d.socket());
    const json st0 = ctl.request({{"class", "status"}});
    std::vector<std::unique_ptr<Client>> watchers;
    for (int i = 0; i < 63; ++i) {
        watchers.push_back(std::make_unique<Client>(d.socket()));
        ASSERT_EQ(watchers.back()->request({{"class", "watch"}, {"hz", 50}})["hz"], 50);
    }
    // The 65th is turned away, politely.
    Raw extra(d.socket());
    EXPECT_EQ(json::parse(extra.line())["code"], "busy");
    // One reader for all of them, as a light client machine would have.
    std::vector<int> frames(watchers.size(), 0);
    const auto t_end = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < t_end) {
        for (std::size_t i = 0; i < watchers.size(); ++i)
            while (auto m = watchers[i]->next_message(0.0))
                if ((*m)["class"] == "sample") ++frames[i];
        std::this_thread::sleep_for(2ms);
    }
    const json st1 = ctl.request({{"class", "status"}});
    for (std::size_t i = 0; i < frames.size(); ++i)
        EXPECT_GE(frames[i], 80) << "watcher " << i;
    const double cycles = st1["rt"]["cycles"].get<double>() - st0["rt"]["cycles"].get<double>();
    const double missed = st1["rt"]["overruns"].get<double>() - st0["rt"]["overruns"].get<double>();
    EXPECT_LT(missed, 0.05 * cycles) << "missed " << missed << " of " << cycles;
    EXPECT_EQ(st1["clients"], 64);
}

TEST(E2E, ClientThatNeverReadsIsDroppedOthersKeepStreaming) {
    DaemonProcess d("[daemon]\nslow_client_timeout_s = 1.0\n");
    Raw slow(d.socket());
    slow.line();
    slow.send("{\"class\":\"watch\",\"hz\":100}\n");  // and never read again
    Client good(d.socket());
    good.request({{"class", "watch"}, {"hz", 20}});
    Client ctl(d.socket());
    const auto t0 = std::chrono::steady_clock::now();
    int frames = 0;
    bool dropped = false;
    while (std::chrono::steady_clock::now() - t0 < 20s && !dropped) {
        if (auto m = good.next_message(0.5); m && (*m)["class"] == "sample") ++frames;
        dropped = ctl.request({{"class", "status"}})["clients"] == 2;
    }
    EXPECT_TRUE(dropped);
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GT(frames, static_cast<int>(took * 20 * 0.7));  // the good one never stalled
    EXPECT_NE(d.log().find("dropping client"), std::string::npos);
}

TEST(E2E, SigtermShutsDownCleanly) {
    DaemonProcess d;
    {
        Client c(d.socket());
        // Requests back to back build on each other (not on a sample that may be 10 ms old).
        ASSERT_EQ(c.request({{"class", "set_section"}, {"section", 1}, {"on", true}})["ok"], true);
        const json two = c.request({{"class", "set_section"}, {"section", 2}, {"on", true}});
        EXPECT_EQ(two["sections"][0], true);
        EXPECT_EQ(two["sections"][1], true);
        ASSERT_EQ(c.request({{"class", "set_mode"}, {"mode", "manual"}})["ok"], true);
        const json jog = c.request({{"class", "jog"}, {"direction", "close"}, {"ms", 3000}});
        ASSERT_EQ(jog["ok"], true) << jog.dump();
    }
    std::this_thread::sleep_for(200ms);
    EXPECT_EQ(d.stop(SIGTERM), 0);
    EXPECT_FALSE(std::filesystem::exists(d.socket()));
    EXPECT_NE(d.log().find("stopped: valve holding, sections closed"), std::string::npos)
        << d.log();
}

TEST(E2E, BadConfigIsRefusedWithTheKeyNamed) {
    const std::string dir = sprayd::test::make_temp_dir();
    std::ofstream(dir + "/bad.toml")
        << "[safety]\noverpressure_bar = 9\n[regulation]\nmax_bar = 5\n";
    std::string out, err;
    EXPECT_EQ(sprayd::test::run_command(
                  {SPRAYD_BIN_DIR "/sprayd", "--check-config", dir + "/bad.toml"}, &out, &err, dir),
              1);
    EXPECT_NE(err.find("safety.overpressure_bar is 9; must be under the relief valve (7 bar)"),
              std::string::npos)
        << err;
    EXPECT_EQ(sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--check-config",
                                         SPRAYD_SOURCE_DIR "/etc/sprayd.toml"},
                                        &out, &err, dir),
              0)
        << err;
    EXPECT_NE(out.find(": ok"), std::string::npos);
    std::filesystem::remove_all(dir);
}

TEST(E2E, SigtermRightAfterStartIsStillClean) {
    for (int i = 0; i < 10; ++i) {
        DaemonProcess d;  // returns as soon as the socket accepts
        EXPECT_EQ(d.stop(SIGTERM), 0) << "run " << i << "\n" << d.log();
        EXPECT_FALSE(std::filesystem::exists(d.socket())) << "run " << i;
    }
}

TEST(E2E, SecondDaemonLeavesTheFirstAloneAndRegularFilesAreNotSockets) {
    DaemonProcess first;
    std::string out, err;
    EXPECT_EQ(sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--sim", "--no-rt", "--socket",
                                         first.socket(), "--db", first.dir() + "/h2.db"},
                                        &out, &err, first.dir()),
              1);
    EXPECT_NE(err.find("another sprayd is already serving"), std::string::npos) << err;
    EXPECT_TRUE(std::filesystem::exists(first.socket()));
    Client still(first.socket());  // and it still answers
    EXPECT_EQ(still.request({{"class", "status"}})["class"], "status");

    const std::string file = first.dir() + "/not-a-socket";
    std::ofstream(file) << "keep me\n";
    EXPECT_EQ(sprayd::test::run_command({SPRAYD_BIN_DIR "/sprayd", "--sim", "--no-rt", "--socket",
                                         file, "--db", first.dir() + "/h3.db"},
                                        &out, &err, first.dir()),
              1);
    EXPECT_NE(err.find("is not a socket"), std::string::npos) << err;
    EXPECT_TRUE(std::filesystem::exists(file));
}

TEST(E2E, MissingCanInterfaceIsNamed) {
    // This machine has no CAN: the real SocketCAN path must fail with the interface named.
    const std::string dir = sprayd::test::make_temp_dir();
    std::ofstream(dir + "/can.toml")
        << "[plant_io]\nbackend = \"can\"\n[can]\ninterface = \"can7\"\ninterface_wait_s = 1.5\n";
    std::string out, err;
    EXPECT_EQ(sprayd::test::run_command(
                  {SPRAYD_BIN_DIR "/sprayd", "--no-rt", "--config", dir + "/can.toml", "--socket",
                   dir + "/s.sock", "--db", dir + "/h.db"},
                  &out, &err, dir),
              1);
    EXPECT_NE(err.find("can7"), std::string::npos) << err;
    // Not at once: a bounded wait for the adapter, said when it starts and when it ends.
    EXPECT_NE(err.find("CAN interface can7 is not there yet"), std::string::npos) << err;
    EXPECT_NE(err.find("waiting up to 1.5 s for it"), std::string::npos) << err;
    EXPECT_NE(err.find("s for it, [can] interface_wait_s"), std::string::npos) << err;
    std::filesystem::remove_all(dir);
}

TEST(E2E, CandumpReplayDrivesTheRateModeSetPoint) {
    // A field-day log: Machine Selected Speed at 10 Hz, 6 km/h for 4 s, then 10 km/h for 4 s.
    const std::string dir = sprayd::test::make_temp_dir();
    {
        std::ofstream log(dir + "/field.log");
        for (int k = 0; k < 80; ++k) {
            const double kmh = k < 40 ? 6.0 : 10.0;
            sprayd::can::j1939::SpeedDistance m;
            m.pgn = sprayd::can::j1939::kPgnMachineSelectedSpeed;
            m.source_address = 0x80;
            m.speed_validity = sprayd::can::j1939::Validity::valid;
            m.speed_mps = kmh / 3.6;
            m.direction = sprayd::can::j1939::Direction::forward;
            m.speed_source = sprayd::can::j1939::SpeedSource::ground;
            sprayd::can::LoggedFrame lf{1700000000.0 + 0.1 * k, "can0",
                                        sprayd::can::j1939::encode_speed_distance(m)};
            log << sprayd::can::format_candump_line(lf) << "\n";
        }
    }
    DaemonProcess d("", {"--speed-replay", dir + "/field.log"});
    Client c(d.socket());
    c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}});
    c.request({{"class", "set_rate"}, {"lha", 200}});
    c.request({{"class", "set_mode"}, {"mode", "rate"}});
    // 200 L/ha, 0.5 m, 1.58 L/min at 3 bar: 6 km/h -> 1.202 bar, 10 km/h -> 3.338 bar (the
    // set-point follows the speed through a 0.5 s filter).
    std::this_thread::sleep_for(3500ms);
    json st = c.request({{"class", "status"}});
    EXPECT_EQ(st["speed_source"], "replay");
    EXPECT_NEAR(st["speed_kmh"].get<double>(), 6.0, 0.01);
    EXPECT_NEAR(st["setpoint_bar"].get<double>(), 1.2017, 0.005);
    EXPECT_GT(st["area_ha"].get<double>(), 0.0);
    EXPECT_GT(st["volume_l"].get<double>(), 0.0);
    EXPECT_NEAR(st["actual_rate_lha"].get<double>(), 200.0, 20.0);
    std::this_thread::sleep_for(4000ms);
    st = c.request({{"class", "status"}});
    EXPECT_EQ(st["speed_source"], "replay");
    EXPECT_NEAR(st["speed_kmh"].get<double>(), 10.0, 0.01);
    EXPECT_NEAR(st["setpoint_bar"].get<double>(), 3.338, 0.01);
    EXPECT_NEAR(st["pressure_bar"].get<double>(), 3.338, 0.1);  // and the boom follows
    // The log ends at 7.9 s: 0.3 s later the source is stale and the next one stands in.
    const auto t0 = std::chrono::steady_clock::now();
    do {
        std::this_thread::sleep_for(100ms);
        st = c.request({{"class", "status"}});
    } while (st["speed_source"] == "replay" && std::chrono::steady_clock::now() - t0 < 5s);
    EXPECT_NE(st["speed_source"], "replay");
    bool fallback = false;
    for (const auto& a : st["alarms"])
        fallback = fallback || a["code"] == "speed_fallback";
    EXPECT_TRUE(fallback);
    std::filesystem::remove_all(dir);
}
