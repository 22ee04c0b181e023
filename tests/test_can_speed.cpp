// The ISOBUS speed over a SOCK_SEQPACKET pair carrying struct can_frame: good frames, garbage,
// other PGNs, 11-bit identifiers, the wrong source address, reverse; then the fallback
// can -> fixed when the frames stop, and back when they resume.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "can/candump.hpp"
#include "can/j1939.hpp"
#include "can_speed_source.hpp"
#include "control/registry.hpp"
#include "loop_rig.hpp"
#include "replay_speed_source.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;
using namespace sprayd::daemon;
namespace j = sprayd::can::j1939;

namespace {
can_frame mss(double kmh, std::uint8_t sa, j::Direction dir = j::Direction::forward) {
    j::SpeedDistance m;
    m.pgn = j::kPgnMachineSelectedSpeed;
    m.source_address = sa;
    m.speed_validity = j::Validity::valid;
    m.speed_mps = kmh / 3.6;
    m.direction = dir;
    m.speed_source = j::SpeedSource::ground;
    return j::encode_speed_distance(m);
}

struct Pair {
    explicit Pair(std::string message = "machine_selected", int source_address = 0x80) {
        int sv[2];
        EXPECT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
        CanSpeedConfig c;
        c.message = std::move(message);
        c.source_address = source_address;
        src = std::make_unique<CanSpeedSource>(sv[0], c);
        peer = sv[1];
    }
    ~Pair() { ::close(peer); }
    void send(const can_frame& f) const {
        ASSERT_EQ(::send(peer, &f, sizeof f, 0), static_cast<ssize_t>(sizeof f));
    }
    std::unique_ptr<CanSpeedSource> src;
    int peer;
};
}  // namespace

TEST(CanSpeedSource, TakesOnlyItsOwnForwardFrames) {
    Pair p;
    speed::Reading r;
    p.send(mss(8.0, 0x80));
    p.src->poll(1.0, r);
    EXPECT_TRUE(r.valid);
    EXPECT_NEAR(r.kmh, 8.0, 0.004);  // 1 mm/s resolution
    EXPECT_DOUBLE_EQ(r.t_s, 1.0);
    // The wrong source address, another PGN, an 11-bit frame and garbage change nothing.
    p.send(mss(20.0, 0x81));
    j::SpeedDistance w;
    w.pgn = j::kPgnWheelBasedSpeed;
    w.source_address = 0x80;
    w.speed_validity = j::Validity::valid;
    w.speed_mps = 5.0;
    w.direction = j::Direction::forward;
    p.send(j::encode_speed_distance(w));
    can_frame sff = mss(30.0, 0x80);
    sff.can_id = 0x123;
    p.send(sff);
    const char junk[3] = {1, 2, 3};
    ASSERT_EQ(::send(p.peer, junk, 3, 0), 3);
    p.src->poll(1.1, r);
    EXPECT_DOUBLE_EQ(r.t_s, 1.0);
    EXPECT_NEAR(r.kmh, 8.0, 0.004);
    EXPECT_EQ(p.src->ignored(), 4u);
    // Reverse arrives as a reading that is not valid.
    p.send(mss(3.0, 0x80, j::Direction::reverse));
    p.src->poll(1.2, r);
    EXPECT_FALSE(r.valid);
    EXPECT_DOUBLE_EQ(r.t_s, 1.2);
}

