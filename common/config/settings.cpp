#include "config/settings.hpp"

namespace sprayd::config {

void read_model_settings(TableReader& root, ModelSettings& s) {
    auto plant = root.table("plant");
    model::read_plant_params(plant, s.plant);

    auto design = root.table("design");
    model::read_reduced_params(design, s.controllers.paper_smc.design);

    auto ctl = root.table("controller");
    std::string name = s.controller;
    std::vector<std::string_view> names = control::controller_names();
    ctl.text("name", name);
    bool known = false;
    std::string list;
    for (auto n : names) {
        known = known || n == name;
        list += (list.empty() ? "\"" : ", \"") + std::string(n) + "\"";
    }
    if (!known)
        ctl.problem("name", "is \"" + name + "\"; must be one of " + list);
    else
        s.controller = name;
    auto smc = ctl.table("paper-smc");
    control::read_paper_smc_params(smc, s.controllers.paper_smc);
    auto tuned = ctl.table("paper-smc-tuned");
    control::read_paper_smc_params(tuned, s.controllers.paper_smc_tuned);
    auto pid = ctl.table("pid");
    control::read_pid_params(pid, s.controllers.pid);
    auto valvecal = ctl.table("valvecal");
    control::read_valvecal_params(valvecal, s.controllers.valvecal);
    auto own = ctl.table("sprayd");
    control::read_sprayd_params(own, s.controllers.sprayd);
    ctl.finish();
    // One [design] for all.
    const model::ReducedParams& shared = s.controllers.paper_smc.design;
    s.controllers.paper_smc_tuned.design = shared;
    s.controllers.pid.design = shared;
    s.controllers.valvecal.design = shared;
    s.controllers.sprayd.design = shared;
}

ModelSettings load_model_settings(const std::string& file) {
    const toml::table doc = parse_file(file);
    std::vector<Problem> problems;
    ModelSettings s;
    TableReader root(&doc, "", problems);
    read_model_settings(root, s);
    throw_if_any(problems, file);
    return s;
}

}  // namespace sprayd::config
