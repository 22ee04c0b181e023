// The daemon's one clock: loop time on a wall-clock base, and a system clock step seen once.
#include <gtest/gtest.h>

#include "time_base.hpp"

using sprayd::daemon::TimeBase;

namespace {
std::int64_t g_system_ms = 1'765'000'000'000;  // 2025-12-06
std::int64_t g_steady_ms = 5'000;
std::int64_t system_ms() {
    return g_system_ms;
}
std::int64_t steady_ms() {
    return g_steady_ms;
}
void advance(std::int64_t ms) {
    g_system_ms += ms;
    g_steady_ms += ms;
}
}  // namespace

TEST(TimeBase, LoopTimeOnTheWallClockOfTheLoopsStart) {
    TimeBase tb(system_ms, steady_ms);
    advance(700);  // the history opened; then the loop starts
    tb.anchor(0.0);
    const std::int64_t start = g_system_ms;
    advance(2500);
    EXPECT_EQ(tb.ms(2.5), start + 2500);
    EXPECT_FALSE(tb.follow_system_clock()) << "no step: the clocks went on together";
}

TEST(TimeBase, AStepOfTheSystemClockIsSeenOnceAndFollowed) {
    TimeBase tb(system_ms, steady_ms);
    tb.anchor(0.0);
    const std::int64_t start = g_system_ms;
    advance(10'000);
    g_system_ms += 3'600'000;  // GPS sets the time an hour on
    const auto step = tb.follow_system_clock();
    ASSERT_TRUE(step);
    EXPECT_EQ(*step, 3'600'000);
    EXPECT_EQ(tb.ms(10.0), start + 10'000 + 3'600'000) << "times from here on follow the clock";
    EXPECT_FALSE(tb.follow_system_clock()) << "a step is reported once";
    g_system_ms -= 400;  // NTP slewing and small corrections are no step
    EXPECT_FALSE(tb.follow_system_clock());
    g_system_ms -= 7'200'000;
    const auto back = tb.follow_system_clock();
    ASSERT_TRUE(back);
    EXPECT_LT(*back, -7'000'000);
}
