// sprayctl's commands that talk to the daemon.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace sprayd::tui {

struct ControlOptions {
    std::string socket;
    bool json = false;
    double hz = 10.0;
    long count = 0;
    std::vector<std::string> args;  // the words after the command
    bool force = false;
    double wait_s = 10.0;  // wait --timeout
};

/// Registers wait, status, watch, set, mode, gains, section, jog, nudge, controller.
void add_control_commands(CLI::App& app, ControlOptions& opt);
/// Runs the parsed one. 0 done, 1 refused by the daemon, 2 usage or no connection.
int run_control(CLI::App& app, const ControlOptions& opt);

}  // namespace sprayd::tui
