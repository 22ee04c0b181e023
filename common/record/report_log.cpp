#include "record/report_log.hpp"

namespace sprayd::record {

namespace {
std::optional<std::string> opt_text(const history::Stmt& st, int c) {
    if (st.type(c) == SQLITE_NULL) return std::nullopt;
    return std::string(st.text(c));
}
}  // namespace

std::int64_t job_end_ms(const JobData& job) {
    if (job.stopped_ms) return *job.stopped_ms;
    if (!job.positions.empty()) return job.positions.back().t_ms;
    return job.started_ms;
}

JobLog load_job_log(history::Db& db, const JobData& job, std::size_t max_events) {
    JobLog out;
    const std::int64_t from = job.started_ms, to = job_end_ms(job);
    history::Stmt al(db,
                     "SELECT code, message, raised_ms, cleared_ms, cleared_by FROM alarms WHERE "
                     "raised_ms <= ?2 AND (cleared_ms IS NULL OR cleared_ms >= ?1) ORDER BY "
                     "raised_ms, id");
    al.bind(1, from).bind(2, to);
    while (al.step()) {
        JobAlarm a;
        a.code = std::string(al.text(0));
        a.message = std::string(al.text(1));
        a.raised_ms = al.int64(2);
        if (al.type(3) != SQLITE_NULL) a.cleared_ms = al.int64(3);
        a.cleared_by = opt_text(al, 4);
        out.alarms.push_back(std::move(a));
    }
    history::Stmt ev(db,
                     "SELECT t_ms, kind, actor, old, new, note FROM events WHERE t_ms >= ?1 AND "
                     "t_ms <= ?2 ORDER BY t_ms, id");
    ev.bind(1, from).bind(2, to);
    while (ev.step()) {
        if (out.events.size() >= max_events) {
            ++out.events_left_off;
            continue;
        }
        JobEvent e;
        e.t_ms = ev.int64(0);
        e.kind = std::string(ev.text(1));
        e.actor = std::string(ev.text(2));
        e.old_value = opt_text(ev, 3);
        e.new_value = opt_text(ev, 4);
        e.note = opt_text(ev, 5);
        out.events.push_back(std::move(e));
    }
    return out;
}

}  // namespace sprayd::record
