// Sections closing at a high pressure, through the supervisor as the daemon runs it, on plants
// of the population's ranges: the closure waits while the valve opens, and the boom stays under
// the overpressure limit (docs/CONTROL.md: switching the boom).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <vector>

#include "control/boom_switch.hpp"
#include "control/sprayd_controller.hpp"
#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "population_factors.hpp"
#include "sim/control_benchmark.hpp"

using namespace sprayd;

namespace {
constexpr double kDt = 0.001;
constexpr int kSections = 6;

int nozzles_for(std::uint32_t mask, int total) {
    return static_cast<int>(std::lround(std::popcount(mask & 0x3Fu) * total / double(kSections)));
}

rate::NozzleRating rating_of(const model::PlantParams& p) {
    rate::NozzleRating r;
    r.flow_lpm = p.nozzle.flow_lpm;
    r.pressure_bar = p.nozzle.pressure_bar;
    return r;
}

struct SwitchRun {
    double peak_bar = 0.0;    // the true boom pressure, from the first switch on
    bool overpressure = false;
    double longest_wait_s = 0.0;  // from a closure asked for to the section valves closing
    double undershoot_bar = 1e9;  // the lowest true pressure while the boom is open after it
};

// Pressure mode at `bar` with every section open; at 5 s the outer sections close (two of six
// stay), at 9 s all open again, at 13 s one stays, at 17 s the mode goes to off; ends at 20 s.
SwitchRun run(const model::PlantParams& pp, double bar, const control::SafetyParams& safety) {
    model::EvaluationModel plant(pp);
    const int total = pp.nozzle.count;
    plant.set_nozzles_open(total);
    plant.reset_steady(plant.steady_angle_deg(bar * 1e5));
    control::SpraydController ctl{control::SpraydParams{}, kDt};
    control::Supervisor sup(safety, control::RegulationParams{}, rating_of(pp));
    sup.set_controller(&ctl);
    sup.set_sections(0x3F);
    sup.set_pressure_setpoint(bar);
    sup.set_mode(control::Mode::pressure);
    SwitchRun r;
    double asked_s = -1.0;
    std::uint32_t last_applied = 0x3F;
    for (long k = 0; k < 20000; ++k) {
        const double t = static_cast<double>(k) * kDt;
        std::uint32_t want = sup.sections();
        if (k == 5000) want = 0b001100;
        if (k == 9000) want = 0x3F;
        if (k == 13000) want = 0b000100;
        if (want != sup.sections()) {
            if (std::popcount(want) < std::popcount(sup.sections())) asked_s = t;
            sup.set_sections(want);
        }
        if (k == 17000) {
            sup.set_mode(control::Mode::off);
            asked_s = t;
        }
        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = total;
        in.nozzles_for_sections =
            sup.mode() == control::Mode::off ? 0 : nozzles_for(sup.sections(), total);
        const control::SupervisorOutput out = sup.step(in);
        plant.set_nozzles_open(nozzles_for(out.sections, total));
        if (out.sections != last_applied && asked_s >= 0.0 &&
            std::popcount(out.sections) < std::popcount(last_applied)) {
            r.longest_wait_s = std::max(r.longest_wait_s, t - asked_s);
            asked_s = -1.0;
        }
        last_applied = out.sections;
        if (k >= 5000) {
            const double p = plant.sensor_pressure_true_pa() * 1e-5;
            r.peak_bar = std::max(r.peak_bar, p);
            if (out.sections != 0) r.undershoot_bar = std::min(r.undershoot_bar, p);
            r.overpressure = r.overpressure || sup.alarm(control::Alarm::overpressure);
        }
        plant.step(out.voltage_v, kDt);
    }
    return r;
}

struct Case {
    const char* name;
    sim::PopulationPlant plant;
};

std::vector<Case> cases() {
    auto plant = [](double km, double coulomb, double stiction, double closing_s, double opening_s,
                    double gas_l, double flow) {
        return test::population_factors(km, coulomb, stiction, closing_s, opening_s, gas_l,
                                        sim::PopulationPlant{}.pump_rpm, flow);
    };
    return {
        {"fast valve, short mount, small accumulator, large nozzles",
         plant(2.0, 0.5, 1.0, 0.08, 0.08, 0.2, 1.5)},
        {"slow valve, long mount, small accumulator, large nozzles",
         plant(0.5, 2.0, 2.0, 0.32, 0.32, 0.2, 1.5)},
        {"slow valve, long opening delay, small accumulator", plant(0.5, 1.0, 1.5, 0.1, 0.32, 0.25, 1.0)},
        {"design valve, the design's nozzles, small accumulator",
         plant(1.0, 1.0, 1.0, 0.23, 0.15, 0.2, 1.0)},
    };
}
}  // namespace

