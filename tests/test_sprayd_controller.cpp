// sprayd's own controller on the evaluation model: the behaviour the daemon relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/paper_smc.hpp"
#include "control/sprayd_controller.hpp"
#include "controller_steps.hpp"
#include "model/evaluation_model.hpp"
#include "sim/closed_loop.hpp"
#include "sim/metrics.hpp"

using namespace sprayd;

namespace {
struct Result {
    double settle_s;     // after the step; infinity if never
    double error_pct;    // mean over the last second
    int reversals_late;  // motor reversals in the last 2 s
    double active_late;  // share of the last 2 s with the motor powered
};

Result step(control::Controller& c, double from_bar, double to_bar, int nozzles = 48,
            double duration = 5.0) {
    model::EvaluationModel plant{model::PlantParams{}};
    plant.set_nozzles_open(nozzles);
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));
    c.reset(plant.measured_pressure_pa());
    sim::Profile prof;
    prof.duration_s = duration;
    prof.setpoint_pa = [=](double t) { return (t < 1.0 ? from_bar : to_bar) * 1e5; };
    sim::Trace tr;
    int rev = 0, active = 0, n_late = 0;
    double last_u = 0;
    sim::run(plant, &c, prof, [&](const sim::Sample& s) {
        tr.t_s.push_back(s.t_s);
        tr.pressure_pa.push_back(s.pressure_pa);
        if (s.t_s >= duration - 2.0) {
            ++n_late;
            if (s.voltage_v != 0.0) ++active;
            if (s.voltage_v * last_u < 0.0) ++rev;
        }
        if (s.voltage_v != 0.0) last_u = s.voltage_v;
    });
    const auto ts = sim::settle_time(tr, 1.0, to_bar * 1e5);
    const double last = sim::mean_pressure(tr, duration - 1.0, duration);
    return {ts ? *ts - 1.0 : std::numeric_limits<double>::infinity(),
            100.0 * (last / (to_bar * 1e5) - 1.0), rev, static_cast<double>(active) / n_late};
}
}  // namespace

TEST(SpraydController, SettlesBothStepsFastWithoutSteadyStateError) {
    for (auto [a, b] : {std::pair{2.0, 3.0}, std::pair{3.0, 2.0}, std::pair{1.0, 5.0}}) {
        control::SpraydController c{control::SpraydParams{}};
        // A 1 -> 5 bar step is fast once the controller has met the valve and the boom at
        // 5 bar (a move up on an unknown valve, or past the highest pressure seen at rest, is
        // cautious: FirstMoveUpToNearTheLimitIsCautious).
        if (b == 5.0) {
            step(c, 2.0, 3.0);
            step(c, 1.0, 5.0);
        }
        const Result r = step(c, a, b);
        // The boom cannot answer before the mount's delay (0.15 / 0.23 s) plus the hydraulics.
        EXPECT_LT(r.settle_s, 0.8) << a << " -> " << b;
        EXPECT_NEAR(r.error_pct, 0.0, 0.6) << a << " -> " << b;
        EXPECT_EQ(r.reversals_late, 0) << a << " -> " << b;  // quiet at the set-point
        EXPECT_LT(r.active_late, 0.01) << a << " -> " << b;
    }
}

TEST(SpraydController, FirstMoveUpToNearTheLimitIsCautious) {
    // 1 -> 5 bar on a valve it has not met: a valve three times faster than the model would pass
    // the overpressure limit on a blind move, so the first move goes part of the way and
    // measures the valve; the next one, past any pressure seen yet, is aimed as if the valve
    // were 1.2x faster than learnt, which on this valve still lands (with 1.5x it took a third
    // move). Learnt, and 5 bar seen, the same step is then as fast as any.
    control::SpraydController c{control::SpraydParams{}};
    const Result first = step(c, 1.0, 5.0);
    EXPECT_GT(first.settle_s, 0.8);
    EXPECT_LT(first.settle_s, 2.5);
    EXPECT_NEAR(first.error_pct, 0.0, 0.6);
    EXPECT_EQ(c.side(0).moves, 2);
    const Result again = step(c, 1.0, 5.0);
    EXPECT_LT(again.settle_s, 0.8);
    EXPECT_NEAR(again.error_pct, 0.0, 0.6);
}

TEST(SpraydController, LearnsTheDeadZonePerDirectionApartFromTheSpeed) {
    // A valve with K_m 30 % low and its dead zone 30 % wide, after a few steps each way: the
    // learnt speed and stop voltage of each direction are near the plant's, each within its
    // bounds.
    control::SpraydController c{control::SpraydParams{}};
    const model::PlantParams pp = model::perturbed(model::PlantParams{}, 0.7, 1.3);
    test::run_steps(c, pp, {{2.0, 3.0}, {3.0, 2.0}, {2.0, 2.1}, {2.1, 2.0}}, 3);
    for (int i : {0, 1}) {
        EXPECT_NEAR(c.side(i).speed_scale, 0.7, 0.12) << i;
        EXPECT_NEAR(c.side(i).stop_v, 1.3 * 2.72, 0.6) << i;
        EXPECT_GE(c.side(i).start_v, c.side(i).stop_v) << i;
        EXPECT_GE(c.side(i).moves, 3) << i;
    }
}

