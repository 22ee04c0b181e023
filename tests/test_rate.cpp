// Rate to pressure: the figures an operator checks against the nozzle chart.
#include <gtest/gtest.h>

#include "rate/rate.hpp"

using namespace sprayd::rate;

TEST(Rate, TwoHundredLitresAtEightKmhWithAn04FlatFan) {
    const NozzleRating n;                                   // 1.58 L/min at 3 bar, 0.5 m spacing
    EXPECT_NEAR(nozzle_flow_lpm(n, 200, 8), 1.3333, 1e-4);  // 200 * 8 * 0.5 / 600
    EXPECT_NEAR(pressure_for_rate_bar(n, 200, 8), 2.136, 5e-4);
    EXPECT_NEAR(rate_for_pressure_lha(n, 2.136, 8), 200.0, 0.05);
    EXPECT_NEAR(pressure_for_flow_bar(n, 1.58), 3.0, 1e-12);
}

TEST(Rate, DoubleTheSpeedFourTimesThePressure) {
    const NozzleRating n;
    EXPECT_NEAR(pressure_for_rate_bar(n, 150, 12) / pressure_for_rate_bar(n, 150, 6), 4.0, 1e-9);
    NozzleRating lin = n;
    lin.exponent = 1.0;  // a flow proportional to pressure
    EXPECT_NEAR(pressure_for_rate_bar(lin, 150, 12) / pressure_for_rate_bar(lin, 150, 6), 2.0,
                1e-9);
}

TEST(Rate, StandingStill) {
    const NozzleRating n;
    EXPECT_EQ(pressure_for_rate_bar(n, 200, 0), 0.0);
    EXPECT_EQ(rate_for_pressure_lha(n, 3.0, 0), 0.0);
}
