// The control benchmark's controllers on the evaluation model: each one's honest figure on the
// step, sprayd ahead of the paper, and a bumpless switch between them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "config/settings.hpp"
#include "control/registry.hpp"
#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "sim/control_benchmark.hpp"

using namespace sprayd;

namespace {
double settle_or_inf(const std::optional<double>& v) {
    return v ? *v : std::numeric_limits<double>::infinity();
}
sim::BenchmarkResult run(std::string_view scenario, std::string_view controller,
                         bool quick = false) {
    sim::BenchmarkOptions o;
    o.quick = quick;
    return sim::run_control_scenario(scenario, controller, o);
}
}  // namespace

TEST(ControlBenchmark, EachControllerOnTheStepWithinItsOwnBound) {
    // 2 -> 3 -> 2 bar, 5 s holds. The bounds are what each design can honestly do here, with a
    // margin for the noise seed; docs/BENCHMARKS.md has the measured figures.
    const auto oracle = run("step", "oracle");
    ASSERT_TRUE(oracle.settle_s);
    EXPECT_LT(*oracle.settle_s, 0.6);  // the 0.23 s delay and the hydraulics: the limit

    const auto sprayd = run("step", "sprayd");
    ASSERT_TRUE(sprayd.settle_s);
    EXPECT_LE(*sprayd.settle_s, 1.5 * *oracle.settle_s);  // the target in docs/CONTROL.md
    EXPECT_LT(std::abs(sprayd.steady_state_error_pct), 0.5);
    EXPECT_EQ(sprayd.reversals_per_s, 0.0);

    // The paper's gains are beyond Theorem 2's bound for the 0.23 s delay: it oscillates.
    const auto paper = run("step", "paper-smc");
    EXPECT_FALSE(paper.settle_s);
    EXPECT_GT(paper.overshoot_pct, 100.0);

    const auto tuned = run("step", "paper-smc-tuned");
    EXPECT_LT(settle_or_inf(tuned.settle_s), 0.8);
    EXPECT_GT(tuned.reversals_per_s, 100.0);  // its sign term switches every period

    // The PID hunts in the dead zone before it gets there; the console's pulses are slow.
    EXPECT_LT(settle_or_inf(run("step", "pid").settle_s), 4.0);
    EXPECT_LT(settle_or_inf(run("step", "valvecal").settle_s), 2.5);
}

TEST(ControlBenchmark, SpraydAheadOfThePaperOnStepAndSections) {
    for (auto scenario : {"step", "sections"}) {
        const auto mine = run(scenario, "sprayd", true);
        ASSERT_TRUE(mine.settle_s) << scenario;
        for (auto other : {"paper-smc", "paper-smc-tuned"}) {
            const auto theirs = run(scenario, other, true);
            EXPECT_LT(*mine.settle_s, settle_or_inf(theirs.settle_s)) << scenario << " " << other;
            EXPECT_LT(mine.iae_bar_s, theirs.iae_bar_s) << scenario << " " << other;
        }
    }
}

TEST(ControlBenchmark, SpraydKeepsSettlingOnTheGridCorners) {
    const auto r = run("robust", "sprayd", true);
    ASSERT_EQ(r.extra[0].name, "settled_points");
    EXPECT_EQ(r.extra[0].value, r.extra[1].value);  // every corner settles
    ASSERT_TRUE(r.settle_s);
    EXPECT_LT(*r.settle_s, 2.0);
}

TEST(ControlBenchmark, FieldRunReportsTheSprayedArea) {
    const auto r = run("field", "sprayd", true);
    double within5 = -1, within10 = -1;
    for (const auto& m : r.extra) {
        if (m.name == "area_within_5_pct") within5 = *m.value;
        if (m.name == "area_within_10_pct") within10 = *m.value;
    }
    EXPECT_GT(within5, 50.0);
    EXPECT_GE(within10, within5);
    EXPECT_LE(within10, 100.0);
}

