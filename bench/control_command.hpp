// `spraybench control`: the control-quality benchmark (docs/BENCHMARKS.md, docs/CONTROL.md),
// every controller on the same scenarios with the same seed, as a markdown table or JSON.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace sprayd::bench {

struct ControlOptions {
    std::vector<std::string> scenarios;    // empty: all
    std::vector<std::string> controllers;  // empty: all
    std::int64_t seed = 1;
    bool quick = false;
    bool json = false;
    bool detail = false;
    std::string trace_dir;
    std::string config;
    int plants = 100;  // population
    int plant = -1;    // population: one plant of the draw alone
    int jobs = 0;  // population: threads, 0 = one per core  // a sprayd.toml: the true plant from
                   // [plant], the design and gains
};

void add_control_command(CLI::App& app, ControlOptions& opt);
int run_control(const ControlOptions& opt);

}  // namespace sprayd::bench
