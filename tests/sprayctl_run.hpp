// sprayctl run as a user runs it, against a test's daemon: the exit code and what it printed.
// The including test defines SPRAYD_BIN_DIR (the build's bin/ directory).
#pragma once

#include <string>
#include <vector>

#include "daemon_process.hpp"

namespace sprayd::test {

struct CliRun {
    int rc = -1;
    std::string out, err;
};

inline CliRun sprayctl(const DaemonProcess& d, std::vector<std::string> args) {
    std::vector<std::string> argv = {SPRAYD_BIN_DIR "/sprayctl", "--socket", d.socket()};
    argv.insert(argv.end(), args.begin(), args.end());
    CliRun r;
    r.rc = run_command(argv, &r.out, &r.err, d.dir());
    return r;
}

}  // namespace sprayd::test
