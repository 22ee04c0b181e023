// Every controller by name: adding one means a file pair and a line in registry.cpp.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "control/controller.hpp"
#include "control/paper_smc.hpp"
#include "control/sprayd_controller.hpp"

namespace sprayd::control {

/// Settings for every controller that can be built; each reads the part it needs.
struct ControllerSettings {
    PaperSmcParams paper_smc;
    SpraydParams sprayd;
};

/// The names make_controller() accepts, in the order they are listed to users.
std::vector<std::string_view> controller_names();

/// Builds a controller by name (allocates: call outside the real-time path). Throws
/// std::invalid_argument naming the allowed names for an unknown one.
std::unique_ptr<Controller> make_controller(std::string_view name, const ControllerSettings& s,
                                            double dt_s);

}  // namespace sprayd::control
