// `spraybench history`: the history writer's figures on a real SQLite file: the sustained
// insert rate for several batch sizes, the writer thread's CPU when fed at 100 Hz and 1 kHz the
// way the daemon feeds it, database bytes per hour, and the export of one hour at 100 Hz to CSV.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace sprayd::bench {

struct HistoryOptions {
    double hours = 1.0;        // of 100 Hz samples, for the size and export figures
    double realtime_s = 10.0;  // how long each real-time feed runs
    int insert_rows = 200000;  // rows per insert-rate measurement
    std::string dir;           // where the files go (default: a temporary directory)
    bool json = false;
};

void add_history_command(CLI::App& app, HistoryOptions& opt);
int run_history(const HistoryOptions& opt);

}  // namespace sprayd::bench
