// What happened during a job, for its report (docs/RECORD.md): the alarms that were up and
// the events (mode, setpoint, sections, ...) while it ran, from the job as loaded (JobData
// holds them, read from the history or sent by sprayd).
#pragma once

#include <cstdint>
#include <vector>

#include "record/job_data.hpp"

namespace sprayd::record {

struct JobLog {
    std::vector<JobAlarm> alarms;  // up at some time between the job's start and its end, by raising
    std::vector<JobEvent> events;  // between its start and its end, in time order
    std::size_t events_left_off = 0;
};

/// The job's end as far as the history knows: its stop, else its last position, else its start.
std::int64_t job_end_ms(const JobData& job);

/// The alarms and events of `job` in time order, at most `max_events` events (the rest counted).
JobLog job_log(const JobData& job, std::size_t max_events = 1000);

}  // namespace sprayd::record