TEST(ControlBenchmark, TheTruePlantComesFromTheFile) {
    // A sprayd.toml with a slower mount (0.32 s both ways) and a valve at half the speed: every
    // controller runs on that plant, still designed on Table II.
    const auto dir = std::filesystem::temp_directory_path() /
                     ("sprayd_bench_plant_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto file = dir / "sprayd.toml";
    std::ofstream(file) << "[plant.valve]\ndelay_closing_s = 0.32\ndelay_opening_s = 0.32\n"
                           "[plant.motor]\nviscous_nm_s_per_rad = 6.6\n";
    const config::ModelSettings ms = config::load_model_settings(file.string());
    std::filesystem::remove_all(dir);
    sim::BenchmarkOptions o;
    o.quick = true;
    o.plant = ms.plant;
    o.controllers = ms.controllers;
    EXPECT_EQ(o.controllers.sprayd.design.delay_closing_s, 0.23);  // the design is Table II's

    const auto nominal = run("step", "oracle", true);
    const auto slow = sim::run_control_scenario("step", "oracle", o);
    ASSERT_TRUE(nominal.settle_s);
    ASSERT_TRUE(slow.settle_s);
    // 0.09 s more delay up, 0.17 s down, and half the valve speed: later, both ways.
    EXPECT_GT(*slow.extra[0].value, *nominal.extra[0].value + 0.08);
    EXPECT_GT(*slow.extra[1].value, *nominal.extra[1].value + 0.15);
}

TEST(ControlBenchmark, UnknownScenarioIsNamed) {
    sim::BenchmarkOptions o;
    try {
        sim::run_control_scenario("hills", "sprayd", o);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("step, sections, field, robust"), std::string::npos);
    }
}

TEST(ControllerRegistry, SelectableControllersAndTheBenchmarkOnlyOracle) {
    control::ControllerSettings s;
    for (auto n : control::controller_names()) {
        auto c = control::make_controller(n, s, 0.001);
        EXPECT_EQ(c->name(), n);
    }
    EXPECT_EQ(control::controller_names().front(), "sprayd");  // the daemon's default
    // The oracle reads the plant itself: not without one.
    EXPECT_THROW(control::make_controller("oracle", s, 0.001), std::invalid_argument);
    model::EvaluationModel plant{model::PlantParams{}};
    s.oracle_plant = &plant;
    EXPECT_EQ(control::make_controller("oracle", s, 0.001)->name(), "oracle");
}

TEST(ControllerRegistry, SwitchingIsBumpless) {
    // Regulating 3 bar with sprayd, the operator switches to each other controller (as the
    // socket's set_controller does through the supervisor): the valve must not jump and the
    // pressure stays at the set-point while the new controller takes over.
    for (auto name : control::controller_names()) {
        if (name == "sprayd" || name == "paper-smc") continue;  // paper-smc: E = 7 is unstable
        model::EvaluationModel plant{model::PlantParams{}};
        plant.reset_steady(plant.steady_angle_deg(3e5));
        control::ControllerSettings s;
        auto first = control::make_controller("sprayd", s, 0.001);
        auto second = control::make_controller(name, s, 0.001);
        control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{},
                                rate::NozzleRating{});
        sup.set_controller(first.get());
        sup.set_pressure_setpoint(3.0);
        sup.set_sections(0b111111);
        sup.set_mode(control::Mode::pressure);
        double before = 0.0, worst_jump = 0.0, mean_after = 0.0;
        int n_after = 0;
        for (int k = 0; k < 4000; ++k) {
            if (k == 2000) {
                before = plant.valve_deg();
                sup.set_controller(second.get());
            }
            control::SupervisorInput in;
            in.t_s = k * 0.001;
            in.pressure_pa = plant.measured_pressure_pa();
            in.nozzles_total = 48;
            in.nozzles_for_sections = 48;
            const auto out = sup.step(in);
            plant.step(out.voltage_v, 0.001);
            if (k >= 2000) {
                worst_jump = std::max(worst_jump, std::abs(plant.valve_deg() - before));
                mean_after += plant.measured_pressure_pa();
                ++n_after;
            }
        }
        EXPECT_LT(worst_jump, 0.1) << name;  // 0.1 deg: 2 % of 3 bar
        EXPECT_NEAR(mean_after / n_after / 3e5, 1.0, 0.02) << name;
    }
}

