// sprayd's controller keeps a move up beyond the pressure it has seen under the limit with the
// pump's ripple on top: it measures how far the boom rises above its ripple mean at rest and aims
// the cautious move so that the peaks, not the mean, stay under the limit (docs/CONTROL.md, 7.).
#include <gtest/gtest.h>

#include <algorithm>
#include <utility>

#include "control/sprayd_controller.hpp"
#include "controller_steps.hpp"
#include "model/evaluation_model.hpp"
#include "sim/closed_loop.hpp"

using namespace sprayd;

namespace {
// Steps between 1.5 and 3.5 bar (each run from rest, 3 s), as a sprayer's first minute: the
// controller keeps what it learnt across its resets, as in the daemon.
void work(control::SpraydController& c, const model::PlantParams& pp) {
    test::run_steps(c, pp, {{2.5, 3.5}, {3.5, 1.5}, {1.5, 3.0}, {3.0, 2.5}});
}

// The highest pressure the boom reaches in a step from `from_bar` to `to_bar` after the work.
double peak_of_step(control::SpraydController& c, const model::PlantParams& pp, double from_bar,
                    double to_bar) {
    model::EvaluationModel plant{pp};
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));
    c.reset(plant.measured_pressure_pa());
    sim::Profile prof;
    prof.duration_s = 4.0;
    prof.setpoint_pa = [=](double t) { return (t < 0.5 ? from_bar : to_bar) * 1e5; };
    double peak_pa = 0.0;
    sim::run(plant, &c, prof, [&](const sim::Sample& s) {
        if (s.t_s > 0.5) peak_pa = std::max(peak_pa, s.pressure_pa);
    });
    return peak_pa;
}
}  // namespace

TEST(SpraydRippleLimit, MeasuresTheRippleAboveTheMean) {
    // A 0.2 L accumulator lets much more of the pump's ripple through to the boom than a 2 L one.
    model::PlantParams small, large;
    small.accumulator.gas_volume_l = 0.2;
    large.accumulator.gas_volume_l = 2.0;
    control::SpraydController cs{control::SpraydParams{}}, cl{control::SpraydParams{}};
    work(cs, small);
    work(cl, large);
    EXPECT_GT(cs.ripple_share(), 0.04);
    EXPECT_LT(cl.ripple_share(), 0.03);
    EXPECT_GT(cs.ripple_share(), 2.0 * cl.ripple_share());
    EXPECT_LE(cs.ripple_share(), 0.5);  // bounded
}

TEST(SpraydRippleLimit, KeepsThePeaksOfAMoveBeyondTheSeenUnderTheLimit) {
    // After working between 1.5 and 3.5 bar, a step 2 -> 5.8 bar on a 0.2 L accumulator, whose
    // boom rises about 10 % above its mean: aimed for the mean alone (ripple_margin 0), the
    // cautious move beyond the seen pressure lets the peaks past first_move_limit_bar (6 bar;
    // measured 6.02-6.05 bar); with the measured rise on top they stay under it (5.65-5.70 bar).
    for (double km : {1.0, 1.5, 2.0}) {
        model::PlantParams pp = model::perturbed(model::PlantParams{}, km, 1.0);
        pp.accumulator.gas_volume_l = 0.2;
        control::SpraydParams sp;
        control::SpraydController c{sp};
        work(c, pp);
        EXPECT_GT(c.ripple_share(), 0.04) << km;
        EXPECT_LT(peak_of_step(c, pp, 2.0, 5.8), sp.first_move_limit_bar * 1e5) << km;
    }
}
