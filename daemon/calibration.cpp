#include "calibration.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "config/toml_reader.hpp"
#include "control/registry.hpp"
#include "history/schema.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"
#include "request_fields.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using protocol::Error;

namespace {

// A start the loop has not armed by then was lost (the loop takes commands every period).
constexpr double kStartWait_s = 2.0;
// The fits' nice value: below the io thread and the history writer.
constexpr int kFitNice = 10;

std::string now_iso() {
    return history::iso_ms(TimeBase::system_clock_ms());
}

// The figures a technician reads first, for the log and the history's event.
std::string summary(const calibrate::Result& r) {
    auto v = [](const char* k, const calibrate::Estimate& e) {
        return std::string(k) + "=" + (e.ok() ? config::format_number(e.value) : "refused");
    };
    return v("km_close", r.km_close) + " " + v("km_open", r.km_open) + " " +
           v("c0_close", r.c0_close) + " " + v("c1_close", r.c1_close) + " " +
           v("c0_open", r.c0_open) + " " + v("c1_open", r.c1_open) + " " +
           v("delay_close_s", r.delay_close_s) + " " + v("delay_open_s", r.delay_open_s) + " " +
           v("lag_s", r.lag_s) + " " + v("alpha", r.alpha) + " " + v("beta", r.beta) + " " +
           v("gamma", r.gamma) + " " + v("ripple_hz", r.ripple_hz);
}

json stored_json(const calibrate::Stored& s) {
    return {{"when", s.when}, {"by", s.by}, {"values", calibrate::to_json(s.result)}};
}

void set_all_designs(control::ControllerSettings& c, const model::ReducedParams& d) {
    c.paper_smc.design = c.paper_smc_tuned.design = c.pid.design = c.valvecal.design =
        c.sprayd.design = d;
}

json design_json(const model::ReducedParams& d) {
    return {{"km_deg_per_vs", d.km_deg_per_vs}, {"c0_v", d.c0_v},
            {"c1_v", d.c1_v},                   {"alpha", d.alpha},
            {"beta", d.beta},                   {"gamma_deg", d.gamma_deg},
            {"delay_closing_s", d.delay_closing_s},
            {"delay_opening_s", d.delay_opening_s}};
}

}  // namespace

std::string calibration_path(const DaemonConfig& cfg) {
    const std::filesystem::path db(cfg.database);
    return (db.has_parent_path() ? db.parent_path() : std::filesystem::path("."))
        .append("calibration.toml")
        .string();
}

std::string apply_stored_calibration(DaemonConfig& cfg) {
    const std::string path = calibration_path(cfg);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return "";
    try {
        const calibrate::Stored s = calibrate::load_stored(path);
        const model::ReducedParams configured = cfg.model.controllers.paper_smc.design;
        const model::ReducedParams d = calibrate::design_from(s.result, configured);
        cfg.design_configured = configured;
        set_all_designs(cfg.model.controllers, d);
        return "calibration of " + s.when + " by " + s.by + " (" + path +
               ") used over [design]: K_m " + config::format_number(d.km_deg_per_vs) +
               " deg/(V s), c0 " + config::format_number(d.c0_v) + " V, c1 " +
               config::format_number(d.c1_v) + " V, delays " +
               config::format_number(d.delay_closing_s) + "/" +
               config::format_number(d.delay_opening_s) + " s";
    } catch (const std::exception& e) {
        log::warning(std::string("calibration ignored, [design] used: ") + e.what());
        return "";
    }
}

Calibration::Calibration(const DaemonConfig& cfg, RtLoop& rt, HistoryBridge& history,
                         Intent& intent)
    : cfg_(cfg),
      rt_(rt),
      history_(history),
      intent_(intent),
      seq_(rt.calibration()),
      in_use_design_(cfg.model.controllers.paper_smc.design) {
    const std::string path = calibration_path(cfg);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return;
    try {
        stored_ = calibrate::load_stored(path);
        in_use_when_ = stored_->when;  // start-up applied it (apply_stored_calibration)
    } catch (const std::exception& e) {
        stored_problem_ = e.what();
    }
}

