// The paper's controller: the law as written, and its behaviour on the reduced model.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/paper_smc.hpp"
#include "control/registry.hpp"
#include "model/reduced_model.hpp"
#include "sim/closed_loop.hpp"
#include "sim/metrics.hpp"

using namespace sprayd;

TEST(PaperSmc, DefaultsFromSectionVIII) {
    control::PaperSmcParams p;
    EXPECT_DOUBLE_EQ(p.E, 7.0);
    EXPECT_DOUBLE_EQ(p.a, 10.0);
    EXPECT_DOUBLE_EQ(p.hhat_s, 0.0);
    EXPECT_NEAR(p.u_d(), 6.84, 1e-12);  // Table II
}

TEST(PaperSmc, LawEq39ByHand) {
    control::PaperSmcParams p;
    control::PaperSmc c(p, 0.001);
    c.reset(2.0e5);  // at rest at 2 bar: x1-hat = x1(t-h) = 69.913 deg
    control::ControlInput in;
    in.pressure_pa = 2.0e5;
    in.setpoint_pa = 2.1e5;
    const double xd = model::angle_of_pressure(p.design, 2.1e5);
    const double xhat = model::angle_of_pressure(p.design, 2.0e5);
    const double s = xhat - xd;  // (22) < 0: below the set-point
    const double u_expected = -(6.84 * -1.0 + 7.0 * 0.0 + 10.0 * s) / 1.71;  // (39)
    EXPECT_NEAR(c.update(in), u_expected, 1e-9);
    // The observer (21) moved by K_m f_d(u) dt.
    EXPECT_NEAR(c.estimate_deg(), xhat + 0.001 * 1.71 * (u_expected - 2.72), 1e-12);
}

TEST(PaperSmc, SaturatesAt14V) {
    control::PaperSmc c(control::PaperSmcParams{}, 0.001);
    c.reset(1.0e5);
    control::ControlInput in;
    in.pressure_pa = 1.0e5;
    in.setpoint_pa = 5.0e5;
    EXPECT_DOUBLE_EQ(c.update(in), 14.0);
    c.reset(5.0e5);
    in.pressure_pa = 5.0e5;
    in.setpoint_pa = 1.0e5;
    EXPECT_DOUBLE_EQ(c.update(in), -14.0);
}

TEST(PaperSmc, SignOfZeroIsSelectable) {
    for (auto [conv, expected] :
         {std::pair{control::SignZero::zero, 0.0}, std::pair{control::SignZero::plus, -6.84 / 1.71},
          std::pair{control::SignZero::minus, 6.84 / 1.71}}) {
        control::PaperSmcParams p;
        p.sign_zero = conv;
        control::PaperSmc c(p, 0.001);
        c.reset(2.0e5);
        control::ControlInput in;
        in.pressure_pa = 2.0e5;
        in.setpoint_pa = 2.0e5;  // s = 0 exactly, no innovation
        EXPECT_NEAR(c.update(in), expected, 1e-12);
    }
}

TEST(PaperSmc, HhatUsesHistory) {
    // With h-hat = 50 ms the innovation compares the measurement with x1-hat 50 periods ago.
    control::PaperSmcParams p;
    p.hhat_s = 0.05;
    control::PaperSmc c(p, 0.001);
    c.reset(2.0e5);
    control::ControlInput in;
    in.pressure_pa = 2.0e5;
    in.setpoint_pa = 3.0e5;
    const double x0 = c.estimate_deg();
    for (int k = 0; k < 50; ++k)
        c.update(in);
    ASSERT_GT(c.estimate_deg(), x0 + 0.1);  // the estimate has moved ...
    const double u = c.update(in);          // ... but the innovation still sees x0 here
    const double s = c.telemetry().surface;
    (void)s;
    EXPECT_NEAR(c.measured_angle_deg(), x0, 1e-9);
    EXPECT_TRUE(std::isfinite(u));
}

namespace {
struct StepRun {
    double settle_s;
    double error_pct;
};
StepRun step_on_reduced(double delay_s, double hhat_s, double from_bar, double to_bar) {
    model::ReducedParams r;
    r.delay_closing_s = r.delay_opening_s = delay_s;
    model::ReducedModel plant(r, 0.001);
    plant.reset_steady(plant.steady_angle_deg(from_bar * 1e5));
    control::PaperSmcParams p;
    p.hhat_s = hhat_s;
    control::PaperSmc c(p, 0.001);
    c.reset(plant.measured_pressure_pa());
    sim::Profile prof;
    prof.duration_s = 6.0;
    prof.setpoint_pa = [=](double t) { return (t < 1.0 ? from_bar : to_bar) * 1e5; };
    sim::Trace tr;
    sim::run(plant, &c, prof, [&](const sim::Sample& s) {
        tr.t_s.push_back(s.t_s);
        tr.pressure_pa.push_back(s.pressure_pa);
    });
    const auto ts = sim::settle_time(tr, 1.0, to_bar * 1e5);
    const double last = sim::mean_pressure(tr, 5.0, 6.0);
    return {ts ? *ts - 1.0 : std::numeric_limits<double>::infinity(),
            100.0 * (last / (to_bar * 1e5) - 1.0)};
}
}  // namespace

TEST(PaperSmc, SettlesOnReducedModelWithMatchingDelayEstimate) {
    // h-hat = h: the observer error obeys (24) from zero, so it stays zero; the pressure
    // reaches the set-point without steady-state error, the delay h after the valve.
    for (double h : {0.1, 0.15, 0.2}) {
        const StepRun up = step_on_reduced(h, h, 2.0, 3.0);
        EXPECT_LT(up.settle_s, h + 0.3) << "h = " << h;
        EXPECT_NEAR(up.error_pct, 0.0, 0.05) << "h = " << h;
        const StepRun down = step_on_reduced(h, h, 3.0, 2.0);
        EXPECT_LT(down.settle_s, h + 0.3) << "h = " << h;
        EXPECT_NEAR(down.error_pct, 0.0, 0.05) << "h = " << h;
    }
}

TEST(PaperSmc, SettlesOnReducedModelWithHhatZero) {
    // Section VIII's choice h-hat = 0 with E = 7 < pi/(2 h): slower (the innovation rings
    // with the delay) but still no steady-state error.
    const StepRun up = step_on_reduced(0.15, 0.0, 2.0, 3.0);
    EXPECT_LT(up.settle_s, 4.0);
    EXPECT_NEAR(up.error_pct, 0.0, 0.2);
}

TEST(Registry, BuildsByNameAndRejectsUnknown) {
    control::ControllerSettings s;
    auto c = control::make_controller("paper-smc", s, 0.001);
    EXPECT_EQ(c->name(), "paper-smc");
    EXPECT_THROW(control::make_controller("nope", s, 0.001), std::invalid_argument);
}
