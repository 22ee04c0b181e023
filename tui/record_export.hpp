// `sprayctl export --job ID --format geojson [-o FILE] [--db FILE]`: a job's as-applied map
// (docs/RECORD.md), through sprayd or read straight from the history file. Both read the same
// JobData and call the same writer, so that both give the same bytes.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "record/job_data.hpp"

namespace sprayd::tui {

struct JobExportOptions {
    std::optional<std::int64_t> job;
};

/// --job on the export command, which then needs no --table.
void add_job_export_option(CLI::App* export_cmd, CLI::Option* table, JobExportOptions& opt);

/// Writes `job` in `format` to `output` ("" or "-": standard output); a line on stderr says
/// what was written. Throws Usage for a format that is not a job's.
void write_job(const record::JobData& job, const std::string& format, const std::string& output);

/// 0 written, 1 failed (a message on stderr); throws Usage for options that cannot work and
/// ConnectError when sprayd cannot be reached. Without `db`, through sprayd at `socket`.
int run_job_export(const JobExportOptions& opt, const std::string& format, const std::string& db,
                   const std::string& output, const std::string& socket, bool progress);

}  // namespace sprayd::tui
