#include <gtest/gtest.h>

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
