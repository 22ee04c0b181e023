#include "control/valvecal.hpp"

#include <algorithm>
#include <cmath>

#include "model/reduced_model.hpp"

namespace sprayd::control {

void read_valvecal_params(config::TableReader& t, ValveCalParams& p) {
    t.integer("backlash", p.backlash, 1, 9);
    t.integer("speed", p.speed, 1, 9);
    t.integer("brake_point", p.brake_point, 0, 9);
    t.integer("dead_band", p.dead_band, 1, 9);
    t.number("cycle_s", p.cycle_s, 0.01, 10.0, "s");
    t.number("pulse_ms_per_pct", p.pulse_ms_per_pct, 0.0, 1000.0, "ms per % and speed step");
    t.number("brake_factor", p.brake_factor, 0.0, 1.0);
    t.number("backlash_ms", p.backlash_ms, 0.0, 1000.0, "ms per step");
    t.number("window_s", p.window_s, 0.001, 0.5, "s");
    t.number("u_max_v", p.u_max_v, 1.0, 48.0, "V");
    t.finish();
}

ValveCal::ValveCal(const ValveCalParams& p, double dt_s)
    : p_(p), dt_s_(dt_s), mean_(p.window_s, dt_s) {
    reset(2.0e5);
}

void ValveCal::reset(double pressure_pa) {
    mean_.fill(pressure_pa);
    y_pa_ = setpoint_pa_ = pressure_pa;
    cycle_left_s_ = pulse_left_s_ = 0.0;
    direction_ = last_direction_ = 0;
    error_pct_ = 0.0;
}

double ValveCal::update(const ControlInput& in) {
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    if (in.nozzles_total > 0 && in.nozzles_open == 0) return 0.0;  // nothing to regulate
    y_pa_ = mean_.push(in.pressure_pa);
    setpoint_pa_ = in.setpoint_pa;
    error_pct_ = setpoint_pa_ > 0.0 ? 100.0 * (setpoint_pa_ - y_pa_) / setpoint_pa_ : 0.0;
    // Times are counted in periods; half a period absorbs the rounding of the sums.
    if (cycle_left_s_ <= 0.5 * dt) {
        // A correction: a pulse whose length grows with the error, shorter within the brake
        // point, longer after a reversal.
        cycle_left_s_ += p_.cycle_s;
        const double e = std::abs(error_pct_);
        pulse_left_s_ = 0.0;
        direction_ = 0;
        if (e >= p_.dead_band) {
            direction_ = error_pct_ > 0.0 ? 1 : -1;  // low: close the return, pressure up
            double pulse_ms = p_.speed * p_.pulse_ms_per_pct * e;
            if (e < p_.brake_point_pct()) pulse_ms *= p_.brake_factor;
            if (last_direction_ != 0 && direction_ != last_direction_)
                pulse_ms += p_.backlash * p_.backlash_ms;
            pulse_left_s_ = std::min(pulse_ms * 1e-3, p_.cycle_s);
            last_direction_ = direction_;
        }
    }
    cycle_left_s_ -= dt;
    if (pulse_left_s_ <= 0.5 * dt) return 0.0;
    pulse_left_s_ -= dt;
    return direction_ * p_.u_max_v;
}

ControllerTelemetry ValveCal::telemetry() const {
    return {model::angle_of_pressure(p_.design, y_pa_),
            model::angle_of_pressure(p_.design, setpoint_pa_), error_pct_};
}

}  // namespace sprayd::control
