#include "record/report_log.hpp"

#include <algorithm>

namespace sprayd::record {

std::int64_t job_end_ms(const JobData& job) {
    if (job.stopped_ms) return *job.stopped_ms;
    if (!job.positions.empty()) return job.positions.back().t_ms;
    return job.started_ms;
}

JobLog job_log(const JobData& job, std::size_t max_events) {
    JobLog out;
    out.alarms = job.alarms;
    std::stable_sort(out.alarms.begin(), out.alarms.end(), [](const JobAlarm& a, const JobAlarm& b) {
        return a.raised_ms != b.raised_ms ? a.raised_ms < b.raised_ms : a.id < b.id;
    });
    out.events = job.events;
    std::stable_sort(out.events.begin(), out.events.end(), [](const JobEvent& a, const JobEvent& b) {
        return a.t_ms != b.t_ms ? a.t_ms < b.t_ms : a.id < b.id;
    });
    if (out.events.size() > max_events) {
        out.events_left_off = out.events.size() - max_events;
        out.events.resize(max_events);
    }
    return out;
}

}  // namespace sprayd::record
