// sprayctl's history commands: export (through the daemon or straight from a database file),
// history (recent events and the pressure series) and job (start and stop a job).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "record_export.hpp"
#include "record_options.hpp"

namespace sprayd::tui {

struct HistoryOptions {
    std::string table, from, to, format = "csv", every, output, db;
    bool progress = false;
    double span_s = 600;
    int events = 20;
    std::vector<std::string> job_args;
    bool switch_jobs = false;  // job start --switch
    JobRecordOptions record;  // job start's record fields
    JobExportOptions record_export;  // export --job
};

/// Registers export, history and job.
void add_history_commands(CLI::App& app, HistoryOptions& opt);
/// Whether the parsed subcommand is one of them.
bool is_history_command(CLI::App& app);
/// Runs it: 0 done, 1 refused or failed, 2 usage or no connection. `socket` and `json` are
/// sprayctl's global options.
int run_history(CLI::App& app, const HistoryOptions& opt, const std::string& socket, bool json);

}  // namespace sprayd::tui
