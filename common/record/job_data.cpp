#include "record/job_data.hpp"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace sprayd::record {

namespace {
std::optional<std::string> opt_text(const history::Stmt& st, int c) {
    if (st.type(c) == SQLITE_NULL) return std::nullopt;
    return std::string(st.text(c));
}
std::optional<double> opt_real(const history::Stmt& st, int c) {
    if (st.type(c) == SQLITE_NULL) return std::nullopt;
    return st.real(c);
}
// The end of the job's time for its events and alarms: its stop, or none while it runs.
std::int64_t end_ms(const JobData& job) {
    return job.stopped_ms.value_or(std::numeric_limits<std::int64_t>::max());
}
std::int64_t limit_of(std::size_t limit) {
    return limit > static_cast<std::size_t>(std::numeric_limits<std::int64_t>::max())
               ? -1  // SQLite: no limit
               : static_cast<std::int64_t>(limit);
}
}  // namespace

BoomGeometry boom_from_record(const std::optional<std::string>& text) {
    BoomGeometry g;
    if (!text) return g;
    const auto j = nlohmann::json::parse(*text, nullptr, false);
    if (j.is_discarded()) return g;
    if (j.contains("section_widths_m") && j["section_widths_m"].is_array() &&
        !j["section_widths_m"].empty())
        g.section_widths_m = j["section_widths_m"].get<std::vector<double>>();
    g.antenna_forward_m = j.value("antenna_forward_m", 0.0);
    g.antenna_right_m = j.value("antenna_right_m", 0.0);
    return g;
}

JobData load_job_record(history::Db& db, std::int64_t id) {
    JobData out;
    history::Stmt job(
        db,
        "SELECT name, started_ms, stopped_ms, area_ha, volume_l, field, crop, "
        "operator, water_lha, note, overlap_ha, gaps_ha, boom FROM jobs WHERE id = ?1");
    job.bind(1, id);
    if (!job.step())
        throw std::runtime_error("there is no job " + std::to_string(id) +
                                 " in the history; `sprayctl export --table jobs` lists them");
    out.id = id;
    out.record.name = std::string(job.text(0));
    out.started_ms = job.int64(1);
    if (job.type(2) != SQLITE_NULL) out.stopped_ms = job.int64(2);
    out.area_ha = job.real(3);
    out.volume_l = job.real(4);
    out.record.field = opt_text(job, 5);
    out.record.crop = opt_text(job, 6);
    out.record.operator_name = opt_text(job, 7);
    out.record.water_lha = opt_real(job, 8);
    out.record.note = opt_text(job, 9);
    out.overlap_ha = opt_real(job, 10);
    out.gaps_ha = opt_real(job, 11);
    out.record.boom = opt_text(job, 12);
    out.boom = boom_from_record(out.record.boom);
    job.reset();

    history::Stmt prod(
        db, "SELECT name, dose, unit FROM job_products WHERE job_id = ?1 ORDER BY rowid");
    prod.bind(1, id);
    while (prod.step())
        out.record.products.push_back(
            {std::string(prod.text(0)), prod.real(1), std::string(prod.text(2))});
    return out;
}

std::size_t read_positions(history::Db& db, JobData& job, std::int64_t after_t_ms,
                           std::size_t limit) {
    history::Stmt pos(db,
                      "SELECT t_ms, fix, lat_deg, lon_deg, alt_m, track_deg, speed_kmh, hdop, "
                      "satellites, sections, target_rate_lha, actual_rate_lha FROM positions WHERE "
                      "job_id = ?1 AND t_ms > ?2 ORDER BY t_ms LIMIT ?3");
    pos.bind(1, job.id).bind(2, after_t_ms).bind(3, limit_of(limit));
    std::size_t n = 0;
    while (pos.step()) {
        history::PositionRow r;
        r.t_ms = pos.int64(0);
        r.fix = static_cast<int>(pos.int64(1));
        r.lat_deg = opt_real(pos, 2);
        r.lon_deg = opt_real(pos, 3);
        r.alt_m = opt_real(pos, 4);
        r.track_deg = opt_real(pos, 5);
        r.speed_kmh = opt_real(pos, 6);
        r.hdop = opt_real(pos, 7);
        if (pos.type(8) != SQLITE_NULL) r.satellites = static_cast<int>(pos.int64(8));
        r.sections = static_cast<std::uint32_t>(pos.int64(9));
        r.target_rate_lha = pos.real(10);
        r.actual_rate_lha = pos.real(11);
        job.positions.push_back(r);
        ++n;
    }
    return n;
}

std::size_t read_events(history::Db& db, JobData& job, std::int64_t after_id, std::size_t limit) {
    history::Stmt st(db,
                     "SELECT id, t_ms, kind, actor, old, new, note FROM events WHERE t_ms >= ?1 "
                     "AND t_ms <= ?2 AND id > ?3 ORDER BY id LIMIT ?4");
    st.bind(1, job.started_ms).bind(2, end_ms(job)).bind(3, after_id).bind(4, limit_of(limit));
    std::size_t n = 0;
    while (st.step()) {
        job.events.push_back({st.int64(0), st.int64(1), std::string(st.text(2)),
                              std::string(st.text(3)), opt_text(st, 4), opt_text(st, 5),
                              opt_text(st, 6)});
        ++n;
    }
    return n;
}

std::size_t read_alarms(history::Db& db, JobData& job, std::int64_t after_id, std::size_t limit) {
    history::Stmt st(db,
                     "SELECT id, code, raised_ms, cleared_ms, cleared_by, message FROM alarms "
                     "WHERE raised_ms <= ?1 AND (cleared_ms IS NULL OR cleared_ms >= ?2) AND "
                     "id > ?3 ORDER BY id LIMIT ?4");
    st.bind(1, end_ms(job)).bind(2, job.started_ms).bind(3, after_id).bind(4, limit_of(limit));
    std::size_t n = 0;
    while (st.step()) {
        JobAlarm a;
        a.id = st.int64(0);
        a.code = std::string(st.text(1));
        a.raised_ms = st.int64(2);
        if (st.type(3) != SQLITE_NULL) a.cleared_ms = st.int64(3);
        a.cleared_by = opt_text(st, 4);
        a.message = std::string(st.text(5));
        job.alarms.push_back(std::move(a));
        ++n;
    }
    return n;
}

JobData load_job(history::Db& db, std::int64_t id) {
    JobData out = load_job_record(db, id);
    read_positions(db, out, kFromStart, kAll);
    read_events(db, out, kFromStart, kAll);
    read_alarms(db, out, kFromStart, kAll);
    return out;
}

}  // namespace sprayd::record