void Calibration::note(const std::string& what, const std::string& user,
                       std::optional<std::string> text, double t_s) {
    history_.record("calibration", user, std::nullopt, what, std::move(text), t_s);
}

json Calibration::plan_json() const {
    const auto& p = seq_->params();
    json phases = json::array();
    for (auto ph : {calibrate::Phase::ripple, calibrate::Phase::breakaway_close,
                    calibrate::Phase::breakaway_open, calibrate::Phase::speed,
                    calibrate::Phase::map, calibrate::Phase::breakaway_fine_close,
                    calibrate::Phase::breakaway_fine_open, calibrate::Phase::open_stop,
                    calibrate::Phase::approach, calibrate::Phase::back}) {
        const bool reference = ph == calibrate::Phase::open_stop ||
                               ph == calibrate::Phase::approach || ph == calibrate::Phase::back;
        if (reference && !p.open_stop) continue;
        phases.push_back(
            {{"phase", calibrate::phase_name(ph)}, {"measuring", calibrate::phase_measuring(ph)}});
    }
    return {{"phases", phases},
            {"min_bar", p.min_bar},
            {"max_bar", p.max_bar},
            {"max_s", p.max_s},
            {"voltage_max_v", p.voltage_max_v},
            {"open_stop", p.open_stop}};
}

json Calibration::start(const std::string& user, bool dry_run, const json& id, double t_s,
                        const json& latest) {
    if (running_ || fitting_)
        return protocol::error(id, Error::busy,
                               "a calibration is already running; abort it first "
                               "(sprayctl calibrate shows it, Ctrl-C aborts)");
    const auto& p = seq_->params();
    const double bar = latest.value("pressure_bar", 0.0);
    for (const auto& a : latest.value("alarms", json::array())) {
        const std::string code = a.value("code", "");
        if (code == "overpressure" || code.rfind("pressure_", 0) == 0)
            return protocol::error(id, Error::wrong_mode,
                                   "alarm " + code +
                                       " is active; calibrate needs a clean pressure signal and "
                                       "no overpressure: clear it first (see status)");
    }
    if (bar < p.min_bar || bar > p.max_bar)
        return protocol::error(
            id, Error::wrong_mode,
            "the pressure is " + config::format_number(std::round(bar * 1000.0) / 1000.0) +
                " bar; calibrate starts within [calibrate] min_bar to max_bar (" +
                config::format_number(p.min_bar) + " to " + config::format_number(p.max_bar) +
                " bar): bring it there (pressure mode or jog), then start again");
    json plan = plan_json();
    if (dry_run) return with_id({{"dry_run", true}, {"plan", plan}}, id);
    const int n = cfg_.boom.sections;
    const std::uint32_t all = n >= 32 ? ~0u : ((1u << n) - 1u);
    if (!rt_.push_command({RtCommand::Kind::calibrate_start, all, 0, 0, 0}))
        return protocol::error(id, Error::busy, "the control loop is busy; try again");
    running_ = true;
    awaited_run_ = seq_->runs_armed() + 1;  // the loop is not calibrating: nothing arms meanwhile
    start_sent_t_s_ = t_s;
    started_by_ = user;
    last_phase_ = calibrate::Phase::idle;
    pending_.reset();
    outcome_.clear();
    intent_.mode = control::Mode::off;  // where the sequence leaves it
    note("started", user, std::nullopt, t_s);
    log::info("calibration started by " + user);
    return with_id({{"ok", true}, {"started", true}, {"plan", plan}}, id);
}

