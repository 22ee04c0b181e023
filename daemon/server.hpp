// The control socket: a Unix stream socket speaking JSON lines (docs/PROTOCOL.md), on one
// Boost.Asio thread. Requests are checked here (authorization, ranges, stability bounds) and
// only then handed to the real-time loop; telemetry goes out at each client's chosen rate.
// Slow clients are dealt with in one place: a client that does not read loses watch frames,
// and then its connection; the daemon never blocks on it and never grows for it.
#pragma once

#include <chrono>
#include <cstdint>
#include <list>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "asio.hpp"
#include "auth.hpp"
#include "daemon_config.hpp"
#include "history/sqlite.hpp"
#include "history/writer.hpp"
#include "rt_loop.hpp"

namespace sprayd::daemon {

class Session;

/// What the operator has asked for: requests are checked and built against this, not against
/// the newest sample (which is up to 10 ms old).
struct Intent {
    control::Mode mode = control::Mode::off;
    std::uint32_t sections = 0;
    double setpoint_bar = 2.0;
    double rate_lha = 200.0;
};

struct ServerStats {
    std::uint64_t clients_total = 0;
    std::uint64_t clients_refused = 0;
    std::uint64_t frames_dropped = 0;
    std::uint64_t clients_dropped_slow = 0;
};

class Server {
  public:
    /// `hist` may be null (history disabled).
    Server(boost::asio::io_context& io, const DaemonConfig& cfg, RtLoop& rt,
           std::vector<std::string> controller_names, std::size_t active_controller,
           history::Writer* hist = nullptr);
    ~Server();

    /// Binds the socket (removing a stale one) and starts accepting. Throws std::runtime_error.
    void start();
    /// Stops accepting, closes every client and removes the socket file.
    void stop();

    /// The newest period the loop reported (updated every 10 ms).
    const RtSample& latest() const { return latest_; }
    nlohmann::json status_json() const;
    const ServerStats& stats() const { return stats_; }
    std::size_t clients() const { return sessions_.size(); }
    std::string systemd_status() const;

    // For sessions.
    nlohmann::json handle(Session& s, const nlohmann::json& req);
    void close_session(Session* s);
    nlohmann::json banner(const Peer& p) const;
    ServerStats& mutable_stats() { return stats_; }
    const DaemonConfig& config() const { return cfg_; }
    /// Streams the next rows of the session's export (called when its output has drained).
    void pump_export(Session& s);

    /// History events for the start (with what was restored) and the end of the daemon.
    void record_startup(const std::vector<std::string>& restored);
    void record_shutdown();

  private:
    void accept();
    void tick();
    nlohmann::json sample_json() const;
    nlohmann::json alarms_json(std::uint32_t alarms) const;
    std::string iso_time(double loop_t_s) const;
    bool push(const RtCommand& c);
    std::int64_t wall_ms(double loop_t_s) const;
    std::int64_t now_ms() const;
    /// An event for the history and for watching clients.
    void record(const std::string& kind, const std::string& actor,
                std::optional<std::string> old_value, std::optional<std::string> new_value,
                std::optional<std::string> note = std::nullopt,
                std::optional<std::int64_t> t_ms = std::nullopt);
    void remember(const std::string& key, const std::string& value);
    void check_history();
    nlohmann::json history_request(const nlohmann::json& req, const nlohmann::json& id);
    nlohmann::json export_request(Session& s, const nlohmann::json& req, const nlohmann::json& id);
    nlohmann::json job_request(Session& s, const nlohmann::json& req, const nlohmann::json& id);
    history::Db* reader(std::string& why);

    boost::asio::io_context& io_;
    const DaemonConfig& cfg_;
    RtLoop& rt_;
    boost::asio::local::stream_protocol::acceptor acceptor_;
    boost::asio::steady_timer timer_;
    std::list<std::shared_ptr<Session>> sessions_;
    std::vector<std::string> controller_names_;
    std::size_t active_controller_;
    gid_t control_gid_;
    RtSample latest_{};
    std::array<double, 50> recent_pa_{};  // the last 50 periods: a 50 ms mean for displays
    std::size_t recent_n_ = 0, recent_pos_ = 0;
    double mean_pressure_pa() const;
    bool have_sample_ = false;
    std::array<double, control::kAlarmCount> alarm_since_{};
    double E_, a_, hhat_, ud_;
    std::chrono::system_clock::time_point wall_start_;
    std::chrono::steady_clock::time_point next_tick_;
    ServerStats stats_;
    bool stopped_ = false;
    bool bound_ = false;
    Intent intent_;
    std::size_t intent_controller_;

    // History.
    history::Writer* hist_;
    std::unique_ptr<history::Db> reader_;
    std::vector<history::SampleRow> hist_rows_;
    double hist_p_sum_ = 0.0;
    double hist_next_t_s_ = 0.0;
    std::uint64_t hist_p_n_ = 0;
    std::string speed_source_name_ = "none";
    std::uint64_t hist_every_ = 10;            // store every Nth period
    std::vector<nlohmann::json> to_watchers_;  // events recorded since the last tick
    // The daemon's own alarms (not the control loop's): the history's health.
    struct SoftAlarm {
        const char* code;
        std::string message;
        bool active = false;
        double since_s = 0.0;
    };
    std::array<SoftAlarm, 2> soft_{{{"history_failing", {}}, {"history_reset", {}}}};
    void set_soft_alarm(std::size_t i, bool on, const std::string& message);
    double reset_alarm_until_s_ = -1.0;
    std::uint64_t hist_dropped_reported_ = 0;
    std::chrono::steady_clock::time_point next_hist_check_{};
    // The job being sprayed.
    struct Job {
        std::string name;
        std::int64_t started_ms = 0;
        double base_area = 0, base_volume = 0, ref_area = 0, ref_volume = 0;
        bool have_ref = false;
    };
    std::optional<Job> job_;
};

}  // namespace sprayd::daemon
