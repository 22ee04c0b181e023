// `spraybench rt`: system figures of the real daemon on the simulated sprayer: wake-up latency
// and missed periods at 1 kHz idle and with 64 watching clients, the daemon's CPU share, and
// the status round trip.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace sprayd::bench {

struct RtOptions {
    double duration_s = 10.0;
    int watchers = 64;
    double watch_hz = 50.0;
    int status_requests = 2000;
    bool no_rt = false;
    bool json = false;
    std::string sprayd;  // default: next to spraybench
    std::string config;
};

void add_rt_command(CLI::App& app, RtOptions& opt);
int run_rt(const RtOptions& opt, const char* argv0);

}  // namespace sprayd::bench
