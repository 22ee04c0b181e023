// The GPS speed from a real gpsd, fed by gpsfake with an NMEA log the test writes: the speed
// over ground with a fix, nothing without one; the fallback can -> gpsd -> fixed with its
// alarm and events when the ISOBUS frames stop and the GPS goes away, and the recovery; and
// the speed inside the real daemon.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "can/j1939.hpp"
#include "can_speed_source.hpp"
#include "client.hpp"
#include "control/registry.hpp"
#include "daemon_process.hpp"
#include "gpsd_speed_source.hpp"
#include "loop_rig.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;
using namespace sprayd::daemon;
using namespace std::chrono_literals;
using nlohmann::json;
namespace j = sprayd::can::j1939;

namespace {

// One NMEA sentence with its checksum.
std::string nmea(const std::string& body) {
    unsigned char sum = 0;
    for (char c : body)
        sum ^= static_cast<unsigned char>(c);
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
    return "$" + body + tail;
}

// `fixes` seconds of a receiver with a 3D fix moving east at `kmh`, then `lost` seconds
// without a fix. The speed in RMC is in knots.
std::string nmea_log(double kmh, int fixes, int lost) {
    std::string out;
    for (int s = 0; s < fixes + lost; ++s) {
        char t[16], body[160];
        std::snprintf(t, sizeof t, "10%02d%02d.00", s / 60, s % 60);
        const bool fix = s < fixes;
        std::snprintf(body, sizeof body,
                      "GPGGA,%s,5050.0000,N,00440.0000,E,%d,%02d,0.9,20.0,M,47.0,M,,", t,
                      fix ? 1 : 0, fix ? 8 : 0);
        out += nmea(body);
        std::snprintf(body, sizeof body,
                      "GPRMC,%s,%c,5050.0000,N,00440.0000,E,%.3f,90.0,131226,,,%c", t,
                      fix ? 'A' : 'V', fix ? kmh / 1.852 : 0.0, fix ? 'A' : 'N');
        out += nmea(body);
    }
    return out;
}

int free_tcp_port() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(fd);
    return ntohs(a.sin_port);
}

// gpsfake (with the gpsd it starts) in a process group of its own, killed at the end.
class GpsFake {
  public:
    GpsFake(const std::string& dir, const std::string& log_text, double cycle_s, bool once,
            int port_number = 0)
        : port_(port_number > 0 ? port_number : free_tcp_port()) {
        const std::string log = dir + "/fix.nmea";
        std::ofstream(log) << log_text;
        const std::string out = dir + "/gpsfake.log";
        const std::string cycle = std::to_string(cycle_s);
        const std::string port = std::to_string(port_);
        pid_ = ::fork();
        if (pid_ == 0) {
            ::setpgid(0, 0);
            // The child's output to the log; a child that cannot open it ends (and a
            // fortified freopen must have its result used).
            if (std::freopen(out.c_str(), "w", stdout) == nullptr ||
                std::freopen(out.c_str(), "a", stderr) == nullptr)
                ::_exit(127);
            if (once)
                ::execlp("gpsfake", "gpsfake", "-q", "-n", "-1", "-c", cycle.c_str(), "-P",
                         port.c_str(), log.c_str(), nullptr);
            else
                ::execlp("gpsfake", "gpsfake", "-q", "-n", "-c", cycle.c_str(), "-P", port.c_str(),
                         log.c_str(), nullptr);
            std::_Exit(127);
        }
        ::setpgid(pid_, pid_);
        group_ = pid_;
    }
    ~GpsFake() { kill(); }
    void kill() {
        if (pid_ <= 0) return;
        ::kill(-pid_, SIGTERM);
        for (int i = 0; i < 40; ++i) {
            if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
                pid_ = -1;
                break;
            }
            std::this_thread::sleep_for(50ms);
        }
        if (pid_ > 0) {
            ::kill(-pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
            pid_ = -1;
        }
        if (group_ > 1) ::kill(-group_, SIGKILL);  // gpsd, if it outlived gpsfake
        group_ = -1;
    }
    int port() const { return port_; }

  private:
    int port_;
    pid_t pid_ = -1;
    pid_t group_ = -1;
};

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

template <class F>
bool wait_for(F&& ok, std::chrono::milliseconds limit) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!ok()) {
        if (std::chrono::steady_clock::now() - t0 > limit) return false;
        std::this_thread::sleep_for(10ms);
    }
    return true;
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
    ASSERT_TRUE(wait_for(fresh_valid, 10s));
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
