#include <gtest/gtest.h>

#include <cmath>

#include "sim/metrics.hpp"

using namespace sprayd::sim;

TEST(Metrics, SettleTimeOnMovingMean) {
    Trace tr;
    for (int k = 0; k < 3000; ++k) {
        const double t = k * 0.001;
        tr.t_s.push_back(t);
        // 2 bar, then a ramp to 3 bar between 1.0 and 1.5 s.
        double p = t < 1.0 ? 2.0 : (t < 1.5 ? 2.0 + 2.0 * (t - 1.0) : 3.0);
        tr.pressure_pa.push_back(p * 1e5);
    }
    const auto ts = settle_time(tr, 1.0, 3.0e5);
    ASSERT_TRUE(ts.has_value());
    // The 50 ms mean enters +-2 % (2.94 bar) when mean(t-0.05..t) = 2.94: t = 1.495.
    EXPECT_NEAR(*ts, 1.495, 0.002);
    EXPECT_NEAR(overshoot_pct(tr, 1.0, 2.0e5, 3.0e5), 0.0, 1e-9);
}

TEST(Metrics, NeverSettledAndOvershoot) {
    Trace tr;
    for (int k = 0; k < 2000; ++k) {
        tr.t_s.push_back(k * 0.001);
        tr.pressure_pa.push_back(k < 1000 ? 2.0e5 : 3.5e5);
    }
    EXPECT_FALSE(settle_time(tr, 1.0, 3.0e5).has_value());
    EXPECT_NEAR(overshoot_pct(tr, 1.0, 2.0e5, 3.0e5), 50.0, 1e-9);
}

namespace {
// 2 bar until t = 1 s, then `shape(t)` until `end_s`, sampled every 1 ms.
template <class F>
Trace synthetic(double end_s, F shape) {
    Trace tr;
    for (int k = 0; k < static_cast<int>(end_s * 1000.0); ++k) {
        const double t = k * 0.001;
        tr.t_s.push_back(t);
        tr.pressure_pa.push_back((t < 1.0 ? 2.0 : shape(t)) * 1e5);
    }
    return tr;
}
}  // namespace

TEST(Metrics, StepFiguresSettleWithinTheHoldOnly) {
    // A ramp to 3 bar over 0.5 s, then 3 bar: inside +-2 % (2.94 bar) on the 50 ms mean from
    // t = 1.495 s, 0.495 s after the step.
    const auto ramp = [](double t) { return t < 1.5 ? 2.0 + 2.0 * (t - 1.0) : 3.0; };
    const Trace tr = synthetic(12.0, ramp);
    const auto f = step_figures(tr, 1.0, 11.0, 2e5, 3e5);
    ASSERT_TRUE(f.settle_s);
    EXPECT_NEAR(*f.settle_s, 0.495, 0.002);
    EXPECT_NEAR(f.overshoot_pct, 0.0, 1e-9);
    // A hold that ends on the way in (inside for 25 ms of a 50 ms mean) did not settle.
    EXPECT_FALSE(step_figures(tr, 1.0, 1.52, 2e5, 3e5).settle_s);

    // Inside, then out again at 5 s (a stall after a good start): it settles only when it is
    // back, and overshoot counts what went beyond.
    const Trace leaves =
        synthetic(12.0, [](double t) { return t < 5.0 ? 3.0 : (t < 6.0 ? 3.3 : 3.0); });
    const auto g = step_figures(leaves, 1.0, 11.0, 2e5, 3e5);
    ASSERT_TRUE(g.settle_s);
    EXPECT_NEAR(*g.settle_s, 5.04, 0.002);  // the 50 ms mean back under 3.06 bar
    EXPECT_NEAR(g.overshoot_pct, 30.0, 1e-6);
}

TEST(Metrics, StuckMeansMoreThanTwoPercentOffTenSecondsAfterTheChange) {
    // A 4 -> 1.5 bar ramp that stops at 2.46 bar: stuck; one that ends 1 % high: not stuck.
    const Trace stalled = synthetic(13.0, [](double) { return 2.46; });
    const auto e = error_after_pct(stalled, 2.5, 1.5e5);
    ASSERT_TRUE(e);
    EXPECT_NEAR(*e, 64.0, 1e-6);
    EXPECT_TRUE(stuck(e));
    const Trace close = synthetic(13.0, [](double) { return 1.515; });
    const auto c = error_after_pct(close, 2.5, 1.5e5);
    ASSERT_TRUE(c);
    EXPECT_NEAR(*c, 1.0, 1e-6);
    EXPECT_FALSE(stuck(c));
    EXPECT_TRUE(stuck(-2.01));
    EXPECT_FALSE(stuck(-1.99));
    // It is judged at 10 s, not before: a run still 30 % off at 5 s that is there by 9 s is fine.
    const Trace slow = synthetic(13.0, [](double t) { return t < 9.0 ? 1.95 : 1.5; });
    EXPECT_FALSE(stuck(error_after_pct(slow, 2.5, 1.5e5)));
    // A run too short to tell counts as stuck.
    EXPECT_FALSE(error_after_pct(close, 5.0, 1.5e5));
    EXPECT_TRUE(stuck(error_after_pct(close, 5.0, 1.5e5)));
}

TEST(Metrics, SettleRatioToTheOracle) {
    EXPECT_DOUBLE_EQ(*settle_ratio(0.6, 0.5), 1.2);
    EXPECT_DOUBLE_EQ(*settle_ratio(0.5, 0.5), 1.0);
    EXPECT_TRUE(std::isinf(*settle_ratio(std::nullopt, 0.5)));  // never settled
    EXPECT_FALSE(settle_ratio(0.6, std::nullopt));              // no yardstick
}

TEST(Metrics, TrackingErrorOfARamp) {
    // The set-point falls at 1 bar/s from 4 bar; the pressure lags 0.2 s behind it: 0.2 bar off,
    // against set-points from 4 to 2 bar: the mean of 0.2/sp over the ramp.
    Trace tr;
    for (int k = 0; k <= 2000; ++k) {
        const double t = k * 0.001;
        tr.t_s.push_back(t);
        tr.setpoint_pa.push_back((4.0 - t) * 1e5);
        tr.pressure_pa.push_back((4.2 - t) * 1e5);
    }
    // mean over [0.5, 2] s of 0.2 / (4 - t) (the 50 ms mean of a line lags it by 25 ms)
    double expected = 0.0;
    int n = 0;
    for (int k = 500; k <= 2000; ++k) {
        const double t = k * 0.001;
        expected += (0.2 + 0.0245) / (4.0 - t);
        ++n;
    }
    EXPECT_NEAR(tracking_error_pct(tr, 0.5, 2.0), 100.0 * expected / n, 0.05);
}