TEST(CanSpeedSource, FallbackToTheTypedSpeedWhenFramesStopAndBack) {
    Pair p;
    speed::SelectorParams sp{{{speed::Source::can, 0.3}, {speed::Source::fixed, 1e9}}, 5.0};
    test::LoopRig rig({}, sp);
    RtLoop& rt = *rig.loop;
    const control::Supervisor& sup = rig.sup;
    rt.set_speed_source(speed::Source::can, p.src.get());
    rt.push_command({RtCommand::Kind::set_speed, 0, 4.0, 0, 0});
    std::vector<std::uint8_t> sources;
    auto run = [&](int ms, bool frames) {
        for (int k = 0; k < ms; ++k) {
            if (frames && k % 100 == 0) p.send(mss(9.0, 0x80));
            rt.step_once();
        }
        rt.drain_events([&](const RtEvent& e) {
            if (e.kind == RtEvent::Kind::speed_source_changed)
                sources.push_back(static_cast<std::uint8_t>(e.value));
        });
    };
    RtSample last;
    run(1000, true);
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::can));
    EXPECT_NEAR(last.speed_kmh, 9.0, 0.004);
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));
    run(1000, false);  // the tractor ECU goes quiet
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::fixed));
    EXPECT_DOUBLE_EQ(last.speed_kmh, 4.0);
    EXPECT_TRUE(sup.alarm(control::Alarm::speed_fallback));
    run(1000, true);  // and comes back
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::can));
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));
    ASSERT_EQ(sources.size(), 2u);
    EXPECT_EQ(sources[0], static_cast<std::uint8_t>(speed::Source::fixed));
    EXPECT_EQ(sources[1], static_cast<std::uint8_t>(speed::Source::can));
}

// "As fast as possible": every speed frame of the log reaches the loop, in order, one per
// period, however fast the loop polls.
TEST(ReplaySpeedSource, AsFastAsPossibleLosesNoFrame) {
    const std::string dir = std::filesystem::temp_directory_path() / "sprayd-replay-XXXXXX";
    std::string tmpl = dir;
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    const std::string file = tmpl + "/fast.log";
    {
        std::ofstream log(file);
        for (int k = 0; k < 200; ++k) {
            // One frame a minute apart: at the log's own timing this would take 3 hours.
            can::LoggedFrame lf{1700000000.0 + 60.0 * k, "can0", mss(0.1 * k, 0x80)};
            log << can::format_candump_line(lf) << "\n";
            if (k % 10 == 0) {  // someone else's frame in between
                can::LoggedFrame other{1700000000.0 + 60.0 * k + 1, "can0", mss(50.0, 0x81)};
                log << can::format_candump_line(other) << "\n";
            }
        }
    }
    CanSpeedConfig c;
    c.source_address = 0x80;
    ReplaySpeedSource replay(file, c, 0.0);
    EXPECT_EQ(replay.frames(), 220u);
    EXPECT_EQ(replay.ours(), 200u);
    replay.start();
    std::vector<double> seen;
    speed::Reading r;
    double t = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    while (seen.size() < 200 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
        const double before = r.t_s;
        replay.poll(t += 0.001, r);
        if (r.t_s != before) seen.push_back(r.kmh);
    }
    ASSERT_EQ(seen.size(), 200u);
    for (int k = 0; k < 200; ++k)
        EXPECT_NEAR(seen[static_cast<std::size_t>(k)], 0.1 * k, 0.004) << k;
    std::filesystem::remove_all(tmpl);
}

TEST(CanSpeedSource, EndOfStreamIsAFailureAndAPollIsBounded) {
    Pair p;
    speed::Reading r;
    p.send(mss(7.0, 0x80));
    p.src->poll(0.0, r);
    ASSERT_TRUE(r.valid);
    // More frames than a poll takes: the rest wait, the newest of the first batch counts.
    for (int k = 0; k < CanSpeedSource::kMaxFramesPerPoll + 10; ++k)
        p.send(mss(8.0, 0x80));
    p.src->poll(0.001, r);
    EXPECT_EQ(p.src->accepted(), 1u + CanSpeedSource::kMaxFramesPerPoll);
    p.src->poll(0.002, r);
    EXPECT_EQ(p.src->accepted(), 1u + CanSpeedSource::kMaxFramesPerPoll + 10);
    // The peer goes away: recv() gives 0, which is the end, not a frame to skip.
    ::close(p.peer);
    p.peer = -1;
    const auto t0 = std::chrono::steady_clock::now();
    p.src->poll(0.003, r);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(5));
    EXPECT_EQ(p.src->failures(), 1u);
    EXPECT_DOUBLE_EQ(r.t_s, 0.002);  // no new reading: the source goes stale
}

