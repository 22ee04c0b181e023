// A job's data read through sprayd (the `job_export` request, docs/PROTOCOL.md): the record,
// the positions, the events and the alarms, rebuilt into the JobData that the history file
// gives, so that an export through the daemon is the same file as one with --db.
#pragma once

#include <cstdint>
#include <string>

#include "record/job_data.hpp"

namespace sprayd::tui {

/// Throws ConnectError when sprayd cannot be reached or goes quiet, std::runtime_error with
/// sprayd's message when it refuses (no such job, no history). `progress`: a line on stderr
/// once a second while the positions come.
record::JobData fetch_job(const std::string& socket, std::int64_t job_id, bool progress);

}  // namespace sprayd::tui
