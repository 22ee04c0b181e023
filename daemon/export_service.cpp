#include "export_service.hpp"

#include <cmath>

#include "config/settings.hpp"
#include "history/schema.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"
#include "request_fields.hpp"
#include "session.hpp"

namespace sprayd::daemon {

namespace asio = boost::asio;
using nlohmann::json;
using protocol::Error;

namespace {
constexpr int kExportChunkRows = 500;
// Stored rows one chunk reads at most (a few milliseconds): an interval of a day over the raw
// samples takes many chunks, each with few or no rows, instead of one of seconds.
constexpr std::int64_t kExportChunkReads = 20000;
}

ExportService::ExportService(asio::io_context& io, const DaemonConfig& cfg, history::Writer* hist)
    : io_(io),
      cfg_(cfg),
      hist_(hist),
      enabled_(hist != nullptr),
      guard_(asio::make_work_guard(work_)) {
    thread_ = std::thread([this] { work_.run(); });
}

ExportService::~ExportService() {
    guard_.reset();
    work_.stop();
    if (thread_.joinable()) thread_.join();
}

history::Db* ExportService::reader(std::string& why) {
    if (!enabled_) {
        why = "the history is off ([history] enabled = false)";
        return nullptr;
    }
    if (!reader_) {
        try {
            reader_ = std::make_unique<history::Db>(history::open_read_only(cfg_.database));
        } catch (const std::exception& e) {
            why = e.what();
            return nullptr;
        }
    }
    return reader_.get();
}

namespace {
json recent_events(history::Db& db, int count) {
    json events = json::array();
    history::Stmt st(db,
                     "SELECT t_ms, kind, actor, old, new, note FROM events ORDER BY id DESC "
                     "LIMIT ?1");
    st.bind(1, static_cast<std::int64_t>(count));
    while (st.step()) {
        json e = {{"time", history::iso_ms(st.int64(0))},
                  {"kind", std::string(st.text(1))},
                  {"actor", std::string(st.text(2))}};
        if (st.type(3) != SQLITE_NULL) e["old"] = std::string(st.text(3));
        if (st.type(4) != SQLITE_NULL) e["new"] = std::string(st.text(4));
        if (st.type(5) != SQLITE_NULL) e["note"] = std::string(st.text(5));
        events.push_back(std::move(e));
    }
    return events;
}

// Runs `reply` on the io thread for a session that may have gone meanwhile; it resumes taking
// requests after.
template <class F>
void back_to(asio::io_context& io, const std::shared_ptr<Session>& s, F reply) {
    asio::post(io, [w = std::weak_ptr<Session>(s), reply = std::move(reply)]() mutable {
        const auto sp = w.lock();
        if (!sp || sp->closed()) return;
        reply(*sp);
        sp->resume();
    });
}
}  // namespace

// On the service's thread.
json ExportService::read_history(const json& id, std::int64_t to_ms, double span_s, int points,
                                 int events) {
    std::string why;
    history::Db* db = reader(why);
    if (db == nullptr) return protocol::error(id, Error::no_history, "no history to read: " + why);
    wait_for_writer();
    try {
        const auto series = history::recent_series(
            *db, to_ms, static_cast<std::int64_t>(span_s * 1000), points);
        return with_id({{"class", "history"},
                        {"to", history::iso_ms(to_ms)},
                        {"every_s", series.every_s},
                        {"t", series.t},
                        {"pressure_bar", series.pressure_bar},
                        {"setpoint_bar", series.setpoint_bar},
                        {"events", recent_events(*db, events)}},
                       id);
    } catch (const std::exception& e) {
        reader_.reset();  // open afresh next time
        return protocol::error(id, Error::no_history,
                               std::string("cannot read the history: ") + e.what());
    }
}

json ExportService::history(Session& s, const json& req, const json& id, std::int64_t to_ms) {
    json err;
    double span = 600, points = 300, nevents = 20;
    if (req.contains("span_s") && !need_number(req, "span_s", 1, 86400, "s", span, err, id))
        return err;
    if (req.contains("points") && !need_number(req, "points", 10, 2000, "points", points, err, id))
        return err;
    if (req.contains("events") && !need_number(req, "events", 0, 200, "events", nevents, err, id))
        return err;
    s.hold();
    asio::post(work_, [this, sp = s.shared_from_this(), id, to_ms, span, points, nevents] {
        const std::string line = protocol::to_line(read_history(
            id, to_ms, span, static_cast<int>(points), static_cast<int>(nevents)));
        back_to(io_, sp, [line](Session& x) { x.send(line); });
    });
    return nullptr;
}

// On the service's thread: what was handed to the writer before the export (or history) was
// asked (a job stopped a moment ago, its last samples, an event) is committed before it reads,
// so that it is in the reply. Bounded: a writer held back by a full disk or a lock (its last
// commit failed) is not waited for, and one that takes too long makes it read what is there.
void ExportService::wait_for_writer() {
    if (hist_ == nullptr) return;
    if (const auto st = hist_->status(); !st.open || !st.ok) return;
    if (!hist_->flush(kFlushWait_s))
        log::notice("export: the history writer did not commit within " +
                    config::format_number(kFlushWait_s) +
                    " s; the reply has what was committed before");
}

// On the service's thread: the header, or the error to send.
json ExportService::open_export(const std::shared_ptr<ExportJob>& job, const history::Query& q,
                                const std::string& table) {
    std::string why;
    if (reader(why) == nullptr)
        return protocol::error(job->id, Error::no_history, "no history to export: " + why);
    wait_for_writer();
    try {
        job->db = history::open_read_only(cfg_.database);
        job->cursor = std::make_unique<history::Cursor>(job->db, q);
        json names = json::array(), descriptions = json::array();
        for (const auto& c : job->cursor->columns()) {
            names.push_back(c.name);
            descriptions.push_back(c.description);
        }
        return with_id({{"class", "export"},
                        {"table", table},
                        {"columns", names},
                        {"descriptions", descriptions},
                        {"source_rows", job->cursor->source_rows()}},
                       job->id);
    } catch (const std::invalid_argument& e) {
        return protocol::error(job->id, Error::bad_value, e.what());
    } catch (const std::exception& e) {
        return protocol::error(job->id, Error::no_history,
                               std::string("cannot export: ") + e.what());
    }
}

json ExportService::start_export(Session& s, const json& req, const json& id) {
    json err;
    std::string table;
    if (!need_string(req, "table", table, err, id, "samples, events, alarms, jobs")) return err;
    history::Query q;
    if (const auto t = history::parse_table(table))
        q.table = *t;
    else
        return protocol::error(
            id, Error::bad_value,
            "table \"" + table + "\" is not one of samples, events, alarms, jobs");
    if (req.contains("from") && !need_time(req, "from", q.from_ms, err, id)) return err;
    if (req.contains("to") && !need_time(req, "to", q.to_ms, err, id)) return err;
    if (req.contains("every_s")) {
        double every = 0;
        if (!need_number(req, "every_s", 0.001, 86400, "s", every, err, id)) return err;
        q.every_ms = std::llround(every * 1000.0);
    }
    if (s.exporting)
        return protocol::error(id, Error::busy, "an export is already running on this connection");
    auto job = std::make_shared<ExportJob>();
    job->id = id;
    s.hold();
    asio::post(work_, [this, sp = s.shared_from_this(), job, q, table] {
        json head = open_export(job, q, table);
        const bool ok = head["class"] == "export";
        back_to(io_, sp, [job, ok, line = protocol::to_line(head)](Session& x) {
            if (ok) x.exporting = job;
            x.send(line);
        });
    });
    return nullptr;
}

// On the service's thread: the header, or the error to send (an unknown job's says so).
json ExportService::open_job_export(const std::shared_ptr<ExportJob>& job, std::int64_t job_id) {
    std::string why;
    if (reader(why) == nullptr)
        return protocol::error(job->id, Error::no_history, "no history to export: " + why);
    wait_for_writer();
    try {
        job->db = history::open_read_only(cfg_.database);
        job->job = std::make_unique<JobExport>(job->db, job_id);
        return job->job->header(job->db, job->id);
    } catch (const history::DbError& e) {
        return protocol::error(job->id, Error::no_history,
                               std::string("cannot export: ") + e.what());
    } catch (const std::exception& e) {  // no such job
        return protocol::error(job->id, Error::bad_value, e.what());
    }
}

json ExportService::start_job_export(Session& s, const json& req, const json& id) {
    json err;
    double job_id = 0;
    if (!need_number(req, "job", 1, 9e15, "", job_id, err, id)) return err;
    if (job_id != std::floor(job_id))
        return protocol::error(id, Error::bad_value,
                               "\"job\" must be a whole job id (`sprayctl export --table jobs` "
                               "lists them)");
    if (s.exporting)
        return protocol::error(id, Error::busy, "an export is already running on this connection");
    auto job = std::make_shared<ExportJob>();
    job->id = id;
    s.hold();
    asio::post(work_, [this, sp = s.shared_from_this(), job, n = static_cast<std::int64_t>(job_id)] {
        json head = open_job_export(job, n);
        const bool ok = head["class"] == "job_export";
        back_to(io_, sp, [job, ok, line = protocol::to_line(head)](Session& x) {
            if (ok) x.exporting = job;
            x.send(line);
        });
    });
    return nullptr;
}

// On the service's thread: the job's next rows; the read transaction ends with the piece.
std::string ExportService::read_job_chunk(ExportJob& e) {
    std::string out;
    try {
        while (out.empty() && !e.job->done())
            out = e.job->next_chunk(e.db, e.id);
    } catch (const std::exception& ex) {
        out = protocol::to_line(with_id(
            {{"class", "export_end"}, {"error", std::string("cannot read the job: ") + ex.what()}},
            e.id));
        e.job.reset();
        return out;
    }
    if (e.job->done()) e.job.reset();
    return out;
}

// On the service's thread: the next rows, and export_end when they are all sent.
std::string ExportService::read_chunk(ExportJob& e) {
    if (e.job) return read_job_chunk(e);
    json rows = json::array();
    bool done = false;
    std::string error;
    try {
        json row;
        e.cursor->pause_after(kExportChunkReads);
        for (int i = 0; i < kExportChunkRows; ++i) {
            if (!e.cursor->next(row)) {
                done = !e.cursor->paused();
                break;
            }
            rows.push_back(std::move(row));
        }
    } catch (const std::exception& ex) {
        error = ex.what();
        done = true;
    }
    // No read transaction stays open while the client takes its time over the rows: it would
    // hold back every checkpoint, and the WAL would grow for as long as the client is slow.
    if (!done) e.cursor->suspend();
    e.rows += static_cast<std::int64_t>(rows.size());
    std::string out;
    if (!rows.empty()) out = protocol::to_line(with_id({{"class", "rows"}, {"rows", rows}}, e.id));
    if (done) {
        json m = {{"class", "export_end"}, {"rows", e.rows}};
        if (!error.empty()) m["error"] = error;
        out += protocol::to_line(with_id(std::move(m), e.id));
        e.cursor.reset();
    }
    return out;
}

void ExportService::pump(Session& s) {
    const auto job = s.exporting;
    if (!job || job->reading) return;
    job->reading = true;
    asio::post(work_, [this, sp = s.shared_from_this(), job] {
        std::string lines = read_chunk(*job);
        const bool done = job->cursor == nullptr && job->job == nullptr;
        asio::post(io_, [this, w = std::weak_ptr<Session>(sp), job, done,
                         lines = std::move(lines)] {
            job->reading = false;
            job->queued_at = std::chrono::steady_clock::now();
            const auto x = w.lock();
            if (!x || x->closed() || x->exporting != job) return;
            if (done) x->exporting.reset();  // before sending: the send may drain and call back
            if (lines.empty()) {  // a step that read rows but finished no interval
                pump(*x);
                return;
            }
            x->send(lines);
        });
    });
}

void ExportService::end_if_stalled(Session& s, std::chrono::steady_clock::time_point now,
                                   double timeout_s) {
    if (!s.exporting || s.exporting->reading) return;
    const double waited_s = std::chrono::duration<double>(now - s.exporting->queued_at).count();
    if (waited_s <= timeout_s) return;
    const json id = s.exporting->id;
    const std::int64_t rows = s.exporting->rows;
    s.exporting.reset();  // the cursor and its read transaction go now
    log::notice("export for " + s.peer().user + " (pid " + std::to_string(s.peer().pid) +
                ") ended: its rows were not read for " + config::format_number(timeout_s) + " s");
    s.send(protocol::to_line(
        with_id({{"class", "export_end"},
                 {"rows", rows},
                 {"error", "stalled: the client did not read its rows for " +
                               config::format_number(timeout_s) + " s"}},
                id)));
}

}  // namespace sprayd::daemon