json Calibration::handle(const std::string& user, const json& req, const json& id, double t_s,
                         const json& latest) {
    if (seq_ == nullptr)
        return protocol::error(id, Error::busy, "this sprayd has no calibration sequence");
    json err;
    std::string action;
    const std::string actions = "start, abort, confirm, discard, show, forget";
    if (!need_string(req, "action", action, err, id, actions)) return err;
    if (action == "start") {
        bool dry = false;
        if (!optional_flag(req, "dry_run", dry, err, id)) return err;
        return start(user, dry, id, t_s, latest);
    }
    if (action == "abort") {
        if (!running_)
            return protocol::error(id, Error::bad_value, "no calibration is running");
        rt_.push_command({RtCommand::Kind::calibrate_abort,
                          static_cast<std::uint32_t>(calibrate::AbortReason::operator_request), 0,
                          0, 0});
        return with_id({{"ok", true}, {"aborting", true}}, id);
    }
    if (action == "show") {
        json j = status_json();
        return with_id(j, id);
    }
    if (action == "confirm") {
        if (!pending_)
            return protocol::error(id, Error::bad_value,
                                   "no result waits for confirmation; run calibrate first");
        calibrate::Stored s{*pending_, now_iso(), user};
        const std::string path = calibration_path(cfg_), tmp = path + ".new";
        {
            std::ofstream out(tmp, std::ios::trunc);
            out << calibrate::to_toml(s);
            if (!out.flush())
                return protocol::error(id, Error::busy,
                                       "cannot write " + tmp + "; check the state directory");
        }
        std::error_code ec;
        std::filesystem::rename(tmp, path, ec);
        if (ec)
            return protocol::error(id, Error::busy,
                                   "cannot write " + path + ": " + ec.message());
        stored_ = s;
        stored_problem_.clear();
        pending_.reset();
        outcome_ = "kept: stored in " + path;
        note("confirmed", user, summary(s.result), t_s);
        log::info("calibration confirmed by " + user + ", stored in " + path + ": " +
                  summary(s.result));
        apply_live(s.when, calibrate::design_from(s.result, configured_design()), user);
        return with_id({{"ok", true},
                        {"stored", path},
                        {"takes_effect", in_use_text()},
                        {"calibration", stored_json(s)}},
                       id);
    }
    if (action == "discard") {
        if (!pending_)
            return protocol::error(id, Error::bad_value, "no result waits for confirmation");
        pending_.reset();
        outcome_ = "discarded by " + user;
        note("discarded", user, std::nullopt, t_s);
        return with_id({{"ok", true}, {"discarded", true}}, id);
    }
    if (action == "forget") {
        const std::string path = calibration_path(cfg_);
        std::error_code ec;
        const bool had = std::filesystem::remove(path, ec);
        if (ec) return protocol::error(id, Error::busy, "cannot remove " + path + ": " + ec.message());
        stored_.reset();
        stored_problem_.clear();
        if (had) note("forgotten", user, std::nullopt, t_s);
        if (!in_use_when_.empty() || offer_) apply_live("", configured_design(), user);
        return with_id({{"ok", true}, {"forgotten", had}, {"takes_effect", in_use_text()}}, id);
    }
    return protocol::error(id, Error::bad_value,
                           "action \"" + action + "\" is not one of " + actions);
}

void Calibration::abort_for(const std::string& request, const std::string& user, double t_s) {
    if (!running_) return;
    rt_.push_command({RtCommand::Kind::calibrate_abort,
                      static_cast<std::uint32_t>(calibrate::AbortReason::write_request), 0, 0, 0});
    note("aborting", user, "by the request " + request, t_s);
}

