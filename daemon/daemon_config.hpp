// Everything sprayd.toml configures, read and checked in one place.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/params.hpp"
#include "can/plant_frames.hpp"
#include "can_speed_source.hpp"
#include "config/settings.hpp"
#include "control/supervisor.hpp"
#include "gpsd_speed_source.hpp"
#include "rate/rate.hpp"
#include "speed/selector.hpp"

namespace sprayd::daemon {

using CanIoConfig = can::PlantFrameLayout;

struct BoomConfig {
    int sections = 6;
    int nozzles_per_section = 8;
    // The coverage's geometry (docs/RECORD.md): each section's width, left to right (empty:
    // nozzles_per_section x nozzle spacing each), and the GNSS antenna from the boom's centre.
    std::vector<double> section_widths_m;
    double antenna_forward_m = 0.0, antenna_right_m = 0.0;
    rate::NozzleRating nozzle;  // flow at pressure, exponent, spacing
};

struct GainLimits {
    double h_max_s = 0.23;     // the largest delay the gains must be stable for
    double delta_max_v = 0.0;  // dead-zone uncertainty for Theorem 4 (0: Theorem 2 only)
};

/// The daemon's model defaults: the paper's section VIII values, but paper-smc's E, whose 7 is
/// beyond Theorem 2's bound for the 0.23 s delay: 1.6 (E h_max = 1/e), as the defaults file
/// (/usr/share/sprayd/sprayd.toml) says. A site that only names the controller gets a stable one.
config::ModelSettings daemon_model_defaults();

struct DaemonConfig {
    config::ModelSettings model = daemon_model_defaults();
    std::string socket = "/run/sprayd/sprayd.sock";
    std::string database = "/var/lib/sprayd/history.db";
    struct History {
        bool enabled = true;
        double sample_hz = 100.0;
        double commit_interval_s = 0.5;
        double samples_days = 7.0;
        double seconds_days = 90.0;
        double minutes_days = 3650.0;
        double max_backlog_s = 600.0;
        double position_hz = 5.0;  // positions kept while a job runs
    } history;
    std::string position_source = "auto";  // [position] source: auto, gpsd, none
    std::string control_group = "sprayd";
    int rt_priority = 80;
    bool lock_memory = true;
    double period_s = 0.001;
    std::string backend = "sim";
    std::string scenario;  // file, for the sim backend
    double initial_setpoint_bar = 2.0;
    double initial_rate_lha = 200.0;
    CanIoConfig can;
    double can_wait_s = 30.0;  // how long start-up waits for the CAN interface to appear
    BoomConfig boom;
    control::SafetyParams safety;
    control::RegulationParams regulation;
    GainLimits gains;
    speed::SelectorParams speed{{{speed::Source::sim, 0.5}, {speed::Source::fixed, 1e9}}, 5.0};
    CanSpeedConfig speed_can;
    GpsdConfig speed_gpsd;
    double status_period_s = 1.0;        // STATUS= to systemd
    double slow_client_timeout_s = 5.0;  // a client that reads no telemetry this long is dropped
    calibrate::CalibrateParams calibrate;  // [calibrate]: the commissioning sequence's limits
    // [design] as configured, where a stored calibration replaced it at start-up
    // (daemon/calibration.cpp): what a calibration applied later builds on.
    std::optional<model::ReducedParams> design_configured;
};

/// The bound E must stay below for the configured delay (and dead-zone uncertainty), a
/// sentence saying which theorem gives it, and the design whose dead zone (c0, c1) it used.
struct GainBound {
    double e_max;
    std::string why;
    std::string design;  // "[design]", or the calibration the controllers run on
};
/// On the design the controllers run on: `design`, named `design_name` ("[design]", or
/// "calibration of <when>").
GainBound gain_bound(const DaemonConfig& c, const model::ReducedParams& design,
                     const std::string& design_name);
/// On the configuration's design: [design], or the stored calibration that replaced it at
/// start-up (design_configured is then set).
GainBound gain_bound(const DaemonConfig& c);

/// Reads every table of sprayd.toml over the defaults. Throws config::ConfigError listing every
/// problem (unknown keys included).
DaemonConfig load_daemon_config(const std::string& file);
/// Why `file` cannot be read as the configuration (missing, a directory, not readable), with
/// what to do; nothing when it can.
std::optional<std::string> config_file_problem(const std::string& file);
DaemonConfig parse_daemon_config(std::string_view text, std::string_view source);

/// Why `path` cannot be the control socket (too long for a Unix socket address), or nullopt.
std::optional<std::string> socket_path_problem(const std::string& path);

/// Checks what the command line set over the file (the socket path). Throws config::ConfigError.
void check_overrides(const DaemonConfig& c);

/// Applies systemd's RUNTIME_DIRECTORY / STATE_DIRECTORY to the default paths.
void apply_environment_defaults(DaemonConfig& c);

}  // namespace sprayd::daemon
