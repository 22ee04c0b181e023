// A job as the history holds it, read back for its exports (docs/RECORD.md): the record
// fields, the products, the positions in time order, and the events and alarms during the job.
// Read whole (sprayctl --db) or in bounded pieces (the daemon's job export, one piece per
// read transaction).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "history/job_record.hpp"
#include "history/sqlite.hpp"
#include "record/boom_geometry.hpp"

namespace sprayd::record {

/// One row of `events` during the job.
struct JobEvent {
    std::int64_t id = 0, t_ms = 0;
    std::string kind, actor;
    std::optional<std::string> old_value, new_value, note;
    bool operator==(const JobEvent&) const = default;
};

/// One row of `alarms` active during the job (raised before its end, not cleared before its
/// start).
struct JobAlarm {
    std::int64_t id = 0;
    std::string code;
    std::int64_t raised_ms = 0;
    std::optional<std::int64_t> cleared_ms;
    std::optional<std::string> cleared_by;
    std::string message;
    bool operator==(const JobAlarm&) const = default;
};

struct JobData {
    std::int64_t id = 0;
    history::JobRecord record;
    std::int64_t started_ms = 0;
    std::optional<std::int64_t> stopped_ms;
    double area_ha = 0.0, volume_l = 0.0;
    std::optional<double> overlap_ha, gaps_ha;
    BoomGeometry boom;  // as the job was sprayed (the stored record), else the default
    std::vector<history::PositionRow> positions;
    std::vector<JobEvent> events;  // by id
    std::vector<JobAlarm> alarms;  // by id
};

/// Reads job `id` whole; throws std::runtime_error naming the job when there is no such job.
JobData load_job(history::Db& db, std::int64_t id);

/// The job's record, products and boom, without positions, events or alarms; throws as
/// load_job().
JobData load_job_record(history::Db& db, std::int64_t id);

constexpr std::int64_t kFromStart = std::numeric_limits<std::int64_t>::min();
constexpr std::size_t kAll = std::numeric_limits<std::size_t>::max();

/// Appends at most `limit` of the job's positions after time `after_t_ms` (the last one read)
/// to `job.positions`; returns how many.
std::size_t read_positions(history::Db& db, JobData& job, std::int64_t after_t_ms,
                           std::size_t limit);
/// The same for the events during the job, after row id `after_id`.
std::size_t read_events(history::Db& db, JobData& job, std::int64_t after_id, std::size_t limit);
/// The same for the alarms active during the job, after row id `after_id`.
std::size_t read_alarms(history::Db& db, JobData& job, std::int64_t after_id, std::size_t limit);

/// The boom of a job's stored record (`jobs.boom`, JSON); the default boom without one.
BoomGeometry boom_from_record(const std::optional<std::string>& text);

}  // namespace sprayd::record
