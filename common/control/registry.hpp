// Every controller by name: adding one means a file pair and a line in registry.cpp. The daemon
// and spraybench build their controllers here, so both run the same objects.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "control/controller.hpp"
#include "control/paper_smc.hpp"
#include "control/pid.hpp"
#include "control/sprayd_controller.hpp"
#include "control/valvecal.hpp"

namespace sprayd::model {
class EvaluationModel;
}

namespace sprayd::control {

/// The paper's law tuned by its own delay analysis: E h_max = 1/e, the fastest decay of
/// e' = -E e(t - h) (24) for the 0.23 s delay (well inside Theorem 2's E < 6.83), and h-hat =
/// h_max, so that the observer (21) compares the measurement with the estimate as old as it.
PaperSmcParams tuned_paper_smc_params();

/// Settings for every controller that can be built; each reads the part it needs.
struct ControllerSettings {
    PaperSmcParams paper_smc;  // section VIII: E = 7, a = 10, h-hat = 0
    PaperSmcParams paper_smc_tuned = tuned_paper_smc_params();
    PidParams pid;
    ValveCalParams valvecal;
    SpraydParams sprayd;
    /// The plant the oracle knows; only a benchmark has one (null elsewhere).
    const model::EvaluationModel* oracle_plant = nullptr;
};

/// The controllers an operator can select (config [controller] name, socket set_controller),
/// in the order they are listed to users; sprayd's own first.
std::vector<std::string_view> controller_names();

/// Every controller the benchmark compares: the selectable ones and the oracle (the physical
/// limit, which needs the simulated plant), in the order of the benchmark's tables.
std::vector<std::string_view> benchmark_controller_names();

/// Builds a controller by name (allocates: call outside the real-time path). Throws
/// std::invalid_argument naming the allowed names for an unknown one, or saying why the oracle
/// cannot be built without a plant.
std::unique_ptr<Controller> make_controller(std::string_view name, const ControllerSettings& s,
                                            double dt_s);

}  // namespace sprayd::control
