// The ways sprayd's controller once failed on real sprayers, each on one plant of its class,
// through the supervisor as the daemon runs it (pressure mode, every section open).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/sprayd_controller.hpp"
#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "population_factors.hpp"
#include "sim/control_benchmark.hpp"
#include "sim/metrics.hpp"

using namespace sprayd;

namespace {
constexpr double kDt = 0.001;

struct Outcome {
    double settle_s = std::numeric_limits<double>::infinity();  // after the change, +-2 %
    double late_error_pct = 0;          // mean over the last second, against the final set-point
    bool overpressure = false;          // the alarm was raised at any time after the change
    int pulses_late = 0;                // motor starts (0 -> driven) over the last `quiet_s`
    double min_bar = 1e9, max_bar = 0;  // true boom pressure after the change
};

// Starts at rest at `from_bar` in pressure mode, holds it for 3 s (regulation starts and the
// controller meets the valve), then follows `setpoint(t)` (t from the change) for `run_s`.
template <class Setpoint>
Outcome run(const model::PlantParams& pp, double from_bar, Setpoint setpoint, double run_s,
            double final_bar, double quiet_s = 3.0) {
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));
    control::SpraydController ctl{control::SpraydParams{}, kDt};
    control::Supervisor sup{control::SafetyParams{}, control::RegulationParams{},
                            rate::NozzleRating{}};
    sup.set_controller(&ctl);
    sup.set_sections(0x3F);
    sup.set_pressure_setpoint(from_bar);
    sup.set_mode(control::Mode::pressure);
    Outcome o;
    sim::Trace tr;
    const double t_change = 3.0, t_end = t_change + run_s;
    double last_u = 0.0;
    for (long k = 0;; ++k) {
        const double t = static_cast<double>(k) * kDt;
        if (t >= t_end) break;
        if (t >= t_change) sup.set_pressure_setpoint(setpoint(t - t_change));
        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = plant.nozzles_total();
        in.nozzles_for_sections = plant.nozzles_open();
        const auto out = sup.step(in);
        if (t >= t_change) {
            tr.t_s.push_back(t);
            tr.pressure_pa.push_back(in.pressure_pa);
            o.overpressure = o.overpressure || sup.alarm(control::Alarm::overpressure);
            const double bar = plant.sensor_pressure_true_pa() * 1e-5;
            o.min_bar = std::min(o.min_bar, bar);
            o.max_bar = std::max(o.max_bar, bar);
            if (t >= t_end - quiet_s && last_u == 0.0 && out.voltage_v != 0.0) ++o.pulses_late;
        }
        last_u = out.voltage_v;
        plant.step(out.voltage_v, kDt);
    }
    if (const auto ts = sim::settle_time(tr, t_change, final_bar * 1e5))
        o.settle_s = *ts - t_change;
    o.late_error_pct =
        100.0 * (sim::mean_pressure(tr, t_end - 1.0, t_end) / (final_bar * 1e5) - 1.0);
    return o;
}

Outcome step(const model::PlantParams& pp, double from_bar, double to_bar, double run_s = 12.0) {
    return run(
        pp, from_bar, [=](double) { return to_bar; }, run_s, to_bar);
}

// A plant of the population benchmark by its factors (as `spraybench control --scenario
// population --detail` prints them), every nozzle open, the transducer's own noise seed.
model::PlantParams population_plant(double km, double coulomb, double stiction, double closing_s,
                                    double opening_s, double gas_l, double rpm, double flow,
                                    double noise) {
    return sim::population_params(
        test::population_factors(km, coulomb, stiction, closing_s, opening_s, gas_l, rpm, flow, noise),
        model::PlantParams{});
}
}  // namespace

// 1. Stall with the motor energised: the valve's breakaway is above the design's c1, so the
// near-target drive c1 + k_p e does not move it. The controller must see that the boom shows
// nothing of the drive and raise it, not learn the motion that never happened into its bias.
TEST(SpraydRegression, StallAboveTheDesignDeadZoneOnAStepDown) {
    model::PlantParams pp = model::perturbed(model::PlantParams{}, 0.7, 1.3);
    pp.valve.delay_opening_s = 0.22;
    const Outcome o = step(pp, 5.0, 1.0);
    EXPECT_LT(o.settle_s, 4.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);  // not stuck 10 s after the change
}