TEST(BoomSwitch, ThePredictedClosedBoomIsTheModelsSteadyState) {
    // At one valve angle, the steady pressure with fewer nozzles is what the pump's flow
    // through the return gives: the supervisor's prediction against the evaluation model.
    const model::PlantParams pp;
    model::EvaluationModel plant(pp);
    const rate::NozzleRating rating = rating_of(pp);
    for (const double bar : {2.0, 3.0, 4.5}) {
        plant.set_nozzles_open(48);
        const double deg = plant.steady_angle_deg(bar * 1e5);
        for (const int open : {40, 16, 8, 0}) {
            plant.set_nozzles_open(open);
            const double model_bar = plant.steady_pressure_pa(deg) * 1e-5;
            if (model_bar >= pp.check_valve.crack_bar) continue;  // the relief valve takes it
            const double predicted = control::pressure_after_closing_bar(
                bar, 48 - open, pp.pump.mean_flow_lpm, rating);
            EXPECT_NEAR(predicted, model_bar, 0.01 * model_bar) << bar << " bar, " << open;
            const double gate = control::closing_gate_bar(model_bar, 48 - open,
                                                          pp.pump.mean_flow_lpm, rating);
            EXPECT_NEAR(gate, bar, 1e-6 * bar);
        }
    }
}

TEST(BoomSwitch, ClosingAtAHighPressureStaysUnderTheLimitOnPlantsOfThePopulation) {
    const control::SafetyParams safety;
    for (const auto& c : cases()) {
        const model::PlantParams pp = sim::population_params(c.plant, model::PlantParams{});
        const SwitchRun r = run(pp, 4.5, safety);
        std::printf("%s: peak %.2f bar, longest wait %.3f s (%.2f m at 10 km/h), lowest %.2f bar\n",
                    c.name, r.peak_bar, r.longest_wait_s, r.longest_wait_s * 10.0 / 3.6,
                    r.undershoot_bar);
        EXPECT_FALSE(r.overpressure) << c.name;
        EXPECT_LT(r.peak_bar, safety.overpressure_bar) << c.name;
        EXPECT_LE(r.longest_wait_s, safety.switch_max_wait_s + 2 * kDt) << c.name;
    }
}

TEST(BoomSwitch, WithTheSectionsSwitchingAtOnceTheSamePlantsPassTheLimit) {
    // The physics the test above stands on: switched at once, each of these closures passes
    // the limit whoever regulates.
    control::SafetyParams safety;
    safety.switch_limit_bar = 0.0;
    for (const auto& c : cases()) {
        const model::PlantParams pp = sim::population_params(c.plant, model::PlantParams{});
        const SwitchRun r = run(pp, 4.5, safety);
        std::printf("%s, at once: peak %.2f bar\n", c.name, r.peak_bar);
        EXPECT_TRUE(r.overpressure) << c.name;
        EXPECT_GT(r.peak_bar, safety.overpressure_bar) << c.name;
    }
}

