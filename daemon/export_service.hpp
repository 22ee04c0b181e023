// Reading the history for clients: the `history` request (a recent series and the last
// events) and `export` (a table streamed in chunks, each read when the client has taken the
// previous one). The queries run on the service's own thread, never on the io thread that
// feeds the watchdog and the watchers; a session waits (takes no further requests) while its
// query runs, so replies keep their order. Reads go through read-only connections: WAL readers
// never block the writer.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "asio.hpp"
#include "daemon_config.hpp"
#include "history/export.hpp"
#include "history/sqlite.hpp"
#include "history/writer.hpp"
#include "record_export.hpp"

namespace sprayd::daemon {

class Session;

/// An export in progress on one connection: its own read-only connection and a cursor, used
/// only on the service's thread.
struct ExportJob {
    history::Db db;
    std::unique_ptr<history::Cursor> cursor;
    std::unique_ptr<JobExport> job;  // job_export: a job's data instead of a table
    nlohmann::json id;
    std::int64_t rows = 0;
    bool reading = false;  // a chunk is being read on the service's thread
    // When the last chunk was queued: a client that has not taken it for the stall timeout
    // loses the export, and its read transaction is closed (it would hold back checkpoints).
    std::chrono::steady_clock::time_point queued_at = std::chrono::steady_clock::now();
};

class ExportService {
  public:
    /// `hist` null: the history is off, and both requests say so. Replies are sent from
    /// `io`'s thread. `history`, `export` and `job_export` first wait (at most kFlushWait_s)
    /// for the writer to commit what was recorded before they were asked.
    ExportService(boost::asio::io_context& io, const DaemonConfig& cfg, history::Writer* hist);
    static constexpr double kFlushWait_s = 2.0;
    ~ExportService();

    /// `history`: null when the reply will follow, or the error to send now.
    nlohmann::json history(Session& s, const nlohmann::json& req, const nlohmann::json& id,
                           std::int64_t to_ms);
    /// `export`: null when its header will follow (then the rows, through pump()), or the
    /// error to send now.
    nlohmann::json start_export(Session& s, const nlohmann::json& req, const nlohmann::json& id);
    /// `job_export`: null when its header will follow (then the job's rows, through pump()),
    /// or the error to send now.
    nlohmann::json start_job_export(Session& s, const nlohmann::json& req,
                                    const nlohmann::json& id);
    /// Reads the next chunk of the session's export (its output has drained).
    void pump(Session& s);
    /// Ends the session's export if its last chunk has waited more than `timeout_s`.
    void end_if_stalled(Session& s, std::chrono::steady_clock::time_point now, double timeout_s);
    /// The service's thread, for other work that must stay off the io thread and whose steps
    /// are short (looking up a connecting peer).
    boost::asio::io_context& background() { return work_; }

  private:
    history::Db* reader(std::string& why);
    nlohmann::json read_history(const nlohmann::json& id, std::int64_t to_ms, double span_s,
                                int points, int events);
    nlohmann::json open_export(const std::shared_ptr<ExportJob>& job, const history::Query& q,
                               const std::string& table);
    nlohmann::json open_job_export(const std::shared_ptr<ExportJob>& job, std::int64_t job_id);
    static std::string read_chunk(ExportJob& e);
    static std::string read_job_chunk(ExportJob& e);
    void wait_for_writer();

    boost::asio::io_context& io_;
    const DaemonConfig& cfg_;
    history::Writer* hist_;
    bool enabled_;
    boost::asio::io_context work_;  // the service's thread runs this
    boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_;
    std::unique_ptr<history::Db> reader_;  // the service's thread only
    std::thread thread_;
};

}  // namespace sprayd::daemon