TEST(SpraydRegression, StallOnARampDownWithAWiderDeadZone) {
    const model::PlantParams pp = model::perturbed(model::PlantParams{}, 1.0, 1.2);
    // 4 -> 1.5 bar at 1 bar/s, then held.
    const Outcome o = run(
        pp, 4.0, [](double t) { return std::max(1.5, 4.0 - t); }, 10.0, 1.5);
    EXPECT_LT(o.settle_s, 5.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
}

// 2. Pump speed: a 1/23 s mean does not average out the ripple of a pump at 540 rpm (18 Hz),
// and the start-up trust gate that waits for a quiet innovation never opened.
TEST(SpraydRegression, PumpAt540RpmRegulates) {
    model::PlantParams pp;
    pp.pump.speed_rpm = 540.0;
    const Outcome o = step(pp, 3.0, 2.0, 6.0);
    EXPECT_LT(o.settle_s, 1.5);
    EXPECT_NEAR(o.late_error_pct, 0.0, 1.0);
}

// 3. Overpressure limit cycle: a blind first move on a fast valve overshot past 6.5 bar; the
// supervisor drove the valve open and reset the controller, which forgot the valve and did it
// again (a 0.3-6.7 bar cycle). The first move must stay under the limit and the step settle.
TEST(SpraydRegression, FastValveStepsUpWithoutOverpressure) {
    const model::PlantParams pp = model::perturbed(model::PlantParams{}, 2.0, 1.0);
    const Outcome o = step(pp, 1.0, 5.0, 8.0);
    EXPECT_FALSE(o.overpressure);
    EXPECT_LT(o.max_bar, 6.5);
    EXPECT_LT(o.settle_s, 4.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 1.0);
}

TEST(SpraydRegression, SmallerNozzlesStepUpWithoutOverpressure) {
    model::PlantParams pp;
    pp.nozzle.flow_lpm *= 0.5;
    const Outcome o = step(pp, 1.0, 5.0, 8.0);
    EXPECT_FALSE(o.overpressure);
    EXPECT_LT(o.max_bar, 6.5);
    EXPECT_LT(o.settle_s, 4.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 1.0);
}

// 4. A dead zone far from the design's: one speed scalar wandered to its clamp, moves
// overshot, and at the set-point the motor pulsed 1.7 times a second with a +2.9 % offset.
TEST(SpraydRegression, DeadZoneTwiceTheDesignIsQuietAtTheSetPoint) {
    const model::PlantParams pp = model::perturbed(model::PlantParams{}, 1.0, 2.0);
    for (auto [a, b] : {std::pair{2.0, 3.0}, std::pair{3.0, 2.0}, std::pair{1.0, 5.0}}) {
        const Outcome o = step(pp, a, b, 10.0);
        EXPECT_FALSE(o.overpressure) << a << " -> " << b;
        EXPECT_LT(o.settle_s, 4.0) << a << " -> " << b;
        EXPECT_NEAR(o.late_error_pct, 0.0, 1.0) << a << " -> " << b;
        EXPECT_EQ(o.pulses_late, 0) << a << " -> " << b;  // quiet over the last 3 s
    }
}

// Found on the population benchmark (seed 1), each stuck 10 s after the change before.

// The stall watch was switched off once the *predicted* boom passed under 0.3 bar, where the
// map (20) is flat. On 5 -> 1 bar with a breakaway 3x the design's (plant 24) the drive near
// the target stayed under it and the bias absorbed the predicted motion: 3.8 bar held against
// 1 bar. The watch now looks only at where the boom reads.
TEST(SpraydRegression, StallIsWatchedWhereTheBoomReads) {
    const auto pp = population_plant(0.86, 1.63, 1.86, 0.191, 0.247, 1.31, 614, 1.50, 2.78);
    const Outcome o = step(pp, 5.0, 1.0, 10.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 8.0);  // slow (a stall or two, a move from 0 bar), not stuck
}

// A valve twice the model's speed opens past the map's flat end on its first 5 -> 1 bar move
// (plant 74): the boom reads 0 bar wherever the ball is, and the moves out of there taught the
// least squares speed x0.34 and a 12 V stop voltage. A move that begins or ends there now
// teaches only the lower bound of its travel that the boom shows.
TEST(SpraydRegression, FastValveComesBackFromTheFlatMapNearZeroBar) {
    const auto pp = population_plant(1.99, 0.90, 1.25, 0.221, 0.109, 1.31, 696, 0.70, 3.79);
    const Outcome o = step(pp, 5.0, 1.0, 10.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 8.0);  // slow (a stall or two, a move from 0 bar), not stuck
}

// A slow ramp down on a valve whose breakaway is 3.2x the design's (plant 58): the ramp is
// many small drives near the breakaway, and taught to the least squares as one move it gave
// speed x0.58 on a x1.55 valve; every correction after the ramp then overshot 2.7x. Moves that
// follow a moving target now teach the stall watch, not the least squares.
TEST(SpraydRegression, SlowRampOnAHighBreakawayTeachesNoSpeed) {
    const auto pp = population_plant(1.88, 1.72, 1.88, 0.249, 0.219, 1.07, 541, 0.76, 1.55);
    const Outcome o = run(
        pp, 4.0, [](double t) { return std::max(1.5, 4.0 - 0.25 * t); }, 20.0, 1.5);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 14.0);
}

