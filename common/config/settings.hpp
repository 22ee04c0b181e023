// The parts of sprayd.toml that describe the sprayer and its controllers:
// [plant] (the evaluation model), [design] (the reduced constants the controllers are designed
// on, Table II) and [controller] (which controller, and each one's gains).
#pragma once

#include <string>

#include "control/registry.hpp"
#include "model/plant_params.hpp"

namespace sprayd::config {

struct ModelSettings {
    model::PlantParams plant;
    control::ControllerSettings controllers;  // controllers.paper_smc.design is [design]
    std::string controller = "sprayd";
};

/// Reads [plant], [design] and [controller] from `root` over `s`; problems go to the reader.
void read_model_settings(TableReader& root, ModelSettings& s);

/// Loads those tables from a file over the defaults (other top-level tables are left to their
/// own readers). Throws ConfigError listing every problem.
ModelSettings load_model_settings(const std::string& file);

}  // namespace sprayd::config
