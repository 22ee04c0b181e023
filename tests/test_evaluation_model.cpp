// The evaluation model against the figures the paper and the physics give.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "model/evaluation_model.hpp"
#include "model/reduced_model.hpp"

using namespace sprayd::model;

namespace {
constexpr double kBar = 1e5;

PlantParams quiet() {
    PlantParams p;
    p.pump.ripple = 0.0;
    p.sensor.noise_bar = 0.0;
    return p;
}

// Mean sensor pressure with the valve held (0 V keeps a valve at rest stuck), over `avg_s`
// after `settle_s`; 1 s holds exactly 23 ripple periods.
double held_pressure(EvaluationModel& m, double deg, double settle_s = 1.5, double avg_s = 1.0) {
    m.reset_steady(deg);
    for (int k = 0; k < static_cast<int>(settle_s * 1000); ++k)
        m.step(0.0, 0.001);
    double sum = 0.0;
    const int n = static_cast<int>(avg_s * 1000);
    for (int k = 0; k < n; ++k) {
        m.step(0.0, 0.001);
        sum += m.sensor_pressure_true_pa();
    }
    return sum / n;
}
}  // namespace

TEST(EvaluationModel, StaticMapMatchesEq20WithTableII) {
    EvaluationModel m{PlantParams{}};  // with ripple and noise: the full model as it runs
    const ReducedParams t2;
    for (double bar = 0.5; bar <= 6.0 + 1e-9; bar += 0.25) {
        const double deg = angle_of_pressure(t2, bar * kBar);  // (23) = (20) inverted
        const double got = held_pressure(m, deg);
        EXPECT_NEAR(got / (bar * kBar), 1.0, 0.01) << bar << " bar at " << deg << " deg";
        EXPECT_NEAR(m.valve_deg(), deg, 1e-9);  // held
    }
}

TEST(EvaluationModel, PaperAnglesGiveTwoAndThreeBar) {
    EvaluationModel m{PlantParams{}};
    EXPECT_NEAR(held_pressure(m, 69.913) / kBar, 2.0, 0.02);
    EXPECT_NEAR(held_pressure(m, 71.457) / kBar, 3.0, 0.03);
}

TEST(EvaluationModel, SteadyAngleInvertsSteadyPressure) {
    EvaluationModel m{PlantParams{}};
    for (double bar : {0.5, 1.0, 2.0, 3.0, 5.0, 6.5}) {
        const double deg = m.steady_angle_deg(bar * kBar);
        EXPECT_NEAR(m.steady_pressure_pa(deg) / kBar, bar, 1e-6);
    }
}

TEST(EvaluationModel, StictionHoldsBelowFsAndReleasesAbove) {
    // c1 = F_s R / Bl = 2.72 V: in steady state i = u/R, so |Bl i| < F_s below 2.72 V.
    for (double sign : {1.0, -1.0}) {
        EvaluationModel m{quiet()};
        m.reset_steady(70.0);
        for (int k = 0; k < 2000; ++k)
            m.step(sign * 2.70, 0.001);
        EXPECT_DOUBLE_EQ(m.valve_deg(), 70.0) << "moved at 2.70 V";
        EXPECT_TRUE(m.stuck());
        for (int k = 0; k < 2000; ++k)
            m.step(sign * 2.80, 0.001);
        EXPECT_GT(sign * (m.valve_deg() - 70.0), 0.05) << "did not move at 2.80 V";
    }
}

TEST(EvaluationModel, SlidingSpeedIsKmTimesDeadZone) {
    // (16)-(17): dx1/dt = K_m (u - c0 sign(u)) once the fast parts have settled.
    for (double u : {6.0, 12.0, -9.0}) {
        EvaluationModel m{quiet()};
        m.reset_steady(70.0);
        for (int k = 0; k < 100; ++k)
            m.step(u, 0.001);
        const double x0 = m.valve_deg();
        for (int k = 0; k < 200; ++k)
            m.step(u, 0.001);
        const double speed = (m.valve_deg() - x0) / 0.2;
        EXPECT_NEAR(speed, 1.71 * (u - 2.72 * (u > 0 ? 1 : -1)), 0.01 * std::abs(speed)) << u;
    }
}

TEST(EvaluationModel, ValveStopsAtZeroVolts) {
    // Large damping: the ball stalls within milliseconds of the voltage going to zero (15).
    EvaluationModel m{quiet()};
    m.reset_steady(70.0);
    for (int k = 0; k < 200; ++k)
        m.step(12.0, 0.001);
    for (int k = 0; k < 10; ++k)
        m.step(0.0, 0.001);
    EXPECT_TRUE(m.stuck());
    const double x = m.valve_deg();
    for (int k = 0; k < 100; ++k)
        m.step(0.0, 0.001);
    EXPECT_DOUBLE_EQ(m.valve_deg(), x);
}

