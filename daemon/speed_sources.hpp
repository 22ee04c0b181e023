// The speed sources the configuration names, built in one place: a table with one line per
// speed::Source (daemon/speed_sources.cpp). A new source is a SpeedSource class and its line.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "daemon_config.hpp"
#include "speed_source.hpp"

namespace sprayd::daemon {

struct SpeedOptions {
    std::string replay_file;    // --speed-replay: a candump -l log, empty for none
    double replay_scale = 1.0;  // --speed-replay-rate: a factor of the log's timing; 0: "max"
};

/// "--speed-replay-rate": a factor from 0.1 to 1000, or "max" (0). nullopt for anything else.
std::optional<double> parse_replay_rate(const std::string& text);

/// With a log to replay, the replay source goes first in the order, its bounds scaled with the
/// replay's speed.
void put_replay_first(DaemonConfig& cfg, const SpeedOptions& o);

using SpeedSources = std::array<std::unique_ptr<SpeedSource>, speed::kSourceCount>;

/// Every source the configured order names that has a class (sim and fixed are the loop's
/// own). Throws config::ConfigError for a log that cannot be read; a CAN interface that cannot
/// be opened is logged and left out (the source counts as lost, the next one stands in).
SpeedSources make_speed_sources(const DaemonConfig& cfg, const SpeedOptions& o);

}  // namespace sprayd::daemon
