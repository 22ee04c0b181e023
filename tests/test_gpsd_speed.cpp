// The GPS speed from a real gpsd, fed by gpsfake with an NMEA log the test writes: the speed
// over ground with a fix, nothing without one; the fallback can -> gpsd -> fixed with its
// alarm and events when the ISOBUS frames stop and the GPS goes away, and the recovery; and
// the speed inside the real daemon.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "can/j1939.hpp"
#include "can_speed_source.hpp"
#include "client.hpp"
#include "control/registry.hpp"
#include "daemon_process.hpp"
#include "gpsd_fake.hpp"
#include "gpsd_speed_source.hpp"
#include "loop_rig.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;
using namespace sprayd::daemon;
using namespace std::chrono_literals;
using sprayd::test::GpsFake;
using sprayd::test::wait_for;
using sprayd::test::nmea_log;
using nlohmann::json;
namespace j = sprayd::can::j1939;

namespace {

can_frame mss(double kmh) {
    j::SpeedDistance m;
    m.pgn = j::kPgnMachineSelectedSpeed;
    m.source_address = 0x80;
    m.speed_validity = j::Validity::valid;
    m.speed_mps = kmh / 3.6;
    m.direction = j::Direction::forward;
    m.speed_source = j::SpeedSource::ground;
    return j::encode_speed_distance(m);
}


}  // namespace

TEST(GpsdSpeedSource, SpeedOverGroundOnlyWithAFix) {
    const std::string dir = test::make_temp_dir();
    // 10 km/h for 12 s of log time, then 40 s without a fix; 2 sentences per second of log at
    // 0.05 s each: 0.1 s per fix.
    GpsFake fake(dir, nmea_log(10.0, 12, 40), 0.05, true);
    GpsdConfig c;
    c.port = std::to_string(fake.port());
    GpsdSpeedSource src(c);
    src.start();
    speed::Reading r;
    double t = 0.0;
    ASSERT_TRUE(wait_for(
        [&] {
            src.poll(t += 0.01, r);
            return r.valid;
        },
        10s))
        << "no fix from gpsd on port " << c.port;
    EXPECT_TRUE(src.connected());
    EXPECT_NEAR(r.kmh, 10.0, 0.01);  // 5.400 knots; gpsd gives m/s to 1 mm/s
    // The receiver loses its fix: the source says "no speed", it does not keep the old one.
    ASSERT_TRUE(wait_for(
        [&] {
            src.poll(t += 0.01, r);
            return !r.valid;
        },
        10s));
    EXPECT_GE(src.fixes(), 3u);
    src.stop();
    std::filesystem::remove_all(dir);
}

TEST(GpsdSpeedSource, ReconnectsWhenGpsdComesBack) {
    const std::string dir = test::make_temp_dir();
    GpsdConfig c;
    auto fake = std::make_unique<GpsFake>(dir, nmea_log(7.2, 30, 0), 0.05, false);
    c.port = std::to_string(fake->port());
    GpsdSpeedSource src(c);
    src.start();
    speed::Reading r;
    double t = 0.0;
    auto fresh_valid = [&] {
        const double before = r.t_s;
        src.poll(t += 0.01, r);
        return r.valid && r.t_s != before;
    };
    // A bound, not a wait: under load a connection made while gpsd starts may be one that says
    // nothing, left after 5 s (GpsdClient).
    ASSERT_TRUE(wait_for(fresh_valid, 20s));
    EXPECT_NEAR(r.kmh, 7.2, 0.01);
    fake.reset();  // gpsd goes away
    ASSERT_TRUE(wait_for([&] { return !src.connected(); }, 5s));
    // ... and comes back on the same port, with another speed.
    fake = std::make_unique<GpsFake>(dir, nmea_log(5.4, 30, 0), 0.05, false, std::stoi(c.port));
    ASSERT_TRUE(wait_for(
        [&] {
            fresh_valid();
            return src.connected() && std::abs(r.kmh - 5.4) < 0.01;
        },
        10s));
    src.stop();
    fake.reset();
    std::filesystem::remove_all(dir);
}

