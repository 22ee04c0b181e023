// `sprayctl export --job ID --format geojson [-o FILE] --db FILE`: a job's as-applied map
// (docs/RECORD.md), read straight from the history file.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace sprayd::tui {

struct JobExportOptions {
    std::optional<std::int64_t> job;
};

/// --job on the export command, which then needs no --table.
void add_job_export_option(CLI::App* export_cmd, CLI::Option* table, JobExportOptions& opt);

/// 0 written, 1 failed (a message on stderr); throws Usage for options that cannot work.
int run_job_export(const JobExportOptions& opt, const std::string& format, const std::string& db,
                   const std::string& output);

}  // namespace sprayd::tui
