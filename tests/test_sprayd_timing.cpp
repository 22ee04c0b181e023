// sprayd's controller learns when the boom shows a move: the mount's delay of each direction
// and the hydraulic lag, from the moves it makes (docs/CONTROL.md, 14.).
#include <gtest/gtest.h>

#include <utility>

#include "control/sprayd_controller.hpp"
#include "controller_steps.hpp"
#include "model/evaluation_model.hpp"
#include "sim/closed_loop.hpp"

using namespace sprayd;

namespace {
// Steps up and down on `pp` (each run from rest, 3 s), `rounds` times over: the controller keeps
// what it learnt across its resets, as in the daemon.
void work(control::SpraydController& c, const model::PlantParams& pp, int rounds) {
    test::run_steps(c, pp, {{2.0, 3.0}, {3.0, 2.0}, {2.5, 3.5}, {3.5, 2.5}}, rounds);
}
}  // namespace

TEST(SpraydTiming, LearnsEachDirectionsMountDelay) {
    // Two mounts far from the design's 0.23 s closing and 0.15 s opening, each way round. What
    // is learnt is when the boom shows a fifth of a move: the mount's delay plus the first
    // part of the duct's and the accumulator's answer, so a little more than the mount's delay;
    // the difference between the two mounts is the difference of their delays.
    model::PlantParams a, b;
    a.valve.delay_closing_s = b.valve.delay_opening_s = 0.09;
    a.valve.delay_opening_s = b.valve.delay_closing_s = 0.30;
    control::SpraydController ca{control::SpraydParams{}}, cb{control::SpraydParams{}};
    work(ca, a, 3);
    work(cb, b, 3);
    EXPECT_NEAR(cb.delay_s(0) - ca.delay_s(0), 0.21, 0.05);
    EXPECT_NEAR(ca.delay_s(1) - cb.delay_s(1), 0.21, 0.05);
    for (const auto* c : {&ca, &cb})
        for (int i : {0, 1}) {
            const model::PlantParams& pp = c == &ca ? a : b;
            const double truth = i == 0 ? pp.valve.delay_closing_s : pp.valve.delay_opening_s;
            EXPECT_GE(c->delay_s(i), truth - 0.01) << i;
            EXPECT_LE(c->delay_s(i), truth + 0.08) << i;
        }
}

TEST(SpraydTiming, DesignDelaysWithTheLearningOff) {
    model::PlantParams pp;
    pp.valve.delay_closing_s = 0.09;
    control::SpraydParams sp;
    sp.delay_learning = 0.0;
    control::SpraydController c{sp};
    work(c, pp, 1);
    EXPECT_DOUBLE_EQ(c.delay_s(0), 0.23);
    EXPECT_DOUBLE_EQ(c.delay_s(1), 0.15);
}

TEST(SpraydTiming, LearnsTheLagOfALargeAccumulatorAndNotOfASmallOne) {
    model::PlantParams large;
    large.accumulator.gas_volume_l = 2.0;
    control::SpraydController c_large{control::SpraydParams{}};
    work(c_large, large, 2);
    model::PlantParams small;
    small.accumulator.gas_volume_l = 0.2;
    control::SpraydController c_small{control::SpraydParams{}};
    work(c_small, small, 2);
    EXPECT_GT(c_large.lag_s(), 0.15);
    EXPECT_LT(c_small.lag_s(), 0.12);
    EXPECT_GT(c_large.lag_s(), c_small.lag_s() + 0.05);
}

TEST(SpraydTiming, ALearntTimingLandsTheNextMoveOnASlowAccumulator) {
    // The slow accumulator's boom creeps long after the valve stopped: taken for finished too
    // early, the move taught the least squares a short travel and the next one overshot.
    // Learnt, the step 2 -> 3 bar after the work above settles without a correction.
    model::PlantParams pp;
    pp.accumulator.gas_volume_l = 2.0;
    pp.valve.delay_closing_s = 0.12;
    control::SpraydController c{control::SpraydParams{}};
    work(c, pp, 2);
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(2.0e5));
    c.reset(plant.measured_pressure_pa());
    sim::Profile prof;
    prof.duration_s = 4.0;
    prof.setpoint_pa = [](double t) { return (t < 0.5 ? 2.0 : 3.0) * 1e5; };
    int moves = 0;
    double last_u = 0.0, peak_pa = 0.0;
    sim::run(plant, &c, prof, [&](const sim::Sample& s) {
        if (s.voltage_v != 0.0 && last_u == 0.0 && s.t_s > 0.5) ++moves;
        last_u = s.voltage_v;
        if (s.t_s > 0.5) peak_pa = std::max(peak_pa, s.pressure_pa);
    });
    EXPECT_EQ(moves, 1);
    EXPECT_LT(peak_pa, 3.06e5);  // no overshoot past the +-2 % band
}
