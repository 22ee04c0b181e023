// What spraytop knows about the sprayer: the newest status and telemetry, the alarms, the recent
// pressure trace and the events, built from the daemon's messages by pure functions. The screen is
// drawn from this alone (screen.hpp), so both can be tested without a terminal or a daemon.
#pragma once

#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "record_model.hpp"

namespace sprayd::spraytop {

/// The two clocks a message is stamped with when it arrives.
struct Now {
    double monotonic_s = 0.0;  // for spacing and timeouts (steady clock)
    double epoch_s = 0.0;      // wall clock, for the times people read
};

enum class Link { connecting, connected, disconnected };

struct ActiveAlarm {
    std::string code;
    std::string message;
    std::string since;  // ISO 8601 UTC, as the daemon gives it
    bool acknowledged = false;
};

/// One line of "recent events". The daemon's own events (once it has a history) carry actor,
/// old and new; the ones spraytop derives itself carry what it saw.
struct Event {
    double epoch_s = 0.0;
    std::string clock;  // local time of day, "HH:MM:SS"
    std::string kind;   // setpoint, rate, gains, mode, sections, controller, alarm,
                        // speed_source, link; the daemon has a few more (startup, job...)
    std::string actor;
    std::string old_value;
    std::string new_value;
    std::string note;  // the daemon's remark, e.g. "km/h, typed"
    std::string text;  // set instead of old/new for alarms, speed sources and the connection
    bool from_daemon = false;
};

struct PlotPoint {
    double time_s;  // on the steady clock of Now::monotonic_s
    double pressure_bar;
    double setpoint_bar;
};

enum class HistoryState { unknown, available, unavailable };

struct RtHealth {
    long long cycles = 0;
    long long overruns = 0;
    int period_us = 1000;
    double latency_p50_us = 0, latency_p99_us = 0, latency_p999_us = 0, latency_max_us = 0;
    double overruns_grew_s = -1e9;  // when the overrun count last went up
    long long overruns_minute_ago = 0;  // the count about a minute ago (of `recent`)
    std::deque<std::pair<double, long long>> recent;  // (steady time, count) of the last minute
};

/// The ranges the daemon accepts (status.limits); until it has said, the protocol's own.
struct Limits {
    double setpoint_min_bar = 0.0, setpoint_max_bar = 0.0;  // 0, 0: not known yet
    double rate_min_lha = 1.0, rate_max_lha = 2000.0;
    double nudge_pct = 0.0;
};

struct Job {
    std::string name;
    std::string started;  // ISO 8601 UTC
    double area_ha = 0.0, volume_l = 0.0;
};

struct Model {
    // Set by the program before each drawing: the screen shows ages and the time of day.
    Now now;
    std::string clock;  // "HH:MM:SS"

    // The connection.
    Link link = Link::connecting;
    std::string socket_path;
    std::string link_error;  // why the last attempt failed or the connection was lost
    double link_changed_s = 0.0;
    int attempts = 0;  // failed attempts since the connection was last up
    double last_message_s = 0.0;
    bool ever_connected = false;

    // The banner.
    std::string release, plant, user;
    bool writable = true;
    bool refused_as_read_only = false;
    nlohmann::json calibration;  // status.calibration as sprayd sends it (calibrate_keys.hpp)  // a write came back not_authorized

    // The newest status and samples.
    bool have_status = false;
    std::string mode;
    bool regulating = false;
    double pressure_bar = 0, setpoint_bar = 0, pressure_setpoint_bar = 0;
    double target_rate_lha = 0, actual_rate_lha = 0;
    double speed_kmh = 0;
    std::string speed_source;
    double valve_deg_est = 0, voltage_v = 0;
    std::optional<double> valve_deg_sim;
    std::vector<bool> sections;       // requested; index 0 is section 1
    std::vector<bool> sections_open;  // what the valves do (closed in off and when stopped)
    int nozzles_open = 0;
    Limits limits;
    std::optional<Job> job;  // the job being sprayed, if one is
    RecordView record;       // the field view's: the job's record, the fix, the coverage map
    double area_ha = 0, volume_l = 0;
    std::string controller;
    std::vector<std::string> controllers;
    double gain_E = 0, gain_a = 0, gain_hhat = 0, gain_ud = 0;
    double gain_E_max = 0;
    std::string gain_bound_why;
    RtHealth rt;
    std::vector<ActiveAlarm> alarms;  // in the order they were raised
    bool new_alarm = false;           // raised since the program last rang the bell

    // The pressure trace: what this program's watch delivered, and the daemon's history.
    std::deque<PlotPoint> live;
    std::vector<PlotPoint> history;
    HistoryState history_state = HistoryState::unknown;
    std::string history_code;  // the daemon's error code when it has no history
    std::string history_note;  // and its words
    double history_received_s = -1.0;
    double history_every_s = 0.0;  // the spacing of the daemon's points
    bool have_sample_offset = false;
    double sample_offset_s = 0.0;  // steady clock minus the daemon's sample time `t`

    std::deque<Event> events;  // newest first

    bool connected() const { return link == Link::connected; }
    bool read_only() const { return !writable || refused_as_read_only; }
};

inline constexpr double kLiveKeep_s = 660.0;  // the longest span, and a little more
inline constexpr std::size_t kEventsKept = 200;

void on_connected(Model& model, const nlohmann::json& banner, const Now& now);
void on_connection_failed(Model& model, const std::string& why, const Now& now);

/// A message that is not a reply to one of our writes: status, sample, alarm, speed_source,
/// event. Classes spraytop does not know are ignored, as the protocol asks.
void apply_message(Model& model, const nlohmann::json& message, const Now& now);
void apply_status(Model& model, const nlohmann::json& status, const Now& now);
/// status.limits into `limits`; what the status does not hold is kept.
void apply_limits(Limits& limits, const nlohmann::json& status);
void apply_sample(Model& model, const nlohmann::json& sample, const Now& now);
void apply_alarm(Model& model, const nlohmann::json& alarm, const Now& now);
void apply_speed_source(Model& model, const nlohmann::json& message, const Now& now);
void apply_event(Model& model, const nlohmann::json& event, const Now& now);
/// The reply to a `history` request, or the error the daemon gave instead.
void apply_history(Model& model, const nlohmann::json& reply, const Now& now);

/// A change seen in a status or confirmed by a reply: applied, and recorded as an event when
/// the old value was known (the daemon records these itself once it has a history).
void change_mode(Model& model, const std::string& mode, const Now& now);
void change_sections(Model& model, std::vector<bool> sections, const Now& now);
void change_pressure_setpoint(Model& model, double bar, const Now& now);
void change_target_rate(Model& model, double lha, const Now& now);
void change_gains(Model& model, double E, double a, double hhat, const Now& now);
void change_controller(Model& model, const std::string& controller, const Now& now);

void acknowledge_alarms(Model& model);

/// The pressure trace from `from_s` on: the daemon's history where the live trace does not
/// reach back, then the live trace.
std::vector<PlotPoint> plot_points(const Model& model, double from_s);

/// "HH:MM:SS" in local time.
std::string clock_text(double epoch_s);
/// "HH:MM:SS CET": the same with the local zone, for the top bar.
std::string clock_with_zone_text(double epoch_s);
/// Seconds since 1970 of "2026-12-13T08:11:19.860Z"; nullopt if it is not that form.
std::optional<double> parse_iso_time(const std::string& text);
/// "1-4 6" for sections 1, 2, 3, 4 and 6; "none" for none.
std::string sections_text(const std::vector<bool>& sections);

}  // namespace sprayd::spraytop