namespace {
std::optional<double> figure(const sim::BenchmarkResult& r, std::string_view name) {
    for (const auto& m : r.extra)
        if (m.name == name) return m.value;
    ADD_FAILURE() << "no figure " << name;
    return std::nullopt;
}
}  // namespace

TEST(PopulationBenchmark, PlantsStayInTheirRangesAndDependOnlyOnSeedAndIndex) {
    const auto plants = sim::population_plants(400, 7);
    auto check = [&](auto get, double lo, double hi, const char* what) {
        double mn = 1e9, mx = -1e9;
        for (const auto& p : plants) {
            mn = std::min(mn, static_cast<double>(get(p)));
            mx = std::max(mx, static_cast<double>(get(p)));
        }
        EXPECT_GE(mn, lo) << what;
        EXPECT_LE(mx, hi) << what;
        // 400 uniform draws reach within 3 % of both ends of the range.
        EXPECT_LT(mn, lo + 0.03 * (hi - lo)) << what;
        EXPECT_GT(mx, hi - 0.03 * (hi - lo)) << what;
    };
    check([](const auto& p) { return p.km_scale; }, 0.5, 2.0, "K_m");
    check([](const auto& p) { return p.coulomb_scale; }, 0.5, 2.0, "F_c");
    check([](const auto& p) { return p.stiction_ratio; }, 1.0, 2.0, "F_s / F_c");
    check([](const auto& p) { return p.delay_closing_s; }, 0.08, 0.32, "closing delay");
    check([](const auto& p) { return p.delay_opening_s; }, 0.08, 0.32, "opening delay");
    check([](const auto& p) { return p.gas_volume_l; }, 0.2, 2.0, "accumulator");
    check([](const auto& p) { return p.pump_rpm; }, 450.0, 1000.0, "pump");
    check([](const auto& p) { return p.nozzle_flow_scale; }, 0.5, 1.5, "nozzle flow");
    check([](const auto& p) { return p.sections_open; }, 1, 6, "sections");
    check([](const auto& p) { return p.noise_scale; }, 1.0, 5.0, "noise");

    // Plant 3 is the same plant however many are drawn; another seed draws another one.
    const auto few = sim::population_plants(4, 7);
    EXPECT_EQ(few[3].km_scale, plants[3].km_scale);
    EXPECT_EQ(few[3].noise_seed, plants[3].noise_seed);
    EXPECT_NE(sim::population_plants(4, 8)[3].km_scale, plants[3].km_scale);
}

TEST(PopulationBenchmark, EachFactorScalesItsOwnPlantParameter) {
    sim::PopulationPlant pp;
    pp.km_scale = 1.7;
    pp.coulomb_scale = 0.6;
    pp.stiction_ratio = 1.5;
    pp.delay_closing_s = 0.31;
    pp.delay_opening_s = 0.09;
    pp.gas_volume_l = 1.9;
    pp.pump_rpm = 540.0;
    pp.nozzle_flow_scale = 0.7;
    pp.noise_scale = 4.0;
    const model::PlantParams nominal;
    const model::PlantParams p = sim::population_params(pp, nominal);
    const auto r0 = model::reduce(nominal, 48), r = model::reduce(p, 48);
    EXPECT_NEAR(r.km_deg_per_vs, 1.7 * r0.km_deg_per_vs, 1e-9);  // (16)
    EXPECT_NEAR(r.c0_v, 0.6 * 2.72, 1e-9);                       // (17)
    EXPECT_NEAR(r.c1_v, 1.5 * 0.6 * 2.72, 1e-9);
    EXPECT_EQ(p.valve.delay_closing_s, 0.31);
    EXPECT_EQ(p.valve.delay_opening_s, 0.09);
    EXPECT_EQ(p.accumulator.gas_volume_l, 1.9);
    EXPECT_EQ(p.pump.speed_rpm, 540.0);
    EXPECT_EQ(p.pump.mean_flow_lpm, nominal.pump.mean_flow_lpm);
    EXPECT_NEAR(p.nozzle.flow_lpm, 0.7 * 1.58, 1e-12);
    EXPECT_NEAR(p.sensor.noise_bar, 4.0 * 0.002, 1e-12);
}