TEST(BoomSwitch, AClosureWaitsWithTheValveDrivenOpenAnOpeningSwitchesAtOnce) {
    // The supervisor alone, the reading given: at 4.5 bar, six sections to two waits; the old
    // boom stays open and the valve is driven open until the boom reads under the gate.
    const rate::NozzleRating rating;
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, rating);
    control::SpraydController ctl{control::SpraydParams{}, kDt};
    sup.set_controller(&ctl);
    sup.set_sections(0x3F);
    sup.set_pressure_setpoint(4.5);
    sup.set_mode(control::Mode::pressure);
    double t = 0.0;
    auto step = [&](double bar) {
        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = bar * 1e5;
        in.nozzles_total = 48;
        in.nozzles_for_sections = nozzles_for(sup.sections(), 48);
        t += kDt;
        return sup.step(in);
    };
    for (int k = 0; k < 200; ++k)
        step(4.5);
    sup.set_sections(0b001100);
    const double gate = control::closing_gate_bar(6.0, 32, 220.0, rating);
    EXPECT_NEAR(gate, 3.42, 0.01);
    control::SupervisorOutput out = step(4.5);
    EXPECT_EQ(out.sections, 0x3Fu);
    EXPECT_TRUE(out.switch_waiting);
    EXPECT_EQ(out.voltage_v, -12.0);
    EXPECT_FALSE(out.regulating);
    EXPECT_GT(sup.switch_gate_bar(), 0.0);
    // A reading under the gate for less than the 80 ms peak window: still waiting.
    for (int k = 0; k < 50; ++k)
        out = step(gate - 0.2);
    EXPECT_EQ(out.sections, 0x3Fu);
    for (int k = 0; k < 40; ++k)
        out = step(gate - 0.2);
    EXPECT_EQ(out.sections, 0b001100u);
    EXPECT_FALSE(out.switch_waiting);
    EXPECT_TRUE(out.regulating);
    // Opening switches at once.
    sup.set_sections(0x3F);
    out = step(gate - 0.2);
    EXPECT_EQ(out.sections, 0x3Fu);
    // A closure whose prediction stays under the limit switches at once: 3 bar, six to four.
    for (int k = 0; k < 200; ++k)
        step(3.0);
    sup.set_sections(0b011110);
    out = step(3.0);
    EXPECT_EQ(out.sections, 0b011110u);
    EXPECT_FALSE(out.switch_waiting);
}

TEST(BoomSwitch, TheOpeningSpeedStartsFromTheDesignInUse) {
    // Table II on its 48 nozzles: what the supervisor starts from without a design.
    const rate::NozzleRating rating;
    model::ReducedParams table2;
    const double v2 = control::design_open_speed(12.0, table2, 48, rating);
    EXPECT_DOUBLE_EQ(v2, control::design_open_speed(12.0));
    EXPECT_GT(v2, 0.0);
    // K_m (16) and the drive beyond c0 (17) scale it; a boom of twice the nozzles halves R_n.
    model::ReducedParams cal = table2;
    cal.km_deg_per_vs = 2.0 * table2.km_deg_per_vs;
    cal.c0_v = 12.0 - 0.5 * (12.0 - table2.c0_v);
    EXPECT_NEAR(control::design_open_speed(12.0, cal, 48, rating), v2, 1e-12 * v2);
    cal.c0_v = table2.c0_v;
    EXPECT_NEAR(control::design_open_speed(12.0, cal, 48, rating), 2.0 * v2, 1e-12 * v2);
    EXPECT_NEAR(control::design_open_speed(12.0, table2, 96, rating), 0.5 * v2, 1e-12 * v2);

    // The supervisor takes the design it is told (a calibration), not Table II's.
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, rating);
    EXPECT_DOUBLE_EQ(sup.switch_open_speed(), v2);
    sup.set_design(cal, 48);
    EXPECT_NEAR(sup.switch_open_speed(), 2.0 * v2, 1e-12 * v2);
    EXPECT_FALSE(sup.switch_speed_learnt());
}

TEST(BoomSwitch, WhatAClosureShowedOfTheValveOutlivesANewDesign) {
    // A closure on the simulated design valve: the boom shows its speed, which is kept when a
    // design is applied afterwards (the valve is the same valve).
    const model::PlantParams pp;
    model::EvaluationModel plant(pp);
    plant.set_nozzles_open(48);
    plant.reset_steady(plant.steady_angle_deg(4.5e5));
    const rate::NozzleRating rating = rating_of(pp);
    control::SpraydController ctl{control::SpraydParams{}, kDt};
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, rating);
    sup.set_controller(&ctl);
    sup.set_sections(0x3F);
    sup.set_pressure_setpoint(4.5);
    sup.set_mode(control::Mode::pressure);
    for (long k = 0; k < 6000; ++k) {
        if (k == 3000) sup.set_sections(0b001100);
        control::SupervisorInput in;
        in.t_s = static_cast<double>(k) * kDt;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = 48;
        in.nozzles_for_sections = nozzles_for(sup.sections(), 48);
        const control::SupervisorOutput out = sup.step(in);
        plant.set_nozzles_open(nozzles_for(out.sections, 48));
        plant.step(out.voltage_v, kDt);
    }
    ASSERT_TRUE(sup.switch_speed_learnt());
    const double shown = sup.switch_open_speed();
    model::ReducedParams cal;
    cal.km_deg_per_vs *= 3.0;
    sup.set_design(cal, 48);
    EXPECT_DOUBLE_EQ(sup.switch_open_speed(), shown);
}