namespace {
can_frame speed_frame(std::uint32_t pgn, double kmh, std::uint8_t sa, bool available = true) {
    j::SpeedDistance m;
    m.pgn = pgn;
    m.source_address = sa;
    m.speed_validity = available ? j::Validity::valid : j::Validity::not_available;
    m.speed_mps = kmh / 3.6;
    m.direction = j::Direction::forward;
    return j::encode_speed_distance(m);
}
}  // namespace

TEST(CanSpeedSource, AutoTakesTheBestMessageThereIsAndSaysWhich) {
    // A tractor that sends wheel-based speed only: "auto" follows it, and status names it.
    Pair p("auto", -1);
    speed::Reading r;
    p.send(speed_frame(j::kPgnWheelBasedSpeed, 7.0, 0x21));
    p.src->poll(1.0, r);
    EXPECT_TRUE(r.valid);
    EXPECT_NEAR(r.kmh, 7.0, 0.004);
    nlohmann::json st;
    p.src->add_status(st);
    EXPECT_EQ(st["speed_can"]["setting"], "auto");
    EXPECT_EQ(st["speed_can"]["message"], "wheel");
    EXPECT_EQ(st["speed_can"]["pgn"], j::kPgnWheelBasedSpeed);
    EXPECT_EQ(st["speed_can"]["source_address"], 0x21);
    // Machine Selected Speed appears: the better message takes over at once.
    p.send(speed_frame(j::kPgnMachineSelectedSpeed, 8.0, 0x80));
    p.send(speed_frame(j::kPgnWheelBasedSpeed, 7.1, 0x21));
    p.src->poll(1.1, r);
    EXPECT_NEAR(r.kmh, 8.0, 0.004);
    p.src->add_status(st);
    EXPECT_EQ(st["speed_can"]["message"], "machine_selected");
    EXPECT_EQ(st["speed_can"]["source_address"], 0x80);
}

TEST(CanSpeedSource, ASecondEcuWithoutASpeedDoesNotKnockOutTheOneThatHasIt) {
    // Valid wheel-based speed from SA 0xF0 every 100 ms, "not available" from SA 0x31 every
    // 500 ms, for 10 s, through the selector as the loop runs it: the speed never drops out.
    Pair p("wheel", -1);
    speed::SelectorParams sp{{{speed::Source::can, 0.3}, {speed::Source::fixed, 1e9}}, 5.0};
    speed::Selector sel(sp);
    speed::Readings readings{};
    int without = 0, fallbacks = 0;
    for (int ms = 0; ms < 10000; ++ms) {
        const double t = ms * 1e-3;
        if (ms % 100 == 0) p.send(speed_frame(j::kPgnWheelBasedSpeed, 8.0, 0xF0));
        if (ms % 500 == 250) p.send(speed_frame(j::kPgnWheelBasedSpeed, 0.0, 0x31, false));
        p.src->poll(t, readings[static_cast<std::size_t>(speed::Source::can)]);
        const auto s = sel.step(t, readings);
        if (ms > 0 && (!s.has_speed || std::abs(s.kmh - 8.0) > 0.01)) ++without;
        if (s.fallback) ++fallbacks;
    }
    EXPECT_EQ(without, 0);
    EXPECT_EQ(fallbacks, 0);
    nlohmann::json st;
    p.src->add_status(st);
    EXPECT_EQ(st["speed_can"]["source_address"], 0xF0);
    // The one followed stops: no speed comes, the other having none to give.
    speed::Reading r;
    for (int k = 0; k < 3; ++k) {
        p.send(speed_frame(j::kPgnWheelBasedSpeed, 0.0, 0x31, false));
        p.src->poll(11.0 + k, r);
    }
    EXPECT_FALSE(r.valid);
}
