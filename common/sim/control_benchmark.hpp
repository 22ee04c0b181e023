// The control-quality benchmark (docs/BENCHMARKS.md, docs/CONTROL.md): every controller on
// the evaluation model (ripple, both delays, dead zone), through the same supervisor as the daemon,
// on four scenarios:
//
//   step      the set-point 2 -> 3 -> 2 bar (the paper's Fig. 2);
//   sections  a 6-section boom at 3 bar, sections switching off and on in patterns;
//   field     rate mode over a field run: 0 -> 12 km/h, a slow-down, section switches, a
//             headland turn with the boom closed;
//   robust    `step` on a grid of plants: K_m x0.7/1/1.3, dead zone x0.7/1/1.3, each direction's
//             delay 0.10/0.15/0.20/0.25 s;
//   population  N plants drawn at random over the range of real sprayers (valve, mount, pump,
//             nozzles, transducer), each with six steps, four ramps and the field run, judged
//             against the oracle on the same plant (run only when asked for: it takes minutes).
//
// The figures are computed from the recorded run, so every controller is measured the same way;
// docs/CONTROL.md and docs/BENCHMARKS.md define each one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "control/registry.hpp"
#include "model/plant_params.hpp"

namespace sprayd::sim {

struct BenchmarkOptions {
    bool quick = false;        // shorter holds, a shorter field and a coarse grid (the test suite)
    std::int64_t seed = 1;     // sensor noise (population: also the plants), same for everyone
    model::PlantParams plant;  // the nominal plant
    control::ControllerSettings controllers;
    int plants = 100;     // population: how many plants
    int only_plant = -1;  // population: plant I of the draw alone (-1: plants 0 .. plants-1)
    int jobs = 0;         // population: worker threads (0: one per core)
    int trace_every = 0;  // population: > 0 keeps every N-th period of each run (for plots)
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

/// Every scenario; `spraybench control` without --scenario runs the first four (not population).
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

/// One plant of the population: every factor drawn independently and uniformly from its range,
/// applied to the nominal plant (`population_params`). The controllers keep their design.
struct PopulationPlant {
    int index = 0;
    double km_scale = 1.0;          // K_m x0.5-2 (16), through C, the viscous friction
    double coulomb_scale = 1.0;     // F_c x0.5-2: the running dead zone c0 = F_c R/Bl (17)
    double stiction_ratio = 1.0;    // F_s = x1-2 F_c: the breakaway c1 = F_s R/Bl (17)
    double delay_closing_s = 0.23;  // the mount's delay each way, 0.08-0.32 s (5)
    double delay_opening_s = 0.15;
    double gas_volume_l = 0.7;  // the accumulator, 0.2-2 L (8)
    // 450-1000 rpm: the ripple's base harmonic at twice the rotation (12). The mean flow K_p is
    // kept: a pump of the same rated flow on a 540 or a 1000 rpm PTO, or an engine slowed down.
    double pump_rpm = 690.0;
    // Every nozzle's q_ref x0.5-1.5 (13); the field run's target rate scales with it, so that the
    // nozzles are sized for the job (the same pressures as on the nominal plant).
    double nozzle_flow_scale = 1.0;
    int sections_open = 6;     // 1-6 of the 6 sections: 8 to all 48 nozzles in the steps and ramps
    double noise_scale = 1.0;  // the transducer's noise x1-5
    std::int64_t noise_seed = 1;
};

/// Cold and warm runs. Cold: each run from a fresh controller (its first move is on an unknown
/// valve). Warm: each run from a fresh controller that has first run a fixed warm-up on the
/// same plant (docs/BENCHMARKS.md), as the daemon keeps one controller on its valve all day.
/// Only a controller that keeps something it learnt through reset() runs warm ("sprayd-warm");
/// for the others a warm run is the cold run.
inline constexpr std::string_view kWarmSuffix = "-warm";
bool learns_across_runs(std::string_view controller);
std::string warm_name(std::string_view controller);
bool is_warm_name(std::string_view name);
std::string_view base_of_warm_name(std::string_view name);

/// Plants 0 .. n-1 for `seed`; plant i depends only on (seed, i).
std::vector<PopulationPlant> population_plants(int n, std::int64_t seed);
model::PlantParams population_params(const PopulationPlant& plant,
                                     const model::PlantParams& nominal);

/// The population's cells, in order: steps (from, to bar) and ramps (from, to bar, bar/s).
struct PopulationStep {
    double from_bar, to_bar;
};
struct PopulationRamp {
    double from_bar, to_bar, bar_per_s;
};
std::vector<PopulationStep> population_steps();
std::vector<PopulationRamp> population_ramps();

/// One controller on one plant.
struct PopulationRun {
    std::string controller;
    std::vector<std::optional<double>> settle_s;            // per step; nullopt: never settled
    std::vector<double> overshoot_pct;                      // per step
    std::vector<std::optional<double>> step_error_pct;      // per step, 10 s after it (stuck)
    std::vector<double> ramp_error_pct;                     // per ramp: tracking error on the way
    std::vector<std::optional<double>> ramp_end_error_pct;  // per ramp, 10 s after its end
    double reversals = 0.0;          // motor reversals where nothing has changed for 2 s ...
    double quiet_s = 0.0;            // ... over this much time (steps, ramps, field)
    double iae_bar_s = 0.0;          // steps and ramps
    double area_within_5_pct = 0.0;  // the field run
    double area_within_10_pct = 0.0;
    int overpressure_runs = 0;       // steps and ramps whose boom passed the supervisor's
                                     // overpressure limit for its debounce time
    bool field_overpressure = false; // the field run's did (a section closing at a high rate)
    /// With BenchmarkOptions::trace_every: each run by name (step_2-3, ramp_4-1.5_1bar_s, field).
    std::vector<std::pair<std::string, std::vector<TracePoint>>> traces;
};

/// Every controller (and the oracle, always: it is the yardstick) on every plant.
struct PopulationDetail {
    std::vector<PopulationPlant> plants;
    std::vector<std::string> controllers;          // the order of runs[p]; the oracle last
    std::vector<std::vector<PopulationRun>> runs;  // [plant][controller]
};

/// Runs the population on `options.jobs` threads (results do not depend on them) and sums it up
/// per controller (in the order given; the oracle only if asked for). `detail`, when given,
/// receives every run.
std::vector<BenchmarkResult> run_population(const std::vector<std::string>& controllers,
                                            const BenchmarkOptions& options,
                                            PopulationDetail* detail = nullptr);

/// The summary of runs already made (`detail`), per controller of `controllers`.
std::vector<BenchmarkResult> summarize_population(const PopulationDetail& detail,
                                                  const std::vector<std::string>& controllers);

}  // namespace sprayd::sim
