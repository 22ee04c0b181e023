#include "control/pid.hpp"

#include <algorithm>
#include <cmath>

#include "model/reduced_model.hpp"

namespace sprayd::control {

void read_pid_params(config::TableReader& t, PidParams& p) {
    t.number("kp_v_per_bar", p.kp_v_per_bar, 0.0, 1000.0, "V/bar");
    t.number("ti_s", p.ti_s, 0.0, 1000.0, "s");
    t.number("td_s", p.td_s, 0.0, 100.0, "s");
    t.number("derivative_filter", p.derivative_filter, 1.0, 1000.0);
    t.number("window_s", p.window_s, 0.001, 0.5, "s");
    t.number("u_max_v", p.u_max_v, 1.0, 48.0, "V");
    t.finish();
}

Pid::Pid(const PidParams& p, double dt_s) : p_(p), dt_s_(dt_s), mean_(p.window_s, dt_s) {
    reset(2.0e5);
}

void Pid::reset(double pressure_pa) {
    y_bar_ = y_last_bar_ = pressure_pa * 1e-5;
    setpoint_bar_ = y_bar_;
    mean_.fill(y_bar_);
    integral_bar_s_ = 0.0;
    derivative_bar_s_ = 0.0;
    error_bar_ = 0.0;
}

double Pid::update(const ControlInput& in) {
    // The period just held: longer than one after missed periods.
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    if (in.nozzles_total > 0 && in.nozzles_open == 0) return 0.0;  // nothing to regulate
    y_bar_ = mean_.push(in.pressure_pa * 1e-5);
    setpoint_bar_ = in.setpoint_pa * 1e-5;
    error_bar_ = setpoint_bar_ - y_bar_;
    if (p_.td_s > 0.0) {
        const double tf = p_.td_s / p_.derivative_filter;
        const double raw = (y_bar_ - y_last_bar_) / dt;
        derivative_bar_s_ += std::min(1.0, dt / tf) * (raw - derivative_bar_s_);
    }
    y_last_bar_ = y_bar_;
    const double integral_term = p_.ti_s > 0.0 ? integral_bar_s_ / p_.ti_s : 0.0;
    double u = p_.kp_v_per_bar * (error_bar_ + integral_term - p_.td_s * derivative_bar_s_);
    const bool saturated = std::abs(u) >= p_.u_max_v;
    u = std::clamp(u, -p_.u_max_v, p_.u_max_v);
    // Anti-windup: integrate unless the output is saturated and the error would push it further.
    if (p_.ti_s > 0.0 && !(saturated && error_bar_ * u > 0.0)) integral_bar_s_ += error_bar_ * dt;
    return u;
}

ControllerTelemetry Pid::telemetry() const {
    return {model::angle_of_pressure(p_.design, y_bar_ * 1e5),
            model::angle_of_pressure(p_.design, setpoint_bar_ * 1e5), error_bar_};
}

}  // namespace sprayd::control
