// sprayctl calibrate: runs the commissioning sequence in sprayd and shows it
// (docs/CALIBRATE.md).
#pragma once

#include <CLI/CLI.hpp>

namespace sprayd::tui {

struct CalibrateOptions {
    bool dry_run = false;
    bool yes = false;  // keep the result without asking
    bool show = false;
    bool forget = false;
    bool discard = false;
};

void add_calibrate_command(CLI::App& app, CalibrateOptions& opt);
/// 0 done, 1 refused or aborted, 2 usage or no connection.
int run_calibrate(const CalibrateOptions& opt, const std::string& socket, bool json);

}  // namespace sprayd::tui
