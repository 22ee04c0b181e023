// A PID on the pressure error, the baseline a user would reach for first, tuned the way the
// paper's section VIII tunes its PID: a stabilising proportional gain, Ziegler-Nichols from the
// ultimate gain and period of that loop, then tuning by hand. docs/CONTROL.md writes the
// procedure down with the numbers it gave; the defaults here are its result.
//
//   u = K_p (e + 1/T_i integral(e) - T_d d(y)/dt),   e = p_d - y   (bar)
//
// y is the pressure read through a moving mean over one pump-ripple period; the derivative acts
// on y (not on e, so a set-point step does not kick the valve) and is filtered by T_d / N. The
// integral stops while the output is saturated and would go further (anti-windup).
#pragma once

#include "config/toml_reader.hpp"
#include "control/controller.hpp"
#include "control/moving_mean.hpp"
#include "model/plant_params.hpp"

namespace sprayd::control {

struct PidParams {
    model::ReducedParams design;      // only for the telemetry's angle (the map (20))
    double kp_v_per_bar = 3.0;        // K_p (Ziegler-Nichols gave 4.8)
    double ti_s = 1.0;                // T_i; 0: no integral action (Z-N: 0.6)
    double td_s = 0.05;               // T_d; 0: no derivative action (Z-N: 0.15)
    double derivative_filter = 10.0;  // N: the derivative is filtered by T_d / N
    double window_s = 1.0 / 23.0;     // moving mean over one pump-ripple period
    double u_max_v = 14.0;
};

/// Reads `[controller.pid]`: kp_v_per_bar, ti_s, td_s, derivative_filter, window_s, u_max_v.
void read_pid_params(config::TableReader& t, PidParams& p);

class Pid final : public Controller {
  public:
    explicit Pid(const PidParams& p, double dt_s = 0.001);

    std::string_view name() const override { return "pid"; }
    /// The valve is at rest (u = 0): the integral starts at zero, which is that output.
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;

    const PidParams& params() const { return p_; }

  private:
    PidParams p_;
    double dt_s_;
    MovingMean mean_;
    double integral_bar_s_ = 0.0;
    double derivative_bar_s_ = 0.0;  // filtered dy/dt
    double y_last_bar_ = 0.0;
    double error_bar_ = 0.0;
    double y_bar_ = 0.0;
    double setpoint_bar_ = 0.0;
};

}  // namespace sprayd::control