TEST(PopulationBenchmark, TheOracleIsItsOwnYardstickWhateverTheThreads) {
    // Two plants, short field: every figure is there, the oracle's ratio to itself is 1 on every
    // cell, and the threads change nothing.
    sim::BenchmarkOptions o;
    o.quick = true;
    o.plants = 2;
    o.jobs = 2;
    sim::PopulationDetail detail;
    const auto one = sim::run_population({"pid", "oracle"}, o, &detail);
    o.jobs = 1;
    const auto two = sim::run_population({"oracle"}, o);
    ASSERT_EQ(one.size(), 2u);
    ASSERT_EQ(two.size(), 1u);
    ASSERT_EQ(one[1].extra.size(), two[0].extra.size());
    for (std::size_t i = 0; i < one[1].extra.size(); ++i)
        EXPECT_EQ(one[1].extra[i].value, two[0].extra[i].value) << one[1].extra[i].name;
    EXPECT_EQ(one[1].iae_bar_s, two[0].iae_bar_s);
    ASSERT_EQ(detail.runs.size(), 2u);
    ASSERT_EQ(detail.runs[0].size(), 2u);
    EXPECT_EQ(detail.runs[0][0].settle_s.size(), sim::population_steps().size());
    EXPECT_EQ(detail.runs[0][0].ramp_error_pct.size(), sim::population_ramps().size());

    const auto& oracle = one[1];
    EXPECT_EQ(oracle.controller, "oracle");
    EXPECT_EQ(figure(oracle, "step_cells"), 12.0);
    EXPECT_EQ(figure(oracle, "settled_pct"), 100.0);
    EXPECT_EQ(figure(oracle, "settle_ratio_median"), 1.0);
    EXPECT_EQ(figure(oracle, "settle_ratio_worst"), 1.0);
    EXPECT_EQ(figure(oracle, "stuck_runs"), 0.0);
    EXPECT_EQ(figure(oracle, "cells_without_oracle"), 0.0);
    // Comparisons with the baselines are sprayd's alone.
    EXPECT_FALSE(figure(oracle, "cells_at_least_baselines_pct"));
    // The oracle regulates the field: most of the area within +-10 %.
    EXPECT_GT(*figure(oracle, "area_within_10_pct"), 60.0);
}

TEST(PopulationBenchmark, WarmRunsDifferOnlyForAControllerThatLearns) {
    // sprayd keeps what it learnt of the valve through reset(): after the warm-up its runs are
    // faster than from a fresh controller. pid restores its whole state in reset(), so asked
    // for warm it gives its cold figures exactly: the benchmark reuses the cold runs of the
    // baselines and the oracle as their warm ones.
    sim::BenchmarkOptions o;
    o.quick = true;
    o.plants = 2;
    sim::PopulationDetail d;
    const auto res = sim::run_population({"sprayd", "pid", "pid-warm"}, o, &d);
    ASSERT_EQ(res.size(), 4u);
    EXPECT_EQ(res[0].controller, "sprayd");
    EXPECT_EQ(res[1].controller, "sprayd-warm");
    EXPECT_EQ(res[2].controller, "pid");
    EXPECT_EQ(res[3].controller, "pid-warm");
    for (const auto& runs : d.runs) {
        const auto& pid = runs[2];
        const auto& pid_warm = runs[3];
        EXPECT_EQ(pid.settle_s, pid_warm.settle_s);
        EXPECT_EQ(pid.step_error_pct, pid_warm.step_error_pct);
        EXPECT_EQ(pid.ramp_error_pct, pid_warm.ramp_error_pct);
        EXPECT_EQ(pid.area_within_5_pct, pid_warm.area_within_5_pct);
        EXPECT_NE(runs[0].settle_s, runs[1].settle_s);
    }
    const auto cold = figure(res[0], "settle_ratio_median");
    const auto warm = figure(res[1], "settle_ratio_median");
    ASSERT_TRUE(cold && warm);
    EXPECT_LT(*warm, *cold);
    EXPECT_EQ(figure(res[1], "stuck_runs"), 0.0);
}