TEST(EvaluationModel, MoveReachesPressureAfterDirectionDelay) {
    // From rest, a move towards closing reaches the pressure 0.23 s later, towards opening
    // 0.15 s later (the compliant motor mount).
    for (double u : {12.0, -12.0}) {
        EvaluationModel m{quiet()};
        m.reset_steady(70.0);
        for (int k = 0; k < 500; ++k)
            m.step(0.0, 0.001);
        const double x3_rest = m.valve_pressure_pa();
        double t_valve = NAN, t_pressure = NAN;
        const double t0 = m.time_s();
        for (int k = 0; k < 600 && std::isnan(t_pressure); ++k) {
            m.step(u, 0.001);
            if (std::isnan(t_valve) && std::abs(m.valve_deg() - 70.0) > 1e-6) t_valve = m.time_s();
            if (std::abs(m.valve_pressure_pa() - x3_rest) > 1e-6 * x3_rest) t_pressure = m.time_s();
        }
        ASSERT_FALSE(std::isnan(t_valve));
        ASSERT_FALSE(std::isnan(t_pressure));
        const double expected = u > 0 ? 0.23 : 0.15;
        EXPECT_NEAR(t_pressure - t_valve, expected, 0.002) << "u = " << u;
        EXPECT_LT(t_valve - t0, 0.003);  // the motor itself answers within ms
    }
}

TEST(EvaluationModel, PumpRippleAt23Hz) {
    EvaluationModel m{PlantParams{}};
    m.reset_steady(71.457);
    for (int k = 0; k < 1000; ++k)
        m.step(0.0, 0.001);
    std::vector<double> y;
    for (int k = 0; k < 4000; ++k) {
        m.step(0.0, 0.001);
        y.push_back(m.measured_pressure_pa());
    }
    const double n = static_cast<double>(y.size());
    double mean = 0;
    for (double v : y)
        mean += v / n;
    double best_hz = 0, best = 0, rms = 0;
    for (double v : y)
        rms += (v - mean) * (v - mean) / n;
    for (double hz = 2.0; hz <= 200.0; hz += 0.25) {
        std::complex<double> acc = 0;
        for (std::size_t k = 0; k < y.size(); ++k)
            acc += (y[k] - mean) *
                   std::polar(1.0, -2.0 * std::numbers::pi * hz * static_cast<double>(k) * 0.001);
        if (std::abs(acc) > best) {
            best = std::abs(acc);
            best_hz = hz;
        }
    }
    EXPECT_NEAR(best_hz, 23.0, 0.25);
    // Visible but not harmful (section VIII): a few percent at the boom.
    const double ripple_pct = 100.0 * std::sqrt(2.0 * rms) / mean;
    EXPECT_GT(ripple_pct, 0.5);
    EXPECT_LT(ripple_pct, 5.0);
}

TEST(EvaluationModel, ClosingNozzlesRaisesPressure) {
    EvaluationModel m{quiet()};
    const double all = held_pressure(m, 70.5);
    m.set_nozzles_open(24);
    const double half = held_pressure(m, 70.5);
    EXPECT_GT(half, all * 1.2);
    EXPECT_EQ(m.nozzles_open(), 24);
}

TEST(EvaluationModel, HydraulicsSettleInTensOfMilliseconds) {
    // A section switch is a step into the hydraulics that bypasses the valve delay: the
    // accumulator and duct answer it in tens of ms (about 90 ms at 2.4 bar; the accumulator
    // cannot be smaller and still keep the ripple's peaks under the relief valve at 6 bar:
    // docs/MODEL.md).
    EvaluationModel m{quiet()};
    const double p0 = held_pressure(m, 70.5, 0.5, 0.01);
    m.set_nozzles_open(36);
    const double p_end = m.steady_pressure_pa(70.5);
    double t63 = NAN;
    for (int k = 1; k <= 1000 && std::isnan(t63); ++k) {
        m.step(0.0, 0.001);
        if (m.sensor_pressure_true_pa() - p0 >= 0.632 * (p_end - p0)) t63 = k * 0.001;
    }
    EXPECT_GT(t63, 0.010);
    EXPECT_LT(t63, 0.120);
}

TEST(EvaluationModel, ReliefValveLimitsToSevenBar) {
    EvaluationModel m{quiet()};
    const double p = held_pressure(m, 90.0);  // return fully closed: 25 bar without relief
    EXPECT_GT(p / kBar, 7.0);
    EXPECT_LT(p / kBar, 7.5);
    EXPECT_GT(m.check_valve_flow_m3s(), 0.0);
}

TEST(EvaluationModel, PumpMeanFlowIsKp) {
    EvaluationModel m{PlantParams{}};
    double sum = 0;
    const int n = 100000;
    for (int k = 0; k < n; ++k)
        sum += m.pump_flow_m3s(k * 1e-5);  // 1 s, 11.5 revolutions
    EXPECT_NEAR(sum / n * 60000.0, PlantParams{}.pump.mean_flow_lpm, 0.5);
}
