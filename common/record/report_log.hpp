// What happened during a job, for its report (docs/RECORD.md): the alarms that were up and
// the events (mode, setpoint, sections, ...) while it ran, read from the history.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "history/sqlite.hpp"
#include "record/job_data.hpp"

namespace sprayd::record {

struct JobAlarm {
    std::string code, message;
    std::int64_t raised_ms = 0;
    std::optional<std::int64_t> cleared_ms;
    std::optional<std::string> cleared_by;
};

struct JobEvent {
    std::int64_t t_ms = 0;
    std::string kind, actor;
    std::optional<std::string> old_value, new_value, note;
};

struct JobLog {
    std::vector<JobAlarm> alarms;  // up at some time between the job's start and its end
    std::vector<JobEvent> events;  // between its start and its end, in time order
    std::size_t events_left_off = 0;
};

/// The job's end as far as the history knows: its stop, else its last position, else its start.
std::int64_t job_end_ms(const JobData& job);

/// The alarms and events of `job`, at most `max_events` events (the rest counted).
JobLog load_job_log(history::Db& db, const JobData& job, std::size_t max_events = 1000);

}  // namespace sprayd::record
