// sprayd's controller told its valve better (a commissioning's K_m, docs/CALIBRATE.md) does at
// least as well as with Table II's: the first move up on a valve it has not driven yet is no
// more cautious for knowing that the valve is fast.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/sprayd_controller.hpp"
#include "model/evaluation_model.hpp"
#include "population_factors.hpp"
#include "sim/closed_loop.hpp"
#include "sim/control_benchmark.hpp"
#include "sim/metrics.hpp"

using namespace sprayd;

namespace {
constexpr double kTable2Km = 1.71;  // Table II's K_m, deg/(V s)

struct FirstStep {
    double settle_s = std::numeric_limits<double>::infinity();  // after the change, +-2 %
    double max_bar = 0.0;  // the boom's true pressure, highest after the change
};

// 1 -> 5 bar from rest on a valve the controller has not driven yet: its first move up.
FirstStep first_step_up(const model::PlantParams& pp, const control::SpraydParams& sp) {
    control::SpraydController c{sp};
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(1.0e5));
    c.reset(plant.measured_pressure_pa());
    sim::Profile prof;
    prof.duration_s = 7.0;
    prof.setpoint_pa = [](double t) { return (t < 1.0 ? 1.0 : 5.0) * 1e5; };
    sim::Trace tr;
    FirstStep r;
    sim::run(plant, &c, prof, [&](const sim::Sample& s) {
        tr.t_s.push_back(s.t_s);
        tr.pressure_pa.push_back(s.pressure_pa);
        if (s.t_s >= 1.0) r.max_bar = std::max(r.max_bar, plant.sensor_pressure_true_pa() * 1e-5);
    });
    if (const auto ts = sim::settle_time(tr, 1.0, 5.0e5)) r.settle_s = *ts - 1.0;
    return r;
}

FirstStep first_step_up(const model::PlantParams& pp, double design_km) {
    control::SpraydParams sp;
    sp.design.km_deg_per_vs = design_km;
    return first_step_up(pp, sp);
}
}  // namespace

TEST(SpraydDesign, AFastStickyValvesOwnKmSettlesTheFirstStepUpNoLater) {
    // The population's seed 2027 plant 9: K_m 1.85 times Table II's, a breakaway 1.68 times the
    // running friction, a small accumulator, noise x4. With Table II's K_m its first move up
    // goes 1.85 times as far as aimed; told the valve's own K_m the controller aims for the
    // same distance (the caution bounds the fastest valve there is, first_move_km_max_deg_per_vs,
    // not a multiple of the design's K_m), so it lands as soon, and as far under the limit.
    // With the caution a fixed multiple of the design's K_m: 3.99 s against 3.82 s.
    const model::PlantParams pp = sim::population_params(
        test::population_factors(1.849, 1.301, 1.682, 0.175, 0.243, 0.274, 536.0, 0.952, 4.06),
        model::PlantParams{});
    const FirstStep table2 = first_step_up(pp, kTable2Km);
    const FirstStep own = first_step_up(pp, 1.849 * kTable2Km);
    EXPECT_LT(table2.settle_s, 5.0);
    EXPECT_LE(own.settle_s, table2.settle_s + 0.05);
    EXPECT_LT(own.max_bar, control::SpraydParams{}.first_move_limit_bar);
    EXPECT_LT(own.max_bar, table2.max_bar + 0.1);
}

TEST(SpraydDesign, TableIIsDesignKeepsItsCaution) {
    // With Table II's K_m the bound is first_move_ratio itself (5.13 / 1.71 = 3): the first
    // step up on a fast sticky valve is the one it was with the caution a fixed multiple (the
    // population benchmark, which runs Table II's design, is unchanged by the bound).
    const model::PlantParams pp = sim::population_params(
        test::population_factors(1.849, 1.301, 1.682, 0.175, 0.243, 0.274, 536.0, 0.952, 4.06),
        model::PlantParams{});
    control::SpraydParams off;
    off.first_move_km_max_deg_per_vs = 0.0;  // first_move_ratio alone
    const FirstStep bound = first_step_up(pp, control::SpraydParams{});
    const FirstStep ratio = first_step_up(pp, off);
    EXPECT_EQ(bound.settle_s, ratio.settle_s);
    EXPECT_EQ(bound.max_bar, ratio.max_bar);
}
