// The long steps of the population benchmark that sprayd's controller settled slowest warm (after
// the warm-up the benchmark gives it: docs/BENCHMARKS.md), each through the supervisor as the
// daemon runs it: pressure mode on the plant's own sections, the warm-up and the step each on a
// fresh plant and a fresh supervisor, one controller through both.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "control/sprayd_controller.hpp"
#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "sim/control_benchmark.hpp"
#include "sim/metrics.hpp"

using namespace sprayd;

namespace {
constexpr double kDt = 0.001;
constexpr int kSections = 6;

struct Outcome {
    double settle_s = std::numeric_limits<double>::infinity();  // after the change, +-2 %
    int corrections = 0;        // drives started after the first one
    bool overpressure = false;  // the alarm was raised at any time after the change
    double max_bar = 0.0;       // true boom pressure after the change
};

struct Boom {
    model::PlantParams params;
    std::uint32_t mask = 0;
    int open = 0;
};

Boom population_boom(std::int64_t seed, int index) {
    const sim::PopulationPlant pp =
        sim::population_plants(index + 1, seed)[static_cast<std::size_t>(index)];
    Boom b;
    b.params = sim::population_params(pp, model::PlantParams{});
    b.mask = (1u << static_cast<unsigned>(pp.sections_open)) - 1u;
    b.open = static_cast<int>(std::lround(std::popcount(b.mask) *
                                          static_cast<double>(b.params.nozzle.count) / kSections));
    return b;
}

// One run of `ctl` on a fresh plant at rest at `sp_bar[0].second`: the set-point of the last
// entry whose time has passed, for `duration_s`. Measured from `t_change` on.
Outcome run(control::SpraydController& ctl, const Boom& b,
            const std::vector<std::pair<double, double>>& sp_bar, double duration_s,
            double t_change) {
    model::EvaluationModel plant{b.params};
    plant.set_nozzles_open(b.open);
    plant.reset_steady(plant.steady_angle_deg(sp_bar.front().second * 1e5));
    rate::NozzleRating rating;
    rating.flow_lpm = b.params.nozzle.flow_lpm;
    rating.pressure_bar = b.params.nozzle.pressure_bar;
    control::Supervisor sup{control::SafetyParams{}, control::RegulationParams{}, rating};
    sup.set_controller(&ctl);
    sup.set_pressure_setpoint(sp_bar.front().second);
    sup.set_sections(b.mask);
    sup.set_mode(control::Mode::pressure);
    Outcome o;
    sim::Trace tr;
    double last_u = 0.0;
    int drives = 0;
    const auto steps = static_cast<long>(std::lround(duration_s / kDt));
    for (long k = 0; k < steps; ++k) {
        const double t = static_cast<double>(k) * kDt;
        double sp = sp_bar.front().second;
        for (const auto& [at, bar] : sp_bar)
            if (t >= at) sp = bar;
        sup.set_pressure_setpoint(sp);
        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = plant.nozzles_total();
        in.nozzles_for_sections = b.open;
        const auto out = sup.step(in);
        if (t >= t_change) {
            tr.t_s.push_back(t);
            tr.pressure_pa.push_back(plant.sensor_pressure_true_pa());
            o.overpressure = o.overpressure || sup.alarm(control::Alarm::overpressure);
            o.max_bar = std::max(o.max_bar, plant.sensor_pressure_true_pa() * 1e-5);
            if (last_u == 0.0 && out.voltage_v != 0.0) ++drives;
        }
        last_u = out.voltage_v;
        plant.step(out.voltage_v, kDt);
    }
    if (!tr.t_s.empty())
        if (const auto ts = sim::settle_time(tr, t_change, sp_bar.back().second * 1e5))
            o.settle_s = *ts - t_change;
    o.corrections = std::max(0, drives - 1);
    return o;
}

// Plant `index` of the population's draw for `seed`, warm: a fresh sprayd controller (`sp`)
// first runs the benchmark's warm-up on it (2.5 -> 3.5 -> 1.5 -> 4.0 -> 2.5 bar, 2 s each),
// then `from_bar` for 1 s at rest, then `to_bar` held 10 s.
Outcome warm_population_step(std::int64_t seed, int index, double from_bar, double to_bar,
                             const control::SpraydParams& sp = {}) {
    const Boom b = population_boom(seed, index);
    control::SpraydController ctl{sp, kDt};
    (void)run(ctl, b, {{0.0, 2.5}, {1.0, 3.5}, {3.0, 1.5}, {5.0, 4.0}, {7.0, 2.5}}, 9.0, 9.0);
    return run(ctl, b, {{0.0, from_bar}, {1.0, to_bar}}, 11.0, 1.0);
}
}  // namespace

// Seed 1 plant 12 (K_m x1.61, breakaway 1.43x Coulomb, nozzle flow x0.55, 0.39 L, noise x4.85),
// warm, 5 -> 1 bar: at 1 bar the map (20) of the design's nozzles is flatter than the boom's,
// and after the move at full voltage every correction went 40-80 % of the way, each a quiet
// time (or the 1 s guard) after the last. A correction that went less far than predicted now
// makes the next one at that set-point longer by as much (at most twice).
TEST(SpraydLanding, ACorrectionThatWentShortLengthensTheNextOneAtOneBar) {
    const Outcome o = warm_population_step(1, 12, 5.0, 1.0);
    control::SpraydParams off;
    off.landing_gain_min = 1.0;
    const Outcome before = warm_population_step(1, 12, 5.0, 1.0, off);
    RecordProperty("settle_s", std::to_string(o.settle_s));
    RecordProperty("settle_s_without", std::to_string(before.settle_s));
    EXPECT_LT(o.settle_s, 0.85 * before.settle_s);
    EXPECT_FALSE(o.overpressure);
}

// Seed 9001 plant 50, cold, the field run (rate mode, sections switching) as the benchmark runs
// it: with the landing's gain only ever shortening a correction, its area within +-5 % of the
// rate fell from 70.1 to 43.5 %. Kept in both directions, 71.8 %.
TEST(SpraydLanding, TheFieldOfSeed9001Plant50IsAsWithoutTheLandingGain) {
    sim::BenchmarkOptions o;
    o.seed = 9001;
    o.plants = 51;
    o.only_plant = 50;
    o.jobs = 1;
    sim::PopulationDetail d;
    (void)sim::run_population({"sprayd"}, o, &d);
    ASSERT_EQ(d.runs.size(), 1u);
    const sim::PopulationRun& cold = d.runs[0][0];
    ASSERT_EQ(cold.controller, "sprayd");
    RecordProperty("area_within_5_pct", std::to_string(cold.area_within_5_pct));
    EXPECT_GT(cold.area_within_5_pct, 65.0);
    EXPECT_FALSE(cold.field_overpressure);
}
