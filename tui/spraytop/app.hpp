// spraytop's loop: one thread, poll() on the terminal and the daemon's socket, a steady redraw,
// and a new connection every second while the daemon is away.
#pragma once

#include <string>

#include "units.hpp"

namespace sprayd::spraytop {

struct Options {
    std::string socket;
    UnitSystem units = UnitSystem::metric;
    bool monochrome = false;
};

/// Runs until the operator quits; returns the exit status.
int run(const Options& options);

}  // namespace sprayd::spraytop
