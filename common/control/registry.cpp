#include "control/registry.hpp"

#include <stdexcept>

#include "control/oracle.hpp"

namespace sprayd::control {

PaperSmcParams tuned_paper_smc_params() {
    PaperSmcParams p;
    p.E = 1.6;        // 1 / (e 0.23 s) = 1.5995 1/s: fastest_decay_gain(0.23)
    p.hhat_s = 0.23;  // h-hat = h_max: the observer compares like with like (section IV)
    return p;
}

std::vector<std::string_view> controller_names() {
    return {"sprayd", "paper-smc", "paper-smc-tuned", "pid", "valvecal"};
}

std::vector<std::string_view> benchmark_controller_names() {
    return {"paper-smc", "paper-smc-tuned", "pid", "valvecal", "sprayd", "oracle"};
}

std::unique_ptr<Controller> make_controller(std::string_view name, const ControllerSettings& s,
                                            double dt_s) {
    if (name == "sprayd") return std::make_unique<SpraydController>(s.sprayd, dt_s);
    if (name == "paper-smc") return std::make_unique<PaperSmc>(s.paper_smc, dt_s, "paper-smc");
    if (name == "paper-smc-tuned")
        return std::make_unique<PaperSmc>(s.paper_smc_tuned, dt_s, "paper-smc-tuned", false);
    if (name == "pid") return std::make_unique<Pid>(s.pid, dt_s);
    if (name == "valvecal") return std::make_unique<ValveCal>(s.valvecal, dt_s);
    if (name == "oracle") {
        if (s.oracle_plant == nullptr)
            throw std::invalid_argument(
                "the oracle controller reads the simulated plant itself: only spraybench can "
                "build it; pick one of the selectable controllers");
        return std::make_unique<Oracle>(*s.oracle_plant, s.sprayd.u_max_v, dt_s);
    }
    std::string allowed;
    for (auto n : controller_names())
        allowed += (allowed.empty() ? "" : ", ") + std::string(n);
    throw std::invalid_argument("unknown controller \"" + std::string(name) +
                                "\"; known controllers: " + allowed);
}

}  // namespace sprayd::control
