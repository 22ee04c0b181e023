// The commissioning sequence on the simulated sprayer, through the same supervisor as the
// daemon's loop (pressure mode, every nozzle open): what the tests and `spraybench calibrate` run.
#pragma once

#include "calibrate/identify.hpp"
#include "calibrate/params.hpp"
#include "calibrate/sequence.hpp"
#include "control/supervisor.hpp"
#include "model/plant_params.hpp"

namespace sprayd::calibrate {

struct SimRun {
    RunState state = RunState::idle;
    AbortReason reason = AbortReason::none;
    Phase phase = Phase::idle;  // where it ended
    Result result;       // fitted where the run was done
    double start_bar = 0.0;
    double min_bar = 0.0, max_bar = 0.0;  // the measured pressure's extremes during the run
    // The drives, each with the window's mean pressure at its start and the extreme one
    // (the lowest for an opening drive, the highest for a closing one) up to the next drive.
    struct Drive {
        Move move;
        double start_bar = 0.0, extreme_bar = 0.0;
    };
    std::vector<Drive> drives;
};

/// Starts the plant at rest at `start_bar` and runs the sequence to its end.
SimRun run_on_sim(const model::PlantParams& plant, const CalibrateParams& p,
                  const model::ReducedParams& design, double start_bar = 2.0,
                  const control::SafetyParams& safety = {});

}  // namespace sprayd::calibrate
