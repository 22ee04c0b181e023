// The pump ripple's period, measured from the boom pressure of the evaluation model.
#include <gtest/gtest.h>

#include <cmath>

#include "control/ripple_period.hpp"
#include "model/evaluation_model.hpp"

using namespace sprayd;

namespace {
// The estimate after `seconds` of the boom at rest at 3 bar, pump at `rpm`.
std::size_t measured_samples(double rpm, double ripple = 1.0, double seconds = 1.0) {
    model::PlantParams pp;
    pp.pump.speed_rpm = rpm;
    pp.pump.ripple = ripple;
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(3e5));
    control::RipplePeriod rp(0.025, 0.08, 1.0 / 23.0, 0.001);
    for (int k = 0; k < static_cast<int>(seconds * 1000); ++k) {
        rp.push(plant.measured_pressure_pa());
        plant.step(0.0, 0.001);
    }
    return rp.period_samples();
}
}  // namespace

TEST(RipplePeriod, FoundAtEveryPtoAndEngineSpeed) {
    // A two-piston pump ripples at twice its shaft speed: 15 Hz at 450 rpm, 33 Hz at 1000 rpm.
    for (double rpm : {450.0, 540.0, 690.0, 850.0, 1000.0}) {
        const double period_ms = 60.0 / (2.0 * rpm) * 1000.0;
        EXPECT_NEAR(static_cast<double>(measured_samples(rpm)), period_ms, 1.0) << rpm << " rpm";
    }
}

TEST(RipplePeriod, WithoutRippleTheFirstGuessStays) {
    EXPECT_EQ(measured_samples(540.0, 0.0), 43u);  // 1/23 s, the design's pump
}

TEST(RipplePeriod, AMovingPressureDoesNotPassForARipple) {
    // A ramp without ripple: D(L) grows with the lag, a minimum at the edge of the range only.
    control::RipplePeriod rp(0.025, 0.08, 1.0 / 23.0, 0.001);
    for (int k = 0; k < 1000; ++k)
        rp.push(2e5 + 1e5 * k * 0.001);
    EXPECT_EQ(rp.period_samples(), 43u);
}
