// Runs a plant and a controller (or an open-loop voltage) together at the control period, the
// way the daemon's loop does: read the measurement, update, hold the voltage for one period.
#pragma once

#include <functional>

#include "control/controller.hpp"
#include "model/plant.hpp"

namespace sprayd::sim {

struct Sample {
    double t_s;
    double setpoint_pa;
    // All at the start of the period:
    double pressure_pa;  // what the controller read
    double valve_deg;    // the valve angle
    double voltage_v;    // the voltage then held over the period
};

struct Profile {
    double dt_s = 0.001;
    double duration_s = 1.0;
    /// The set-point at time t (closed loop).
    std::function<double(double t_s)> setpoint_pa = [](double) { return 2.0e5; };
    /// The voltage at time t when there is no controller (open loop).
    std::function<double(double t_s)> voltage_v = [](double) { return 0.0; };
};

/// Steps `plant` for `profile.duration_s`; `controller` may be null (open loop). Calls
/// `on_sample` once per period.
void run(model::Plant& plant, control::Controller* controller, const Profile& profile,
         const std::function<void(const Sample&)>& on_sample);

}  // namespace sprayd::sim
