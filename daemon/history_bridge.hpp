// Between the loop's periods and the history database: which periods are stored (decimation on
// a time grid, the pressure averaged over the periods in between), the events of the operator
// and of the loop, the job being sprayed, and the daemon's own alarms about the history's
// health. Everything recorded here also goes to the watching clients.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon_config.hpp"
#include "history/job_record.hpp"
#include "history/job_totals.hpp"
#include "history/writer.hpp"
#include "record_bridge.hpp"
#include "rt_loop.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

class HistoryBridge {
  public:
    /// `hist` may be null (history disabled): then events still go to the watchers.
    HistoryBridge(const DaemonConfig& cfg, history::Writer* hist, const TimeBase& clock);

    bool enabled() const { return hist_ != nullptr; }
    /// The job's record (positions, coverage), once the daemon has it; the job restored at
    /// start-up gets its coverage back.
    void set_record(RecordBridge* r);
    RecordBridge* record_bridge() const { return record_; }

    /// Each period from the loop, in order; `flush()` hands the stored ones to the writer.
    void sample(const RtSample& s);
    void flush();

    /// An event for the history and for watching clients, at loop time `t_s`.
    void record(const std::string& kind, const std::string& actor,
                std::optional<std::string> old_value, std::optional<std::string> new_value,
                std::optional<std::string> note, double t_s);
    /// A setting to restore at the next start.
    void remember(const std::string& key, const std::string& value, double t_s);
    /// An alarm of the control loop raised or cleared at loop time `t_s`.
    void loop_alarm(const std::string& code, bool raised, const std::string& message,
                    double t_s);

    /// What the loop's queues to the io thread have lost so far (samples, events), at loop time
    /// `t_s`: shown in `status`, and history_failing for a minute after each new loss.
    void loop_losses(std::uint64_t samples, std::uint64_t events, double t_s);

    /// The history's health, checked now and then (at most every 250 ms).
    void check(std::chrono::steady_clock::time_point now, double t_s);
    /// The daemon's own active alarms appended to `list`: their codes (a sample's list), or
    /// the objects of the status message.
    void add_soft_alarm_codes(nlohmann::json& list) const;
    void add_soft_alarms(nlohmann::json& list) const;

    /// The job: started (replacing a running one) or stopped; the reply's summary.
    nlohmann::json job_start(const std::string& name, const std::string& actor,
                             const RtSample& latest, bool have_sample);
    /// The same with the job's record (products, field, crop, operator, ...).
    nlohmann::json job_start(const history::JobRecord& rec, const std::string& actor,
                             const RtSample& latest, bool have_sample);
    std::optional<nlohmann::json> job_stop(const std::string& actor, const RtSample& latest);
    std::optional<nlohmann::json> job_json(const RtSample& latest) const;

    /// The `position` part of `status` (the newest fix); null without a position source.
    nlohmann::json position_json() const;

    /// The `history` part of `status`; null when the history is off.
    nlohmann::json status_json() const;

    void record_startup(const std::vector<std::string>& restored);
    void record_shutdown(control::Mode mode, double t_s);

    /// Events recorded since the last call, for the watchers.
    std::vector<nlohmann::json> take_events();

  private:
    struct SoftAlarm {
        const char* code;
        std::string message;
        bool active = false;
        double since_s = 0.0;
    };
    enum SoftIndex : std::size_t { kFailing = 0, kReset = 1 };
    void set_soft_alarm(std::size_t i, bool on, const std::string& message, double t_s);

    const DaemonConfig& cfg_;
    history::Writer* hist_;
    const TimeBase& clock_;
    std::vector<history::SampleRow> rows_;
    double p_sum_pa_ = 0.0;
    std::uint64_t p_n_ = 0;
    double next_t_s_ = 0.0;
    double every_s_;  // the stored samples' interval
    std::vector<nlohmann::json> to_watchers_;
    std::array<SoftAlarm, 2> soft_{{{"history_failing", {}}, {"history_reset", {}}}};
    double reset_alarm_until_s_ = -1.0;
    std::uint64_t dropped_reported_ = 0;
    std::uint64_t samples_lost_ = 0, events_lost_ = 0;  // between the loop and the io thread
    double lost_until_s_ = -1.0;                         // history_failing until then
    static constexpr double kLossShown_s = 60.0;
    std::chrono::steady_clock::time_point next_check_{};
    struct Job {
        std::string name;
        std::int64_t started_ms = 0;
        history::JobTotals totals;
        std::int64_t restored_id = 0;  // the id of a job restored at start-up
        history::JobRecord record;
    };
    static void restore_record(Job& job, const std::string& database);
    std::optional<Job> job_;
    RecordBridge* record_ = nullptr;
};

}  // namespace sprayd::daemon
