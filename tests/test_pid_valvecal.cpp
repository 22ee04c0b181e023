// The baselines' laws by hand: the PID and the commercial valve logic.
#include <gtest/gtest.h>

#include "control/pid.hpp"
#include "control/valvecal.hpp"

using namespace sprayd;

namespace {
control::ControlInput at(double pressure_bar, double setpoint_bar) {
    control::ControlInput in;
    in.pressure_pa = pressure_bar * 1e5;
    in.setpoint_pa = setpoint_bar * 1e5;
    in.nozzles_open = in.nozzles_total = 48;
    return in;
}
}  // namespace

TEST(Pid, ProportionalAndIntegralByHand) {
    control::PidParams p;
    p.kp_v_per_bar = 3.0;
    p.ti_s = 1.0;
    p.td_s = 0.0;
    control::Pid c(p, 0.001);
    c.reset(2.0e5);
    // Below the set-point by 0.5 bar: K_p e, the integral starts from zero.
    EXPECT_NEAR(c.update(at(2.0, 2.5)), 3.0 * 0.5, 1e-9);
    // One period later the integral holds e dt.
    EXPECT_NEAR(c.update(at(2.0, 2.5)), 3.0 * (0.5 + 0.5 * 0.001 / 1.0), 1e-9);
}

TEST(Pid, SaturatesWithoutWindingUp) {
    control::PidParams p;
    p.kp_v_per_bar = 3.0;
    p.ti_s = 1.0;
    p.td_s = 0.0;
    p.window_s = 0.001;
    control::Pid c(p, 0.001);
    c.reset(1.0e5);
    for (int k = 0; k < 5000; ++k)
        EXPECT_LE(c.update(at(1.0, 5.0)), p.u_max_v);
    // The integral grew only until the output saturated (K_p (4 bar + I) = 14 V, I = 0.67
    // bar s), not over the 5 s: at the set-point the output is K_p I, not 14 V.
    EXPECT_NEAR(c.update(at(5.0, 5.0)), 14.0 - 3.0 * 4.0, 0.05);
}

TEST(ValveCal, DigitsMakeTheCalibrationNumber) {
    control::ValveCalParams p;
    p.backlash = 1;
    p.speed = 2;
    p.brake_point = 3;
    p.dead_band = 1;
    EXPECT_EQ(p.number(), 1231);
    EXPECT_DOUBLE_EQ(p.brake_point_pct(), 30.0);
    p.brake_point = 0;
    EXPECT_DOUBLE_EQ(p.brake_point_pct(), 5.0);
}

TEST(ValveCal, PulseLengthFromSpeedBrakePointAndBacklash) {
    control::ValveCalParams p;
    p.speed = 2;
    p.pulse_ms_per_pct = 0.5;
    p.brake_point = 3;  // 30 %
    p.brake_factor = 0.5;
    p.backlash = 4;
    p.backlash_ms = 10.0;
    p.dead_band = 1;
    p.cycle_s = 0.3;
    p.window_s = 0.001;  // one sample: the error is the reading's
    auto pulse_ms = [&](control::ValveCal& c, double pressure, double setpoint) {
        int n = 0;
        for (int k = 0; k < 300; ++k)
            if (c.update(at(pressure, setpoint)) != 0.0) ++n;
        return n;
    };
    control::ValveCal c(p, 0.001);
    c.reset(2.0e5);
    // 50 % low, beyond the brake point: 2 x 0.5 ms per % -> 50 ms of full voltage.
    EXPECT_EQ(pulse_ms(c, 1.0, 2.0), 50);
    // 10 % low, inside the brake point: half as long -> 5 ms.
    EXPECT_EQ(pulse_ms(c, 1.8, 2.0), 5);
    // 10 % high: the other way, plus the backlash 4 x 10 ms.
    EXPECT_EQ(pulse_ms(c, 2.2, 2.0), 45);
    // Inside the dead band: nothing.
    EXPECT_EQ(pulse_ms(c, 1.99, 2.0), 0);
}
