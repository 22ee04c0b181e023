#include <gtest/gtest.h>

#include <cmath>

#include "model/reduced_model.hpp"

using namespace sprayd::model;

TEST(ReducedModel, DeadZoneEq17) {
    EXPECT_DOUBLE_EQ(dead_zone(2.0, 2.72, 2.72), 0.0);
    EXPECT_DOUBLE_EQ(dead_zone(-2.71, 2.72, 2.72), 0.0);
    EXPECT_NEAR(dead_zone(12.0, 2.72, 2.72), 9.28, 1e-12);
    EXPECT_NEAR(dead_zone(-12.0, 2.72, 2.72), -9.28, 1e-12);
    // c0 < c1: the jump at the stiction bound.
    EXPECT_DOUBLE_EQ(dead_zone(2.9, 2.0, 3.0), 0.0);
    EXPECT_NEAR(dead_zone(3.0, 2.0, 3.0), 1.0, 1e-12);
}

TEST(ReducedModel, Eq20AndEq23AreInverse) {
    const ReducedParams r;
    EXPECT_NEAR(std::pow(sqrt_pressure_of_angle(r, 69.913), 2) / 1e5, 2.0, 1e-3);
    EXPECT_NEAR(std::pow(sqrt_pressure_of_angle(r, 71.457), 2) / 1e5, 3.0, 1e-3);
    for (double bar : {0.5, 2.0, 3.0, 6.0}) {
        const double x = angle_of_pressure(r, bar * 1e5);
        EXPECT_NEAR(std::pow(sqrt_pressure_of_angle(r, x), 2), bar * 1e5, 1e-6);
    }
}

TEST(ReducedModel, IntegratorBehindDeadZoneAndDelay) {
    ReducedParams r;
    ReducedModel m(r, 0.001);
    m.reset_steady(70.0);
    for (int k = 0; k < 1000; ++k)
        m.step(2.5, 0.001);
    EXPECT_DOUBLE_EQ(m.valve_deg(), 70.0);  // inside the dead zone
    for (int k = 0; k < 1000; ++k)
        m.step(12.0, 0.001);
    EXPECT_NEAR(m.valve_deg(), 70.0 + 1.71 * 9.28, 1e-9);  // (16)
    // The output follows the angle 0.23 s late while closing.
    EXPECT_NEAR(m.delayed_valve_deg(), 70.0 + 1.71 * 9.28 * (1.0 - 0.23), 1e-6);
}
