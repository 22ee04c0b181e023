// A job's data for `sprayctl export --job` through the daemon (docs/PROTOCOL.md, job_export):
// its record, then its positions, the events and the alarms during it, a bounded piece at a
// time, each piece read in a read transaction of its own (none is held while the client takes
// its time), the next going on after the last row sent. Used on the export service's thread.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "history/sqlite.hpp"
#include "record/job_data.hpp"

namespace sprayd::daemon {

class JobExport {
  public:
    /// Reads the job's record; throws std::runtime_error saying there is no such job.
    JobExport(history::Db& db, std::int64_t job_id);

    /// The reply: the job's record and how many positions it has so far (for progress).
    nlohmann::json header(history::Db& db, const nlohmann::json& id) const;
    /// The next piece as one line (a `job_rows` message), or the `export_end` line after the
    /// last; empty when a part ended without rows (call again).
    std::string next_chunk(history::Db& db, const nlohmann::json& id);
    bool done() const { return part_ == Part::done; }

  private:
    enum class Part { positions, events, alarms, done };
    record::JobData job_;  // the record; each piece's rows, only while it is sent
    Part part_ = Part::positions;
    std::int64_t after_ = record::kFromStart;  // the last row sent: a time, or a row id
    std::int64_t positions_ = 0, events_ = 0, alarms_ = 0;
};

}  // namespace sprayd::daemon
