// The requests of the control socket (docs/PROTOCOL.md): one table of {name, access, handler},
// as chrony's cmdmon keeps its command list. The table is the dispatch, the authorization (a
// read-only peer may send only the read-only rows) and the list the documentation must match.
// A new request is one row and one handler.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "calibration.hpp"
#include "daemon_config.hpp"
#include "export_service.hpp"
#include "history_bridge.hpp"
#include "intent.hpp"
#include "rt_loop.hpp"
#include "session.hpp"
#include "telemetry.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

/// What the handlers act on.
struct RequestContext {
    const DaemonConfig& cfg;
    RtLoop& rt;
    Intent& intent;
    Telemetry& telemetry;
    HistoryBridge& history;
    ExportService& exports;
    const TimeBase& clock;
    std::function<std::size_t()> clients;
    Calibration& calibration;
};

enum class Access { read_only, write };

using Handler = nlohmann::json (*)(RequestContext& ctx, Session& s, const nlohmann::json& req,
                                   const nlohmann::json& id);

struct RequestSpec {
    std::string_view name;
    Access access;
    Handler handle;
};

/// Every request, in the order docs/PROTOCOL.md describes them.
std::span<const RequestSpec> request_table();

/// The banner sent on connect, and the reply to `version`.
nlohmann::json banner(const DaemonConfig& cfg, const Peer& p);

/// The reply to one request object: checked against the table, then handled.
nlohmann::json dispatch(RequestContext& ctx, Session& s, const nlohmann::json& req);

}  // namespace sprayd::daemon
