// The control-quality benchmark (SPEC.md section 10): every controller on the evaluation model
// (ripple, both delays, dead zone), through the same supervisor as the daemon, on four
// scenarios:
//
//   step      the set-point 2 -> 3 -> 2 bar (the paper's Fig. 2);
//   sections  a 6-section boom at 3 bar, sections switching off and on in patterns;
//   field     rate mode over a field run: 0 -> 12 km/h, a slow-down, section switches, a
//             headland turn with the boom closed;
//   robust    `step` on a grid of plants: K_m x0.7/1/1.3, dead zone x0.7/1/1.3, each direction's
//             delay 0.10/0.15/0.20/0.25 s.
//
// The figures are computed from the recorded run, so every controller is measured the same way;
// docs/CONTROL.md and docs/BENCHMARKS.md define each one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "control/registry.hpp"
#include "model/plant_params.hpp"

namespace sprayd::sim {

struct BenchmarkOptions {
    bool quick = false;        // shorter holds, a shorter field and a coarse grid (the test suite)
    std::int64_t seed = 1;     // sensor noise: the same for every controller
    model::PlantParams plant;  // the nominal plant
    control::ControllerSettings controllers;
};

/// A scenario's own figure; nullopt where it is "never" (a settle time that did not happen).
struct NamedMetric {
    std::string name;
    std::optional<double> value;
};

struct BenchmarkResult {
    std::string controller;
    // Worst over the scenario's events (set-point steps, section switches): nullopt if any did
    // not settle within +-2 % (50 ms mean) before the next event.
    std::optional<double> settle_s;
    double overshoot_pct = 0.0;           // steps: % of the step; switches: % of the set-point
    double steady_state_error_pct = 0.0;  // the largest |mean error| at the end of a hold, signed
    double reversals_per_s = 0.0;         // motor reversals per second at steady state
    double iae_bar_s = 0.0;               // integral of |50 ms mean - set-point| while regulating
    std::vector<NamedMetric> extra;       // the scenario's own figures, in table order
};

/// One period of a run, for plots.
struct TracePoint {
    double t_s;
    double setpoint_bar;
    double pressure_bar;  // measured
    double valve_deg;
    double voltage_v;
    int nozzles_open;
    double speed_kmh;
    double rate_lha;  // what the nozzles put on the ground (0 with the boom closed)
};

std::vector<std::string_view> control_scenario_names();

/// Runs `scenario` with `controller` (a name from control::benchmark_controller_names()).
/// `trace`, when given, receives every `trace_every` -th period (not for `robust`). Throws
/// std::invalid_argument for an unknown scenario or controller.
BenchmarkResult run_control_scenario(std::string_view scenario, std::string_view controller,
                                     const BenchmarkOptions& options,
                                     std::vector<TracePoint>* trace = nullptr, int trace_every = 1);

/// The delay pairs and scale factors of the robust grid, as the benchmark runs them.
struct RobustPoint {
    double km_scale;
    double deadzone_scale;
    double delay_closing_s;
    double delay_opening_s;
};
std::vector<RobustPoint> robust_grid(bool quick);

/// `step` on one plant of the robust grid (the controllers keep the nominal design).
BenchmarkResult run_robust_point(const RobustPoint& point, std::string_view controller,
                                 const BenchmarkOptions& options);

}  // namespace sprayd::sim