TEST(SpraydController, UsesTheMapOfTheOpenNozzles) {
    for (int n : {40, 24, 8}) {
        control::SpraydController c{control::SpraydParams{}};
        const Result r = step(c, 2.0, 3.0, n);
        EXPECT_LT(r.settle_s, 0.8) << n << " nozzles";
        EXPECT_NEAR(r.error_pct, 0.0, 0.6) << n << " nozzles";
    }
}

TEST(SpraydController, RecoversFromASectionSwitch) {
    // Half the boom switches off at t = 1 s with the set-point unchanged: the controller is told
    // in the same period and moves the valve before the pressure has risen.
    model::EvaluationModel plant{model::PlantParams{}};
    plant.reset_steady(plant.steady_angle_deg(3e5));
    control::SpraydController c{control::SpraydParams{}};
    c.reset(plant.measured_pressure_pa());
    sim::Trace tr;
    for (int k = 0; k < 4000; ++k) {
        if (k == 1000) plant.set_nozzles_open(24);
        control::ControlInput in;
        in.pressure_pa = plant.measured_pressure_pa();
        in.setpoint_pa = 3e5;
        in.nozzles_open = plant.nozzles_open();
        in.nozzles_total = plant.nozzles_total();
        tr.t_s.push_back(k * 0.001);
        tr.pressure_pa.push_back(in.pressure_pa);
        plant.step(c.update(in), 0.001);
    }
    const auto ts = sim::settle_time(tr, 1.0, 3e5);
    ASSERT_TRUE(ts.has_value());
    EXPECT_LT(*ts - 1.0, 0.8);
    EXPECT_NEAR(sim::mean_pressure(tr, 3.0, 4.0) / 3e5, 1.0, 0.006);
}

TEST(SpraydController, FasterThanThePaperOnTheStep) {
    control::SpraydController mine{control::SpraydParams{}};
    control::PaperSmc paper{control::PaperSmcParams{}};
    const Result a = step(mine, 2.0, 3.0, 48, 8.0);
    const Result b = step(paper, 2.0, 3.0, 48, 8.0);
    EXPECT_LT(a.settle_s, b.settle_s);
    EXPECT_LT(std::abs(a.error_pct), std::abs(b.error_pct));
}

TEST(SpraydController, StartsCalmlyWhileThePressureIsStillMoving) {
    // The daemon's start: the boom was closed (the pump pushing everything through the return,
    // about 3.9 bar), then every section opens in the period that regulation starts. The
    // reading is a transient, not the valve's steady state: the controller must not chase it.
    model::EvaluationModel plant{model::PlantParams{}};
    const double deg = plant.steady_angle_deg(2e5);
    plant.set_nozzles_open(0);
    plant.reset_steady(deg);
    for (int k = 0; k < 500; ++k)
        plant.step(0.0, 0.001);
    ASSERT_GT(plant.measured_pressure_pa(), 3.5e5);
    plant.set_nozzles_open(48);
    control::SpraydController c{control::SpraydParams{}};
    c.reset(plant.measured_pressure_pa());
    sim::Trace tr;
    double max_dev = 0.0;
    for (int k = 0; k < 3000; ++k) {
        control::ControlInput in;
        in.pressure_pa = plant.measured_pressure_pa();
        in.setpoint_pa = 2e5;
        in.nozzles_open = 48;
        in.nozzles_total = 48;
        tr.t_s.push_back(k * 0.001);
        tr.pressure_pa.push_back(in.pressure_pa);
        plant.step(c.update(in), 0.001);
        max_dev = std::max(max_dev, std::abs(plant.valve_deg() - deg));
    }
    EXPECT_LT(max_dev, 0.1);  // the valve was already right
    EXPECT_NEAR(sim::mean_pressure(tr, 2.0, 3.0) / 2e5, 1.0, 0.006);
}

TEST(SpraydController, StartsCalmlyOnATransientWhileTheSetPointRamps) {
    // As in rate mode when the tractor pulls away: the boom opens as regulation starts and the
    // set-point climbs with the speed. The valve must not be sent chasing the transient.
    model::EvaluationModel plant{model::PlantParams{}};
    const double deg = plant.steady_angle_deg(2e5);
    plant.set_nozzles_open(0);
    plant.reset_steady(deg);
    for (int k = 0; k < 500; ++k)
        plant.step(0.0, 0.001);
    plant.set_nozzles_open(48);
    control::SpraydController c{control::SpraydParams{}};
    c.reset(plant.measured_pressure_pa());
    sim::Trace tr;
    double lowest_after = 1e9;
    for (int k = 0; k < 4000; ++k) {
        const double t = k * 0.001;
        control::ControlInput in;
        in.pressure_pa = plant.measured_pressure_pa();
        in.setpoint_pa = (1.4 + 0.6 * std::min(1.0, t)) * 1e5;
        in.nozzles_open = 48;
        in.nozzles_total = 48;
        tr.t_s.push_back(t);
        tr.pressure_pa.push_back(in.pressure_pa);
        plant.step(c.update(in), 0.001);
        if (t > 0.5) lowest_after = std::min(lowest_after, plant.sensor_pressure_true_pa());
    }
    EXPECT_GT(lowest_after, 1.2e5);
    EXPECT_NEAR(sim::mean_pressure(tr, 3.0, 4.0) / 2e5, 1.0, 0.006);
}