// Found on the population's field run (rate mode: the set-point follows the tractor's speed).

namespace {
// Mean |error| in % of the set-point over a ramp from `from_bar` at `rate_bar_s` for `ramp_s`,
// through the supervisor in pressure mode on `pp`, after 3 s at rest, with `sp` the controller;
// `warm`: after steps of 0.5 bar up and down first (2 s each), so that it knows both sides.
double ramp_error_pct(const model::PlantParams& pp, const control::SpraydParams& sp,
                      double from_bar, double rate_bar_s, double ramp_s, bool warm = false) {
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));
    control::SpraydController ctl{sp, kDt};
    control::Supervisor sup{control::SafetyParams{}, control::RegulationParams{},
                            rate::NozzleRating{}};
    sup.set_controller(&ctl);
    sup.set_sections(0x3F);
    sup.set_mode(control::Mode::pressure);
    double sum = 0.0;
    long n = 0;
    const double t0 = warm ? 4.0 : 0.0;
    for (long k = 0; k < static_cast<long>((t0 + 3.0 + ramp_s) / kDt); ++k) {
        const double t = static_cast<double>(k) * kDt - t0;
        double bar = from_bar + rate_bar_s * std::max(0.0, t - 3.0);
        if (t < -2.0)
            bar = from_bar + 0.5;
        else if (t < 0.0)
            bar = from_bar - 0.5;
        sup.set_pressure_setpoint(bar);
        control::SupervisorInput in;
        in.t_s = t + t0;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = plant.nozzles_total();
        in.nozzles_for_sections = plant.nozzles_open();
        plant.step(sup.step(in).voltage_v, kDt);
        if (t >= 3.5) {  // past the start of the ramp, where every controller lags
            sum += std::abs(plant.sensor_pressure_true_pa() * 1e-5 / bar - 1.0) * 100.0;
            ++n;
        }
    }
    return sum / static_cast<double>(n);
}
}  // namespace

// The boom shows the valve one mount delay and one hydraulic lag late: a target that moves was
// always that far behind (1 bar/s: 0.3 bar, 10 % at 3 bar). The target now leads a moving
// set-point by the delay of its direction plus the lag (feed-forward through the map (20)).
TEST(SpraydRegression, MovingSetpointIsLedByTheMountDelay) {
    const control::SpraydParams p;
    // Cold on the Table II plant; without the lead 13.2, 12.8, 10.3 and 5.3 %.
    const model::PlantParams table2;
    EXPECT_LT(ramp_error_pct(table2, p, 2.0, 1.0, 2.0), 5.0);
    EXPECT_LT(ramp_error_pct(table2, p, 4.0, -1.0, 2.0), 5.0);
    EXPECT_LT(ramp_error_pct(table2, p, 1.5, 0.5, 2.0), 5.0);
    EXPECT_LT(ramp_error_pct(table2, p, 4.0, -0.5, 2.0), 4.0);
    // Warm, on the valve of 1.5x the speed and friction (population seed 1, plant 19): 19.9 and
    // 21.5 % without the lead (12.0 and 16.0 % with it).
    const auto fast = population_plant(1.49, 1.51, 1.79, 0.167, 0.098, 0.86, 744, 0.74, 2.40);
    EXPECT_LT(ramp_error_pct(fast, p, 2.0, 1.0, 2.0, true), 14.0);
    EXPECT_LT(ramp_error_pct(fast, p, 4.0, -1.0, 2.0, true), 18.5);
}
