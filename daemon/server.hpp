// The control socket: a Unix stream socket speaking JSON lines (docs/PROTOCOL.md), on one
// Boost.Asio thread. The server accepts connections and ties the parts together: sessions
// (framing, back-pressure), the request table (dispatch and authorization), telemetry (the
// loop's queues, the watchers) and the history bridge and export service.
#pragma once

#include <list>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asio.hpp"
#include "calibration.hpp"
#include "daemon_config.hpp"
#include "export_service.hpp"
#include "history/writer.hpp"
#include "history_bridge.hpp"
#include "intent.hpp"
#include "peer_lookup.hpp"
#include "reload.hpp"
#include "requests.hpp"
#include "rt_loop.hpp"
#include "session.hpp"
#include "telemetry.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

class Server final : public SessionHost {
  public:
    /// `hist` may be null (history disabled).
    Server(boost::asio::io_context& io, const DaemonConfig& cfg, RtLoop& rt,
           std::vector<std::string> controller_names, std::size_t active_controller,
           history::Writer* hist = nullptr);
    ~Server();
    /// Where positions for the job's record come from (null: none).
    void set_position_source(std::unique_ptr<PositionSource> src);

    /// Binds the socket (removing a stale one) and starts accepting. Throws std::runtime_error.
    void start();
    /// Stops accepting, closes every client and removes the socket file.
    void stop();

    std::size_t clients() const { return sessions_.size(); }
    std::string systemd_status() const { return telemetry_.systemd_status(); }

    /// History events for the start (with what was restored) and the end of the daemon.
    void record_startup(const std::vector<std::string>& restored);
    void record_shutdown();
    /// A reload of the configuration, as a history event (kind "config").
    void record_reload(const ReloadResult& r);

    // SessionHost
    nlohmann::json banner(const Peer& p) const override;
    nlohmann::json on_request(Session& s, const nlohmann::json& req) override;
    void on_drained(Session& s) override;
    void on_closed(Session* s) override;
    double slow_client_timeout_s() const override { return cfg_.slow_client_timeout_s; }

  private:
    void prepare_socket_dir();
    void accept();
    void identified(boost::asio::local::stream_protocol::socket& sock, Peer peer);
    void admit(boost::asio::local::stream_protocol::socket sock, Peer peer);
    std::string refusal(const Peer& p) const;
    void tick();
    void note_clock_step();

    boost::asio::io_context& io_;
    const DaemonConfig& cfg_;
    boost::asio::local::stream_protocol::acceptor acceptor_;
    boost::asio::steady_timer timer_;
    std::chrono::steady_clock::time_point next_tick_;
    std::chrono::steady_clock::time_point next_clock_check_{};
    std::list<std::shared_ptr<Session>> sessions_;
    std::vector<std::shared_ptr<Session>> tick_sessions_;  // tick()'s copy, storage reused
    gid_t control_gid_;
    // Connections whose peer is being looked up; at kMaxPending, accepting waits (the kernel's
    // backlog holds the next ones).
    std::size_t pending_ = 0;
    bool accepting_ = false;
    std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  // for callbacks after stop
    TimeBase clock_;
    Intent intent_;
    RecordBridge record_;
    HistoryBridge history_;
    Telemetry telemetry_;
    ExportService exports_;
    PeerLookup lookups_;  // on the export service's thread
    Calibration calibration_;
    RequestContext requests_;
    bool stopped_ = false;
    bool bound_ = false;
};

}  // namespace sprayd::daemon
