// `spraybench sim`: one run on the evaluation (or reduced) model, printed as CSV.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sprayd::bench {

struct SimOptions {
    std::string controller = "sprayd";
    std::string plant = "full";
    std::string step = "2:3";
    std::optional<double> hold_deg;
    std::optional<double> voltage_v;
    std::vector<std::string> pulses;  // V:MS each, in order
    std::optional<double> initial_deg;
    std::optional<double> E, a, hhat;
    double duration_s = 3.0;
    int every_ms = 1;
    int nozzles = -1;
    bool csv_only = false;
    std::string config;
};

void add_sim_command(CLI::App& app, SimOptions& opt);
int run_sim(const SimOptions& opt);

}  // namespace sprayd::bench
