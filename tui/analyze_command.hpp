// `sprayctl analyze`: the stability analysis of the paper's controller, without a daemon.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>

namespace sprayd::tui {

struct AnalyzeOptions {
    double h_max_s = 0.2;
    double E = 7.0;
    std::optional<double> c0_v, c1_v, delta_max_v;
    bool json = false;
};

void add_analyze_command(CLI::App& app, AnalyzeOptions& opt);
/// The analysis as JSON (the keys of `--json`); throws std::invalid_argument on bad figures.
nlohmann::json analyze(const AnalyzeOptions& opt);
int run_analyze(const AnalyzeOptions& opt);

}  // namespace sprayd::tui
