// The speed source order: fallback when a source goes stale, recovery when it returns,
// plausibility against jumps, and reverse / "not available" never used as speed.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "speed/selector.hpp"

using namespace sprayd::speed;

namespace {
struct Feed {
    Readings r{};
    void set(Source s, double t, double kmh, bool valid = true) {
        r[static_cast<std::size_t>(s)] = {t, kmh, valid};
    }
};
SelectorParams can_gpsd_fixed() {
    SelectorParams p;
    p.order = {{Source::can, 0.3}, {Source::gpsd, 1.5}, {Source::fixed, 1e9}};
    return p;
}
}  // namespace

TEST(SpeedSelector, FallsBackInOrderAndRecovers) {
    Selector sel(can_gpsd_fixed());
    Feed f;
    f.set(Source::fixed, 0.0, 5.0);
    std::vector<std::string> changes;
    auto run = [&](double from, double to, bool can_alive, bool gps_alive) {
        for (double t = from; t < to; t += 0.01) {
            // CAN every 100 ms, the GPS every 200 ms, at 8 km/h.
            if (can_alive && std::fmod(t + 1e-9, 0.1) < 0.01) f.set(Source::can, t, 8.0);
            if (gps_alive && std::fmod(t + 1e-9, 0.2) < 0.01) f.set(Source::gpsd, t, 8.1);
            const Selection s = sel.step(t, f.r);
            if (s.changed)
                changes.push_back(std::string(s.active ? source_name(*s.active) : "none") + "@" +
                                  std::to_string(static_cast<int>(t * 10)));
        }
    };
    run(0.0, 2.0, true, true);
    EXPECT_TRUE(changes.empty());
    run(2.0, 4.0, false, true);   // CAN frames stop: gpsd after 300 ms
    run(4.0, 7.0, false, false);  // the GPS goes too: fixed after 1.5 s
    run(7.0, 9.0, true, true);    // both come back: CAN again at once
    ASSERT_EQ(changes.size(), 3u) << ::testing::PrintToString(changes);
    EXPECT_EQ(changes[0].substr(0, 5), "gpsd@");
    EXPECT_NEAR(std::stoi(changes[0].substr(5)), 22, 1);  // 2.0 s + 0.3 s stale, in 0.1 s
    EXPECT_EQ(changes[1].substr(0, 6), "fixed@");
    EXPECT_NEAR(std::stoi(changes[1].substr(6)), 55, 1);  // last GPS fix at 3.8-4.0 s + 1.5 s
    EXPECT_EQ(changes[2].substr(0, 4), "can@");
    EXPECT_NEAR(std::stoi(changes[2].substr(4)), 72, 1);  // three frames that agree
    const Selection last = sel.step(9.0, f.r);
    EXPECT_FALSE(last.fallback);
    EXPECT_DOUBLE_EQ(last.kmh, 8.0);
}

TEST(SpeedSelector, ReverseAndNotAvailableAreNoSpeed) {
    Selector sel(can_gpsd_fixed());
    Feed f;
    f.set(Source::fixed, 0.0, 3.0);
    f.set(Source::can, 0.0, 0.0, false);  // a frame that said reverse or not available
    const Selection s = sel.step(0.01, f.r);
    EXPECT_EQ(s.active, Source::fixed);
    EXPECT_TRUE(s.fallback);
}

TEST(SpeedSelector, ImplausibleJumpIsIgnored) {
    Selector sel(can_gpsd_fixed());
    Feed f;
    f.set(Source::can, 0.0, 8.0);
    sel.step(0.0, f.r);
    f.set(Source::can, 0.1, 40.0);  // +32 km/h in 0.1 s = 89 m/s^2
    Selection s = sel.step(0.1, f.r);
    EXPECT_DOUBLE_EQ(s.kmh, 8.0);
    f.set(Source::can, 0.2, 8.3);  // +0.3 km/h in 0.2 s = 0.4 m/s^2: fine
    s = sel.step(0.2, f.r);
    EXPECT_DOUBLE_EQ(s.kmh, 8.3);
    // Spikes between good readings are filtered out.
    for (int k = 3; k < 9; ++k) {
        const double t = k * 0.1;
        f.set(Source::can, t, k % 2 ? 40.0 : 8.3);
        s = sel.step(t, f.r);
        EXPECT_DOUBLE_EQ(s.kmh, 8.3) << t;
        EXPECT_EQ(s.active, Source::can);
    }
    // A source that stays at an impossible value goes stale (the next source takes over) and,
    // after the gap, starts a new track: each is reported as a change.
    f.set(Source::fixed, 0.8, 4.0);
    int changes = 0;
    bool saw_fixed = false;
    for (int k = 9; k < 20; ++k) {
        const double t = k * 0.1;
        f.set(Source::can, t, 40.0);
        s = sel.step(t, f.r);
        if (s.changed) ++changes;
        saw_fixed = saw_fixed || s.active == Source::fixed;
    }
    EXPECT_TRUE(saw_fixed);
    EXPECT_EQ(changes, 2);
    EXPECT_EQ(s.active, Source::can);
    EXPECT_DOUBLE_EQ(s.kmh, 40.0);
}

TEST(SpeedSelector, NoSourceAtAll) {
    SelectorParams p;
    p.order = {{Source::can, 0.3}};
    Selector sel(p);
    Feed f;
    const Selection s = sel.step(1.0, f.r);
    EXPECT_FALSE(s.has_speed);
    EXPECT_FALSE(s.active.has_value());
    EXPECT_TRUE(s.fallback);
    EXPECT_EQ(parse_source("gpsd"), Source::gpsd);
    EXPECT_FALSE(parse_source("radar").has_value());
}

TEST(SpeedSelector, ATypedSpeedNobodyTypedIsNoLoss) {
    // The simulated sprayer without a scenario: only the typed speed, and nothing typed yet.
    SelectorParams p;
    p.order = {{Source::fixed, 1e9}};
    Selector sel(p);
    Feed f;
    Selection s = sel.step(1.0, f.r);
    EXPECT_FALSE(s.has_speed);
    EXPECT_FALSE(s.fallback);
    f.set(Source::fixed, 2.0, 6.0);
    s = sel.step(2.0, f.r);
    EXPECT_EQ(s.active, Source::fixed);
    EXPECT_FALSE(s.fallback);
    // Ahead of a source that was seen and went: that one is lost, typed speed or not.
    SelectorParams q;
    q.order = {{Source::fixed, 1e9}, {Source::sim, 0.5}};
    Selector sel2(q);
    Feed g;
    g.set(Source::sim, 0.0, 8.0);
    EXPECT_FALSE(sel2.step(0.0, g.r).fallback);
    EXPECT_TRUE(sel2.step(1.0, g.r).fallback);  // sim stale, nothing typed
}
