// The calibrate request (docs/PROTOCOL.md, docs/CALIBRATE.md) on the io thread: starts the
// commissioning sequence in the loop, follows its progress, fits its record off the io thread,
// and keeps a confirmed result in calibration.toml in the state directory (beside the history),
// which sprayd loads at start-up over [design].
#pragma once

#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "calibrate/result_io.hpp"
#include "daemon_config.hpp"
#include "history_bridge.hpp"
#include "intent.hpp"
#include "rt_loop.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

/// calibration.toml in the state directory: beside the history database.
std::string calibration_path(const DaemonConfig& cfg);

/// Start-up: a stored calibration replaces [design] for every controller. Returns a line for
/// the log (empty when there is none); a file that cannot be read is logged and ignored.
std::string apply_stored_calibration(DaemonConfig& cfg);

class Calibration {
  public:
    Calibration(const DaemonConfig& cfg, RtLoop& rt, HistoryBridge& history, Intent& intent);

    /// The request: {"action": start|abort|confirm|discard|show|forget, "dry_run": bool}.
    nlohmann::json handle(const std::string& user, const nlohmann::json& req,
                          const nlohmann::json& id, double t_s, const nlohmann::json& latest);
    /// Any other write request from `user` ends a running sequence first.
    void abort_for(const std::string& request, const std::string& user, double t_s);
    /// From the server's tick: progress, the end of a run, the fit's completion.
    void poll(double t_s);
    /// The `status` field: the run, a result waiting for confirmation, the stored one.
    nlohmann::json status_json() const;

  private:
    nlohmann::json start(const std::string& user, bool dry_run, const nlohmann::json& id,
                         double t_s, const nlohmann::json& latest);
    nlohmann::json plan_json() const;
    bool running() const { return running_; }
    void note(const std::string& what, const std::string& user, std::optional<std::string> text,
              double t_s);

    // A confirmed (or forgotten) calibration applied while sprayd runs: the controllers are
    // built on the new design here and taken over by the loop with the mode off.
    void apply_live(const std::string& when, const model::ReducedParams& design,
                    const std::string& user);
    model::ReducedParams configured_design() const;
    std::string in_use_text() const;

    const DaemonConfig& cfg_;
    RtLoop& rt_;
    HistoryBridge& history_;
    Intent& intent_;
    calibrate::Sequence* seq_;
    bool running_ = false;
    std::uint64_t awaited_run_ = 0;  // the sequence's run this start asked for
    double start_sent_t_s_ = 0.0;
    std::string started_by_;
    calibrate::Phase last_phase_ = calibrate::Phase::idle;
    std::optional<std::future<calibrate::Result>> fitting_;
    std::optional<calibrate::Result> pending_;
    std::string outcome_;  // how the last run ended
    std::optional<calibrate::Stored> stored_;
    std::string stored_problem_;
    std::string in_use_when_;  // the stored calibration the controllers run on ("": [design])
    model::ReducedParams in_use_design_;  // what they run on
    struct Offer {
        std::string when;  // "" for [design]
        model::ReducedParams design;
        std::uint64_t number = 0;  // the loop's number of the offer
        std::string by;
    };
    std::optional<Offer> offer_;  // built, waiting for the mode to be off
};

}  // namespace sprayd::daemon
