// What the loop reports, on the io thread: every 10 ms the loop's queues are drained (the
// newest period kept, every period handed to the history bridge, the loop's events turned
// into messages), and the watching clients get their frames at their own rates.
#pragma once

#include <array>
#include <chrono>
#include <list>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon_config.hpp"
#include "history_bridge.hpp"
#include "intent.hpp"
#include "rt_loop.hpp"
#include "session.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

class Telemetry {
  public:
    Telemetry(const DaemonConfig& cfg, RtLoop& rt, TimeBase& clock, HistoryBridge& history,
              Intent& intent, std::vector<std::string> controller_names);

    /// Takes what the loop produced since the last call.
    void drain();
    /// Sends the events and, where due, a sample frame to every watching session.
    void fan_out(const std::list<std::shared_ptr<Session>>& sessions,
                 std::chrono::steady_clock::time_point now);

    /// The newest period the loop reported.
    const RtSample& latest() const { return latest_; }
    bool have_sample() const { return have_sample_; }
    const std::vector<std::string>& controller_names() const { return controller_names_; }

    /// The `status` reply's fields (the request table names its class).
    nlohmann::json status_json(std::size_t clients) const;
    std::string systemd_status() const;

  private:
    void take_sample(const RtSample& s);
    void take_event(const RtEvent& e);
    nlohmann::json sample_json() const;
    nlohmann::json alarms_json() const;
    double mean_pressure_pa() const;
    double setpoint_bar() const;

    const DaemonConfig& cfg_;
    RtLoop& rt_;
    TimeBase& clock_;
    HistoryBridge& history_;
    Intent& intent_;
    std::vector<std::string> controller_names_;
    RtSample latest_{};
    bool have_sample_ = false;
    std::array<double, 50> recent_pa_{};  // the last 50 periods: a 50 ms mean for displays
    std::size_t recent_n_ = 0, recent_pos_ = 0;
    std::array<double, control::kAlarmCount> alarm_since_s_{};
    std::string speed_source_ = "none";
    std::vector<nlohmann::json> events_;  // the loop's, since the last fan-out
    std::vector<std::shared_ptr<Session>> watchers_;  // fan_out()'s copy of the sessions
};

}  // namespace sprayd::daemon
