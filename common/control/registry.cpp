#include "control/registry.hpp"

#include <stdexcept>

namespace sprayd::control {

std::vector<std::string_view> controller_names() {
    return {"sprayd", "paper-smc"};
}

std::unique_ptr<Controller> make_controller(std::string_view name, const ControllerSettings& s,
                                            double dt_s) {
    if (name == "sprayd") return std::make_unique<SpraydController>(s.sprayd, dt_s);
    if (name == "paper-smc") return std::make_unique<PaperSmc>(s.paper_smc, dt_s);
    std::string allowed;
    for (auto n : controller_names())
        allowed += (allowed.empty() ? "" : ", ") + std::string(n);
    throw std::invalid_argument("unknown controller \"" + std::string(name) +
                                "\"; known controllers: " + allowed);
}

}  // namespace sprayd::control
