// The control loop on the simulated sprayer (6 sections of 8 nozzles, 2 bar), stepped by hand
// or run in its thread without real-time priority: what the loop tests share.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "control/registry.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

namespace sprayd::test {

struct LoopRig {
    /// `controller` null: sprayd's own.
    explicit LoopRig(const sim::Scenario& scenario = {},
                     const speed::SelectorParams& speed = daemon::RtLoop::sim_speed(),
                     std::unique_ptr<control::Controller> controller = nullptr,
                     std::size_t event_queue = daemon::RtOptions{}.event_queue)
        : io(scenario, 6, 8, 2.0),
          sup(control::SafetyParams{}, control::RegulationParams{}, rate::NozzleRating{}) {
        std::vector<std::unique_ptr<control::Controller>> cs;
        cs.push_back(
            controller ? std::move(controller)
                       : control::make_controller("sprayd", control::ControllerSettings{}, 0.001));
        daemon::RtOptions o;
        o.realtime = false;
        o.event_queue = event_queue;
        loop = std::make_unique<daemon::RtLoop>(o, io, sup, std::move(cs), 0, speed);
    }
    daemon::SimPlantIo io;
    control::Supervisor sup;
    std::unique_ptr<daemon::RtLoop> loop;
};

}  // namespace sprayd::test
