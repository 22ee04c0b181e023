// `spraybench calibrate`: the commissioning sequence on the population's plants (the same draw
// as `spraybench control --scenario population`): each estimate against the plant's truth, and
// the population's steps with sprayd on the identified design against the Table II design
// (docs/BENCHMARKS.md, Calibration).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>

namespace sprayd::bench {

struct CalibrateBenchOptions {
    int plants = 20;
    std::int64_t seed = 1;
    int first = 0;          // plants first .. first+plants-1 of the draw
    bool control = true;    // also the steps with the identified design
    bool quick = false;     // the population's short holds
    bool open_stop = true;  // the angle reference
    bool json = false;
};

void add_calibrate_bench(CLI::App& app, CalibrateBenchOptions& opt);
int run_calibrate_bench(const CalibrateBenchOptions& opt);

}  // namespace sprayd::bench