void Calibration::poll(double t_s) {
    rt_.free_retired_controllers();
    if (offer_ && rt_.controllers_taken() == offer_->number) {
        in_use_when_ = offer_->when;
        in_use_design_ = offer_->design;
        const std::string what =
            in_use_when_.empty() ? "[design]" : "the calibration of " + in_use_when_;
        note("applied", offer_->by, "the controllers run on " + what, t_s);
        log::info("the controllers run on " + what + " from now");
        offer_.reset();
    }
    if (fitting_ && fitting_->wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        pending_ = fitting_->get();
        fitting_.reset();
        outcome_ = "done: confirm to keep it, or discard";
        note("measured", started_by_, summary(*pending_), t_s);
        log::info("calibration measured: " + summary(*pending_));
    }
    if (!running_) return;
    if (seq_->runs_armed() < awaited_run_) {  // the loop has not begun it: state() is the last run's
        if (t_s - start_sent_t_s_ > kStartWait_s) {
            running_ = false;
            intent_.mode = control::Mode::off;
            outcome_ = "not started: the control loop did not take it up; try again";
            note("aborted", started_by_, outcome_, t_s);
            log::warning("calibration " + outcome_);
        }
        return;
    }
    const calibrate::RunState st = seq_->state();
    const calibrate::Phase ph = seq_->phase();
    if (st == calibrate::RunState::running && ph != last_phase_) {
        last_phase_ = ph;
        note("phase " + std::string(calibrate::phase_name(ph)), started_by_,
             std::string(calibrate::phase_measuring(ph)), t_s);
    }
    if (st == calibrate::RunState::aborted) {
        running_ = false;
        outcome_ = std::string(calibrate::abort_text(seq_->abort_reason()));
        intent_.mode = control::Mode::off;
        note("aborted", started_by_, outcome_, t_s);
        log::warning("calibration " + outcome_ + "; the valve holds, mode off");
    } else if (st == calibrate::RunState::done) {
        running_ = false;
        intent_.mode = control::Mode::off;
        outcome_ = "fitting";
        const calibrate::Sequence* seq = seq_;
        const model::ReducedParams design = configured_design();
        // The fits take seconds (15-40 s of CPU on the simulated population's plants, on every
        // core): off the io thread, and below it (nice 10; on Linux a thread's own, and the
        // fits' threads take it over), so that the socket and the history keep their pace.
        // The record stays untouched until the next start, which waits for it.
        fitting_ = std::async(std::launch::async, [seq, design] {
            (void)setpriority(PRIO_PROCESS, 0, kFitNice);
            return calibrate::identify(seq->record(), design);
        });
    }
}

json Calibration::status_json() const {
    json j = json::object();
    if (seq_ == nullptr) return j;
    std::string state = running_ ? "running" : (fitting_ ? "fitting" : "idle");
    j["state"] = state;
    if (running_) {
        j["phase"] = calibrate::phase_name(seq_->phase());
        j["measuring"] = calibrate::phase_measuring(seq_->phase());
        j["percent"] = std::round(seq_->percent() * 10.0) / 10.0;
        j["elapsed_s"] = std::round(seq_->elapsed_s() * 10.0) / 10.0;
        j["by"] = started_by_;
    }
    if (!outcome_.empty()) j["outcome"] = outcome_;
    if (pending_) j["pending"] = calibrate::to_json(*pending_);
    if (stored_) {
        json s = stored_json(*stored_);
        s["in_use"] = !in_use_when_.empty() && in_use_when_ == stored_->when;
        j["stored"] = s;
    }
    if (!stored_problem_.empty()) j["stored_problem"] = stored_problem_;
    j["design"] = design_json(in_use_design_);  // what the controllers run on
    j["design_in_use"] =
        in_use_when_.empty() ? "[design]" : "calibration of " + in_use_when_;
    if (offer_)
        j["applying"] = {
            {"design", offer_->when.empty() ? "[design]" : "calibration of " + offer_->when},
            {"when", "the mode is off"}};
    return j;
}

model::ReducedParams Calibration::configured_design() const {
    return cfg_.design_configured.value_or(cfg_.model.controllers.paper_smc.design);
}

std::string Calibration::in_use_text() const {
    if (!offer_) return "now";
    if (intent_.mode == control::Mode::off) return "now: the mode is off";
    return "when the mode is next off (it is " + std::string(control::mode_name(intent_.mode)) +
           "): the controller in charge is not changed under way";
}

void Calibration::apply_live(const std::string& when, const model::ReducedParams& design,
                             const std::string& user) {
    // The same controllers as at start-up (main.cpp), on the new design, with the operator's
    // gains; built here, off the loop.
    control::ControllerSettings settings = cfg_.model.controllers;
    set_all_designs(settings, design);
    std::vector<std::unique_ptr<control::Controller>> set;
    for (auto n : control::controller_names())
        set.push_back(control::make_controller(n, settings, cfg_.period_s));
    for (auto& c : set)
        c->set_gains({intent_.E, intent_.a, intent_.hhat_s});
    const std::uint64_t number = rt_.offer_controllers(
        std::move(set), design, cfg_.boom.sections * cfg_.boom.nozzles_per_section);
    offer_ = Offer{when, design, number, user};
    intent_.ud = settings.paper_smc.u_d();  // (29) on the new design
}

}  // namespace sprayd::daemon
