#include <gtest/gtest.h>

#include <cmath>

#include "model/direction_delay.hpp"

using sprayd::model::DirectionDelay;

namespace {
// Drives a ramp from `t0` in direction `dir` and returns when the output first moves.
double first_motion(DirectionDelay& d, double t0, int dir) {
    const double dt = 0.0005;
    double x = 0.0;
    d.reset(0.0, 0.0);
    for (double t = dt; t < t0; t += dt)
        d.push(t, 0.0, 0);
    for (double t = t0; t < t0 + 1.0; t += dt) {
        x += dir * 0.01;
        d.push(t, x, dir);
        if (std::abs(d.output()) > 1e-12) return t;
    }
    return NAN;
}
}  // namespace

TEST(DirectionDelay, EachDirectionItsOwnDelayFromRest) {
    DirectionDelay d(0.23, 0.15, 1.0, 0.0005);
    EXPECT_NEAR(first_motion(d, 1.0, +1) - 1.0, 0.23, 0.001);
    EXPECT_NEAR(first_motion(d, 1.0, -1) - 1.0, 0.15, 0.001);
}

TEST(DirectionDelay, OutputNeverRewinds) {
    // Closing, then opening: h falls from 0.23 to 0.15, but t - h only moves forward, so the
    // output traces the recorded path without jumping back to older values.
    DirectionDelay d(0.23, 0.15, 1.0, 0.001);
    d.reset(0.0, 0.0);
    double x = 0.0, last_tau = -1.0;
    for (int k = 1; k <= 2000; ++k) {
        const double t = k * 0.001;
        const int dir = k < 1000 ? 1 : -1;
        x += dir * 0.001;
        d.push(t, x, dir);
        const double tau = t - d.delay_s();
        EXPECT_GE(tau, last_tau - 1e-12);
        last_tau = tau;
    }
    EXPECT_NEAR(d.delay_s(), 0.15, 1e-12);
}

TEST(DirectionDelay, ReversalOntoLongerDelayWaits) {
    // Opening (0.15), then closing (0.23): h rises at rate 1, so the output holds for 0.08 s.
    DirectionDelay d(0.23, 0.15, 1.0, 0.001);
    d.reset(0.0, 0.0);
    for (int k = 1; k <= 500; ++k)
        d.push(k * 0.001, -0.001 * k, -1);
    const double held = d.output();
    d.push(0.501, -0.499, 1);
    for (int k = 502; k <= 570; ++k) {
        d.push(k * 0.001, -0.5 + 0.001 * (k - 500), 1);
        EXPECT_NEAR(d.output(), held, 1e-3) << k;
    }
}
