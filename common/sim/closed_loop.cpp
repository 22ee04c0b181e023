#include "sim/closed_loop.hpp"

#include <cmath>

namespace sprayd::sim {

void run(model::Plant& plant, control::Controller* controller, const Profile& profile,
         const std::function<void(const Sample&)>& on_sample) {
    const auto steps = static_cast<long>(std::llround(profile.duration_s / profile.dt_s));
    const double t0 = plant.time_s();
    for (long k = 0; k < steps; ++k) {
        const double t = t0 + static_cast<double>(k) * profile.dt_s;
        const double sp = profile.setpoint_pa(t - t0);
        const double p = plant.measured_pressure_pa();
        double u = 0.0;
        if (controller != nullptr) {
            control::ControlInput in;
            in.dt_s = profile.dt_s;
            in.pressure_pa = p;
            in.setpoint_pa = sp;
            in.nozzles_open = plant.nozzles_open();
            in.nozzles_total = plant.nozzles_total();
            u = controller->update(in);
        } else {
            u = profile.voltage_v(t - t0);
        }
        on_sample({t - t0, sp, p, plant.valve_deg(), u});
        plant.step(u, profile.dt_s);
    }
}

}  // namespace sprayd::sim
