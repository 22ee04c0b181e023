// A scenario for the simulated sprayer: a speed profile, section switches, parameter
// perturbations and faults over time (docs/SCENARIOS.md). Loaded once, queried from the
// real-time loop without allocating.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/plant_params.hpp"
#include "record/field_track.hpp"

namespace sprayd::sim {

enum class FaultKind : std::uint8_t {
    pressure_open,    // the transducer reads as an open circuit (far below 0 bar)
    pressure_short,   // ... as a short (far above its range)
    pressure_stuck,   // the reading freezes at its last value
    pressure_lost,    // no readings arrive
    nozzles_blocked,  // every nozzle clogs: the pressure rises towards the relief valve
    rt_stall,         // the control loop stops for the duration (tests the watchdog)
    speed_lost,       // the scenario's speed stops arriving (tests the speed fallback)
    gps_lost,         // the simulated receiver on the [track] has no fix
};

struct SpeedPoint {
    double t_s;
    double kmh;
};
struct SectionSwitch {
    double t_s;
    std::uint32_t mask;  // bit i = section i+1 open
};
struct Fault {
    double t_s;
    double duration_s;
    FaultKind kind;
};

struct Scenario {
    std::string name = "steady";
    double duration_s = 0.0;  // 0: no end; past the end the last values hold ...
    bool loop = false;        // ... or the scenario starts again
    std::vector<SpeedPoint> speed;
    std::vector<SectionSwitch> sections;
    std::vector<Fault> faults;
    model::PlantParams plant;  // with the scenario's overrides and perturbations applied
    std::optional<record::FieldTrack> track;  // [track]: the way the sprayer drives, if any

    /// Speed at scenario time t (linear between points; 0 when there are none).
    double speed_kmh(double t_s) const;
    /// Whether `kind` is active at time t.
    bool fault_active(FaultKind kind, double t_s) const;
    /// The time within the scenario (loops, or runs on past the end).
    double local_time(double t_s) const;
};

/// Loads a scenario file; its [plant] table overrides `base`. Section numbers above
/// `boom_sections` (the boom it runs on) are refused. Throws config::ConfigError.
Scenario load_scenario(const std::string& file, const model::PlantParams& base,
                       int boom_sections = 32);
/// Parses scenario text (tests).
Scenario parse_scenario(std::string_view text, const model::PlantParams& base,
                        std::string_view source = "<scenario>", int boom_sections = 32);

std::string_view fault_name(FaultKind k);

}  // namespace sprayd::sim