TEST(GpsdSpeedSource, AListenerThatSaysNothingIsLeftAndTriedAgain) {
    // A port that accepts but never answers (not gpsd, or a gpsd that hangs): the source does
    // not wait on it for ever, it connects again.
    const int lfd = ::socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(lfd, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(lfd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ASSERT_EQ(::listen(lfd, 4), 0);
    socklen_t len = sizeof a;
    ::getsockname(lfd, reinterpret_cast<sockaddr*>(&a), &len);
    GpsdConfig c;
    c.port = std::to_string(ntohs(a.sin_port));
    GpsdSpeedSource src(c);
    src.start();
    std::vector<int> accepted;
    const auto start = std::chrono::steady_clock::now();
    while (accepted.size() < 2 && std::chrono::steady_clock::now() - start < 12s) {
        pollfd p{lfd, POLLIN, 0};
        if (::poll(&p, 1, 100) == 1) accepted.push_back(::accept(lfd, nullptr, nullptr));
    }
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    src.stop();
    for (const int fd : accepted)
        ::close(fd);
    ::close(lfd);
    ASSERT_EQ(accepted.size(), 2u) << "one connection in " << waited << " s";
    EXPECT_GT(waited, 4.0);  // it gave the listener its 5 s
}

// The loop in real time with three sources: ISOBUS over a SOCK_SEQPACKET pair, gpsd fed by
// gpsfake, and the typed speed.
TEST(GpsdSpeedSource, FallbackCanThenGpsdThenFixedAndBack) {
    const std::string dir = test::make_temp_dir();
    auto fake = std::make_unique<GpsFake>(dir, nmea_log(10.0, 60, 0), 0.05, false);
    GpsdConfig gc;
    gc.port = std::to_string(fake->port());
    GpsdSpeedSource gps(gc);

    int sv[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    CanSpeedConfig cc;
    cc.source_address = 0x80;
    CanSpeedSource can(sv[0], cc);
    const int peer = sv[1];

    speed::SelectorParams sp;
    sp.order = {{speed::Source::can, 0.3}, {speed::Source::gpsd, 1.5}, {speed::Source::fixed, 1e9}};
    test::LoopRig rig({}, sp);
    RtLoop& rt = *rig.loop;
    const control::Supervisor& sup = rig.sup;
    rt.set_speed_source(speed::Source::can, &can);
    rt.set_speed_source(speed::Source::gpsd, &gps);
    rt.push_command({RtCommand::Kind::set_speed, 0, 4.0, 0, 0});

    std::vector<std::uint8_t> sources;
    RtSample last;
    auto drain = [&] {
        rt.drain_samples([&](const RtSample& x) { last = x; });
        rt.drain_events([&](const RtEvent& e) {
            if (e.kind == RtEvent::Kind::speed_source_changed)
                sources.push_back(static_cast<std::uint8_t>(e.value));
        });
    };
    auto source_is = [&](speed::Source want) {
        drain();
        return last.speed_source == static_cast<std::uint8_t>(want);
    };
    std::atomic<bool> frames{true}, quit{false};
    std::thread ecu([&] {  // the tractor: a speed frame every 100 ms while `frames`
        while (!quit) {
            if (frames) {
                const can_frame f = mss(9.0);
                (void)::send(peer, &f, sizeof f, MSG_DONTWAIT);
            }
            std::this_thread::sleep_for(100ms);
        }
    });
    gps.start();
    rt.start();

    ASSERT_TRUE(wait_for([&] { return source_is(speed::Source::can); }, 3s));
    EXPECT_NEAR(last.speed_kmh, 9.0, 0.004);
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));
    ASSERT_TRUE(wait_for([&] { return gps.fixes() > 0; }, 10s)) << "gpsd gave no fix";
    // From here on every change counts (before the first frame, the loop may have started on
    // the typed speed for a few periods).
    drain();
    sources.clear();

    frames = false;  // the tractor ECU goes quiet: the GPS stands in
    ASSERT_TRUE(wait_for([&] { return source_is(speed::Source::gpsd); }, 3s));
    EXPECT_NEAR(last.speed_kmh, 10.0, 0.01);
    EXPECT_TRUE(sup.alarm(control::Alarm::speed_fallback));

    fake.reset();  // and the GPS goes away too: the typed speed
    ASSERT_TRUE(wait_for([&] { return source_is(speed::Source::fixed); }, 5s));
    EXPECT_DOUBLE_EQ(last.speed_kmh, 4.0);
    EXPECT_TRUE(sup.alarm(control::Alarm::speed_fallback));

    frames = true;  // the ECU is back
    ASSERT_TRUE(wait_for([&] { return source_is(speed::Source::can); }, 3s));
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));

    quit = true;
    ecu.join();
    rt.stop();
    gps.stop();
    drain();
    // Every change is an event, in order.
    ASSERT_EQ(sources.size(), 3u);
    EXPECT_EQ(sources[0], static_cast<std::uint8_t>(speed::Source::gpsd));
    EXPECT_EQ(sources[1], static_cast<std::uint8_t>(speed::Source::fixed));
    EXPECT_EQ(sources[2], static_cast<std::uint8_t>(speed::Source::can));
    ::close(peer);
    std::filesystem::remove_all(dir);
}

// The real daemon, its speed from gpsd: status shows the source and the speed.
TEST(GpsdSpeedSource, TheDaemonRegulatesOnTheGpsSpeed) {
    const std::string dir = test::make_temp_dir();
    GpsFake fake(dir, nmea_log(8.0, 60, 0), 0.05, false);
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string cfg = ss.str();
    auto replace = [&](const std::string& a, const std::string& b) {
        const auto at = cfg.find(a);
        ASSERT_NE(at, std::string::npos) << a;
        cfg.replace(at, a.size(), b);
    };
    replace("order = [\"sim\", \"fixed\"]", "order = [\"gpsd\", \"fixed\"]");
    replace("port = 2947", "port = " + std::to_string(fake.port()));
    test::DaemonProcess d(cfg);
    tui::Client c(d.socket());
    c.request({{"class", "set_section"}, {"section", "all"}, {"on", true}});
    c.request({{"class", "set_rate"}, {"lha", 200}});
    c.request({{"class", "set_mode"}, {"mode", "rate"}});
    json st;
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return st["speed_source"] == "gpsd";
        },
        10s))
        << st.dump() << "\n"
        << d.log();
    // 200 L/ha at 8 km/h with 0.5 m and 1.58 L/min at 3 bar: 1.333 L/min, 2.136 bar.
    ASSERT_TRUE(wait_for(
        [&] {
            st = c.request({{"class", "status"}});
            return std::abs(st["setpoint_bar"].get<double>() - 2.136) < 0.01;
        },
        5s))
        << st.dump();
    EXPECT_NEAR(st["speed_kmh"].get<double>(), 8.0, 0.01);
    std::filesystem::remove_all(dir);
}
