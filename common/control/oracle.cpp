#include "control/oracle.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::control {

Oracle::Oracle(const model::EvaluationModel& plant, double u_max_v, double dt_s)
    : plant_(plant), u_max_v_(u_max_v), dt_s_(dt_s) {
    const model::ReducedParams r = model::reduce(plant.params(), plant.params().nozzle.count);
    km_deg_per_vs_ = r.km_deg_per_vs;
    c0_v_ = r.c0_v;
    c1_v_ = r.c1_v;
    // How far the valve coasts once the voltage is cut, per deg/s of speed: measured on a copy
    // of the plant at full speed (the motor's electrical and mechanical lag).
    model::EvaluationModel twin(plant.params());
    twin.reset_steady(45.0);
    for (int k = 0; k < 50; ++k)
        twin.step(u_max_v_, dt_s_);
    const double x_cut = twin.valve_deg(), v_cut = twin.speed_deg_s();
    for (int k = 0; k < 50 && twin.speed_deg_s() != 0.0; ++k)
        twin.step(0.0, dt_s_);
    coast_s_ = v_cut > 0.0 ? (twin.valve_deg() - x_cut) / v_cut : 0.0;
    // How far one period's push from rest takes the valve (coast included), voltage by voltage.
    for (std::size_t i = 0; i < push_v_.size(); ++i) {
        push_v_[i] = c1_v_ + (u_max_v_ - c1_v_) * static_cast<double>(i) /
                                 static_cast<double>(push_v_.size() - 1);
        twin.reset_steady(45.0);
        twin.step(push_v_[i], dt_s_);
        for (int k = 0; k < 50 && twin.speed_deg_s() != 0.0; ++k)
            twin.step(0.0, dt_s_);
        push_deg_[i] = twin.valve_deg() - 45.0;
    }
    reset(plant.measured_pressure_pa());
}

void Oracle::reset(double) {
    valve_deg_ = target_deg_ = plant_.valve_deg();
}

double Oracle::update(const ControlInput& in) {
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    valve_deg_ = plant_.valve_deg();
    target_deg_ = plant_.steady_angle_deg(in.setpoint_pa);
    const double err = target_deg_ - valve_deg_;
    // At 1 kHz a full-voltage move lands within half a period of travel (0.01 deg, 0.2 % of
    // 3 bar): that is "there".
    const double full_travel = km_deg_per_vs_ * (u_max_v_ - c0_v_) * dt;
    const double speed = plant_.speed_deg_s();
    if (speed == 0.0 && std::abs(err) <= 0.5 * full_travel) return 0.0;
    const double direction = err > 0.0 ? 1.0 : -1.0;
    if (speed * direction > 0.0) {
        // Moving towards the target: cut the voltage when the coast lands it there (within half
        // a period of travel); never reverse at the end of a move.
        const double left_after_coast = direction * (err - speed * coast_s_);
        if (left_after_coast <= 0.5 * std::abs(speed) * dt) return 0.0;
        return direction * u_max_v_;
    }
    if (speed * direction < 0.0) return 0.0;  // still coasting the other way: let it stop
    // At rest: full voltage, or for the last bit the one-period push that lands closest.
    if (std::abs(err) >= full_travel) return direction * u_max_v_;
    std::size_t best = 0;
    for (std::size_t i = 0; i < push_v_.size(); ++i)
        if (std::abs(push_deg_[i] - std::abs(err)) < std::abs(push_deg_[best] - std::abs(err)))
            best = i;
    return push_deg_[best] > 0.0 ? direction * push_v_[best] : 0.0;
}
ControllerTelemetry Oracle::telemetry() const {
    return {valve_deg_, target_deg_, target_deg_ - valve_deg_};
}

}  // namespace sprayd::control
