// Every estimate follows the voltage actually applied, whoever applied it: sprayd's controller
// through the supervisor as the daemon runs it, while the supervisor (overpressure) or the
// operator (manual mode) drives the valve, and the simulated sprayer's start after a restart
// with a restored set-point.
#include <gtest/gtest.h>

#include <cmath>

#include "control/sprayd_controller.hpp"
#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "sim/scenario.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;

namespace {
constexpr double kDt = 0.001;

// The Table II plant at rest at `bar` with every nozzle open, sprayd's controller in the
// supervisor, stepped as the daemon's loop steps them.
struct Rig {
    explicit Rig(double bar, const control::SafetyParams& safety = {})
        : sup(safety, control::RegulationParams{}, {}) {
        plant.reset_steady(plant.steady_angle_deg(bar * 1e5));
        sup.set_controller(&ctl);
        sup.set_sections(0x3F);
        sup.set_pressure_setpoint(bar);
    }
    void run(double s) {
        for (double end = t + s; t < end; t += kDt) {
            control::SupervisorInput in;
            in.t_s = t;
            in.dt_s = kDt;
            in.pressure_pa = plant.measured_pressure_pa();
            in.nozzles_total = plant.nozzles_total();
            in.nozzles_for_sections = plant.nozzles_total();
            const auto out = sup.step(in);
            overpressure = overpressure || sup.alarm(control::Alarm::overpressure);
            max_bar = std::max(max_bar, plant.sensor_pressure_true_pa() * 1e-5);
            plant.step(out.voltage_v, kDt);
        }
    }
    double estimate_error_deg() const { return ctl.telemetry().valve_deg_est - plant.valve_deg(); }

    model::EvaluationModel plant{model::PlantParams{}};
    control::SpraydController ctl{control::SpraydParams{}, kDt};
    control::Supervisor sup;
    double t = 0.0;
    bool overpressure = false;
    double max_bar = 0.0;
};
}  // namespace

// Manual mode: the operator closes the valve until the pressure passes the limit, the
// supervisor drives it open again. The controller, not in charge, kept the estimate of the
// valve it last drove (seen in the daemon: valve_deg_est 72.7 against the valve's 66.4).
TEST(SpraydFollow, EstimateFollowsTheValveThroughAnOverpressureInManualMode) {
    Rig r(3.0);
    r.sup.set_mode(control::Mode::pressure);
    r.run(3.0);
    ASSERT_LT(std::abs(r.estimate_error_deg()), 0.5);
    r.sup.set_mode(control::Mode::manual);
    r.sup.jog(+1, 800.0, r.t);  // closing: the pressure rises past 6.5 bar
    double worst_deg = 0.0;     // while driven, by the jog and then by the supervisor
    for (int i = 0; i < 150; ++i) {
        r.run(0.01);
        worst_deg = std::max(worst_deg, std::abs(r.estimate_error_deg()));
    }
    ASSERT_TRUE(r.overpressure);
    ASSERT_FALSE(r.sup.alarm(control::Alarm::overpressure));  // cleared: the valve holds
    r.run(2.0);
    // While driven it is a prediction (the valve opens faster against 6.5 bar than (16)
    // says); at rest the bias has learnt the boom.
    EXPECT_LT(worst_deg, 1.5);
    EXPECT_LT(std::abs(r.estimate_error_deg()), 0.3)
        << r.ctl.telemetry().valve_deg_est << " deg estimated, the valve at "
        << r.plant.valve_deg();
}

// The operator closes the valve in manual mode past the limit and hands over to pressure mode
// while the supervisor is opening it: the supervisor resets the controller once the
// overpressure clears, with the boom still showing the opening coming. The controller goes on
// from the valve as it was driven: the opening it did not command is not learnt into its bias
// as a model error (its estimate was seated on the falling boom, and the bias took up the rest
// of the fall), and what it learnt of the valve's sides is kept.
TEST(SpraydFollow, OverpressureOpeningIsNotLearntAsAModelError) {
    Rig r(3.0);
    r.sup.set_mode(control::Mode::pressure);
    r.run(4.0);
    const double bias_before = r.ctl.bias_deg();
    const control::ValveSide up = r.ctl.side(0);
    r.sup.set_mode(control::Mode::manual);
    r.sup.jog(+1, 1500.0, r.t);
    while (!r.overpressure && r.t < 10.0)
        r.run(kDt);
    ASSERT_TRUE(r.overpressure) << r.max_bar << " bar at most";
    r.sup.set_mode(control::Mode::pressure);
    r.run(5.0);
    EXPECT_LT(std::abs(r.ctl.bias_deg() - bias_before), 0.5)
        << "bias " << bias_before << " -> " << r.ctl.bias_deg() << " deg";
    EXPECT_GE(r.ctl.side(0).moves, up.moves);
    EXPECT_NEAR(r.ctl.side(0).speed_scale, up.speed_scale, 0.05);
    EXPECT_LT(std::abs(r.estimate_error_deg()), 0.5);
    EXPECT_NEAR(r.plant.sensor_pressure_true_pa() * 1e-5, 3.0, 0.06);
}

// A restart with a restored 3.5 bar set-point: the simulated sprayer started with the valve at
// that set-point's angle and the boom closed (sprayd starts in off), which dead-heads the boom
// at 7 bar: overpressure within 5 ms of the start. Nor may the first moves once the boom
// opens in pressure mode pass the limit.
TEST(SpraydFollow, RestartWithARestoredSetpointTripsNoOverpressure) {
    for (double bar : {3.3, 3.5, 5.0}) {
        sim::Scenario sc;
        daemon::SimPlantIo io(sc, 6, 8, bar, control::SafetyParams{}.overpressure_clear_bar);
        control::SpraydController ctl{control::SpraydParams{}, kDt};
        control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, {});
        sup.set_controller(&ctl);
        sup.set_pressure_setpoint(bar);
        bool over = false;
        double last_bar = 0.0;
        for (long k = 0; k < 8000; ++k) {
            const double t = static_cast<double>(k) * kDt;
            if (k == 1000) {  // the operator opens the boom in pressure mode after 1 s
                sup.set_sections(0x3F);
                sup.set_mode(control::Mode::pressure);
            }
            daemon::PlantReading rd;
            (void)io.read(t, rd);
            control::SupervisorInput in;
            in.t_s = t;
            in.dt_s = kDt;
            in.pressure_pa = rd.pressure_pa;
            in.pressure_fresh = rd.pressure_fresh;
            in.nozzles_total = io.nozzles_total();
            const std::uint32_t applied = sup.mode() == control::Mode::off ? 0u : sup.sections();
            in.nozzles_for_sections = io.nozzles_for(applied);
            const auto out = sup.step(in);
            over = over || sup.alarm(control::Alarm::overpressure);
            (void)io.write(t, kDt, out.voltage_v, out.sections);
            last_bar = io.model().sensor_pressure_true_pa() * 1e-5;
        }
        EXPECT_FALSE(over) << bar << " bar restored";
        EXPECT_NEAR(last_bar, bar, 0.02 * bar) << bar << " bar restored";
    }
}
