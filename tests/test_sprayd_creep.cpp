// Steps that stayed more than 2 % off 10 s after the change on plants of the population benchmark
// (seed 4711, cold), each as the benchmark runs it: through the supervisor as the daemon runs
// it, pressure mode on the plant's own sections, at rest at the first set-point for 1 s.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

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
    double late_error_pct = 0;  // the 0.5 s mean 10 s after the change, against the set-point
    bool overpressure = false;  // the alarm was raised at any time after the change
    double max_bar = 0.0;       // true boom pressure after the change
};

// Plant `index` of the population's draw for `seed`, a fresh sprayd controller on it (`sp`),
// `from_bar` for 1 s at rest, then `to_bar` held 10 s.
Outcome population_step(std::int64_t seed, int index, double from_bar, double to_bar,
                        const control::SpraydParams& sp = {}) {
    const sim::PopulationPlant pp =
        sim::population_plants(index + 1, seed)[static_cast<std::size_t>(index)];
    const model::PlantParams params = sim::population_params(pp, model::PlantParams{});
    model::EvaluationModel plant{params};
    const int total = params.nozzle.count;
    const std::uint32_t mask = (1u << static_cast<unsigned>(pp.sections_open)) - 1u;
    const int open =
        static_cast<int>(std::lround(std::popcount(mask) * static_cast<double>(total) / kSections));
    plant.set_nozzles_open(open);
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));

    control::SpraydController ctl{sp, kDt};
    rate::NozzleRating rating;
    rating.flow_lpm = params.nozzle.flow_lpm;
    rating.pressure_bar = params.nozzle.pressure_bar;
    control::Supervisor sup{control::SafetyParams{}, control::RegulationParams{}, rating};
    sup.set_controller(&ctl);
    sup.set_pressure_setpoint(from_bar);
    sup.set_sections(mask);
    sup.set_mode(control::Mode::pressure);

    Outcome o;
    sim::Trace tr;
    const double t_change = 1.0, t_end = t_change + 10.0;
    for (long k = 0;; ++k) {
        const double t = static_cast<double>(k) * kDt;
        if (t >= t_end) break;
        sup.set_pressure_setpoint(t >= t_change ? to_bar : from_bar);
        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.nozzles_total = plant.nozzles_total();
        in.nozzles_for_sections = open;
        const auto out = sup.step(in);
        if (t >= t_change) {
            tr.t_s.push_back(t);
            tr.pressure_pa.push_back(plant.sensor_pressure_true_pa());
            o.overpressure = o.overpressure || sup.alarm(control::Alarm::overpressure);
            o.max_bar = std::max(o.max_bar, plant.sensor_pressure_true_pa() * 1e-5);
        }
        plant.step(out.voltage_v, kDt);
    }
    if (const auto ts = sim::settle_time(tr, t_change, to_bar * 1e5)) o.settle_s = *ts - t_change;
    o.late_error_pct = 100.0 * (sim::mean_pressure(tr, t_end - 0.5, t_end) / (to_bar * 1e5) - 1.0);
    return o;
}
}  // namespace

// A slow valve (K_m x0.52): the first 5 -> 1 bar move at full voltage falls short, and the law
// near the target then drives 3.0-3.6 V, just above the breakaway: the valve crept at 0.5-0.6
// deg/s, the prediction ran ahead of it at (16)'s speed and the bias took that in at the moving
// rate; +3.4 % 10 s after the change. The creep watch raises the stop voltage of that direction.
TEST(SpraydCreep, ASlowValveCreepingAboveItsBreakawayIsDrivenHarder) {
    const Outcome o = population_step(4711, 3, 5.0, 1.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 8.0);
    EXPECT_FALSE(o.overpressure);
}

// Plant 47 (K_m x0.66, Coulomb x1.12 above the design's c0): the creep fell to 0.1 deg/s and
// the boom was still at 1.96 bar against 1 bar 10 s after the change.
TEST(SpraydCreep, AValveWithAHigherStopVoltageCreepingAtATenthOfADegreeIsDrivenHarder) {
    const Outcome o = population_step(4711, 47, 5.0, 1.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 8.0);
    EXPECT_FALSE(o.overpressure);
}

// Plant 61 (K_m x1.69 on 0.54x nozzles, 3 sections, 0.22 L): at 1 bar 0.3 deg of the valve is
// 0.27 bar. Every correction went about twice as far as predicted (the map (20) of the design's
// nozzles is much flatter there than the boom's), the least squares fitting one speed to every
// pressure learnt the valve slower each time, and the landing hunted 0.74-1.79 bar until the
// boom went to 0.08 bar: -87.4 % 10 s after the change. The next correction at that set-point
// is now aimed shorter by what the last one went beyond its prediction.
TEST(SpraydCreep, AFastValveOnSmallNozzlesLandsAtOneBar) {
    const Outcome o = population_step(4711, 61, 5.0, 1.0);
    EXPECT_NEAR(o.late_error_pct, 0.0, 2.0);
    EXPECT_LT(o.settle_s, 10.0);
    EXPECT_FALSE(o.overpressure);
}

// The landing's gain only shortens a correction: on the same plant, a step up to where the
// limit is near stays under it.
TEST(SpraydCreep, TheLandingGainNeverPushesAMoveUpPastTheLimit) {
    const Outcome o = population_step(4711, 61, 1.0, 5.0);
    EXPECT_FALSE(o.overpressure);
    EXPECT_LT(o.max_bar, 6.5);
}
