// Steps of the set-point for the controller tests: each run from rest on a fresh plant, 3 s with
// the set-point changing at 0.5 s; the controller keeps what it learnt across its resets, as in
// the daemon.
#pragma once

#include <initializer_list>
#include <utility>

#include "control/sprayd_controller.hpp"
#include "model/evaluation_model.hpp"
#include "sim/closed_loop.hpp"

namespace sprayd::test {

inline void run_steps(control::SpraydController& c, const model::PlantParams& pp,
                      std::initializer_list<std::pair<double, double>> steps_bar, int rounds = 1) {
    for (int k = 0; k < rounds; ++k) {
        for (auto [a, b] : steps_bar) {
            model::EvaluationModel plant{pp};
            plant.reset_steady(plant.steady_angle_deg(a * 1e5));
            c.reset(plant.measured_pressure_pa());
            sim::Profile prof;
            prof.duration_s = 3.0;
            prof.setpoint_pa = [=](double t) { return (t < 0.5 ? a : b) * 1e5; };
            sim::run(plant, &c, prof, [](const sim::Sample&) {});
        }
    }
}

}  // namespace sprayd::test
