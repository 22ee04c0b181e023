#include "record_export.hpp"

#include "protocol/protocol.hpp"
#include "record/job_wire.hpp"
#include "request_fields.hpp"

namespace sprayd::daemon {

using nlohmann::json;

namespace {
// At most this many rows a piece: a position is 60 to 240 bytes on the wire, so that a piece
// stays well inside a connection's 256 KiB output queue.
constexpr std::size_t kPositionsPerChunk = 500;
constexpr std::size_t kRowsPerChunk = 200;  // events and alarms, with their texts
}  // namespace

JobExport::JobExport(history::Db& db, std::int64_t job_id)
    : job_(record::load_job_record(db, job_id)) {}

json JobExport::header(history::Db& db, const json& id) const {
    history::Stmt n(db, "SELECT count(*) FROM positions WHERE job_id = ?1");
    n.bind(1, job_.id);
    const std::int64_t positions = n.step() ? n.int64(0) : 0;
    return with_id({{"class", "job_export"},
                    {"job", record::record_to_wire(job_)},
                    {"source_rows", positions}},
                   id);
}

std::string JobExport::next_chunk(history::Db& db, const json& id) {
    json rows = json::array();
    const char* key = "positions";
    if (part_ == Part::positions) {
        job_.positions.clear();
        if (record::read_positions(db, job_, after_, kPositionsPerChunk) > 0) {
            after_ = job_.positions.back().t_ms;
            for (const auto& p : job_.positions)
                rows.push_back(record::position_to_wire(p));
            positions_ += static_cast<std::int64_t>(job_.positions.size());
        }
        if (job_.positions.size() < kPositionsPerChunk) {
            part_ = Part::events;
            after_ = record::kFromStart;
        }
        job_.positions.clear();
    } else if (part_ == Part::events) {
        key = "events";
        job_.events.clear();
        if (record::read_events(db, job_, after_, kRowsPerChunk) > 0) {
            after_ = job_.events.back().id;
            for (const auto& e : job_.events)
                rows.push_back(record::event_to_wire(e));
            events_ += static_cast<std::int64_t>(job_.events.size());
        }
        if (job_.events.size() < kRowsPerChunk) {
            part_ = Part::alarms;
            after_ = record::kFromStart;
        }
        job_.events.clear();
    } else if (part_ == Part::alarms) {
        key = "alarms";
        job_.alarms.clear();
        if (record::read_alarms(db, job_, after_, kRowsPerChunk) > 0) {
            after_ = job_.alarms.back().id;
            for (const auto& a : job_.alarms)
                rows.push_back(record::alarm_to_wire(a));
            alarms_ += static_cast<std::int64_t>(job_.alarms.size());
        }
        if (job_.alarms.size() < kRowsPerChunk) part_ = Part::done;
        job_.alarms.clear();
    }
    std::string out;
    if (!rows.empty())
        out = protocol::to_line(with_id({{"class", "job_rows"}, {key, std::move(rows)}}, id));
    if (part_ == Part::done)
        out += protocol::to_line(with_id({{"class", "export_end"},
                                          {"positions", positions_},
                                          {"events", events_},
                                          {"alarms", alarms_}},
                                         id));
    return out;
}

}  // namespace sprayd::daemon
