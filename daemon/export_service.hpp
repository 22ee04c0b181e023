// Reading the history for clients: the `history` request (a recent series and the last
// events) and `export` (a table streamed in chunks, each sent when the client has taken the
// previous one). Reads go through read-only connections: WAL readers never block the writer.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon_config.hpp"
#include "history/export.hpp"
#include "history/sqlite.hpp"

namespace sprayd::daemon {

class Session;

/// An export in progress on one connection: its own read-only connection and a cursor.
struct ExportJob {
    history::Db db;
    std::unique_ptr<history::Cursor> cursor;
    nlohmann::json id;
    std::int64_t rows = 0;
    // When the last chunk was queued: a client that has not taken it for the stall timeout
    // loses the export, and its read transaction is closed (it would hold back checkpoints).
    std::chrono::steady_clock::time_point queued_at = std::chrono::steady_clock::now();
};

class ExportService {
  public:
    /// `enabled` false: the history is off, and both requests say so.
    ExportService(const DaemonConfig& cfg, bool enabled) : cfg_(cfg), enabled_(enabled) {}

    /// The reply to `history`, the series ending at `to_ms`.
    nlohmann::json history(const nlohmann::json& req, const nlohmann::json& id,
                           std::int64_t to_ms);
    /// The reply to `export` (its header); the rows follow through pump().
    nlohmann::json start_export(Session& s, const nlohmann::json& req, const nlohmann::json& id);
    /// Sends the next chunk of the session's export (its output has drained).
    void pump(Session& s);
    /// Ends the session's export if its last chunk has waited more than `timeout_s`.
    void end_if_stalled(Session& s, std::chrono::steady_clock::time_point now, double timeout_s);

  private:
    history::Db* reader(std::string& why);
    nlohmann::json recent_events(history::Db& db, int count);

    const DaemonConfig& cfg_;
    bool enabled_;
    std::unique_ptr<history::Db> reader_;
};

}  // namespace sprayd::daemon
