#include "history_bridge.hpp"

#include <cmath>

#include "config/settings.hpp"
#include "history/schema.hpp"
#include "log.hpp"
#include "record/job_data.hpp"
#include "units/round.hpp"
#include "version.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using units::round_to;

// The restored job's record (field, crop, operator, products...), as stored at its start.
void HistoryBridge::restore_record(Job& job, const std::string& database) {
    try {
        history::Db db = history::open_read_only(database);
        job.record = record::load_job_record(db, job.restored_id).record;
    } catch (const std::exception& e) {
        log::warning(std::string("job restored without its record: ") + e.what());
    }
}

HistoryBridge::HistoryBridge(const DaemonConfig& cfg, history::Writer* hist,
                             const TimeBase& clock)
    : cfg_(cfg), hist_(hist), clock_(clock) {
    auto every = static_cast<std::uint64_t>(std::lround(1.0 / (cfg.history.sample_hz * cfg.period_s)));
    if (every == 0) every = 1;
    every_s_ = static_cast<double>(every) * cfg.period_s;
    if (hist_ != nullptr && hist_->restored().open_job) {
        const auto& j = *hist_->restored().open_job;
        job_ = Job{j.name, j.started_ms, {}, j.id, {}};
        job_->record.name = j.name;
        restore_record(*job_, cfg.database);
        job_->totals.base_area_ha = j.area_ha;
        job_->totals.base_volume_l = j.volume_l;
    }
}

void HistoryBridge::set_record(RecordBridge* r) {
    record_ = r;
    if (record_ != nullptr && job_ && job_->restored_id != 0) record_->job_restored(job_->restored_id);
}

void HistoryBridge::sample(const RtSample& s) {
    if (job_) job_->totals.see(s.area_ha, s.volume_l);
    if (record_ != nullptr) record_->sample(s, job_.has_value());
    if (hist_ == nullptr) return;
    p_sum_pa_ += s.pressure_pa;
    ++p_n_;
    // Stored on a time grid, not by period count: a missed period must not skip a sample.
    if (s.t_s + 1e-9 < next_t_s_) return;
    next_t_s_ = (std::floor(s.t_s / every_s_ + 1e-9) + 1.0) * every_s_;
    // The pressure stored is the mean over the periods since the last stored sample: the
    // ripple is averaged, not aliased.
    history::SampleRow r;
    r.t_ms = clock_.ms(s.t_s);
    r.pressure_bar = p_sum_pa_ / static_cast<double>(p_n_) * 1e-5;
    r.setpoint_bar = s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar;
    r.speed_kmh = s.speed_kmh;
    r.valve_deg = s.valve_deg_est;
    r.voltage_v = s.voltage_v;
    r.mode = static_cast<int>(s.mode);
    r.sections = s.sections_requested;
    r.target_rate_lha = s.rate_lha;
    r.actual_rate_lha = s.actual_rate_lha;
    r.area_ha_total = s.area_ha;
    r.volume_l_total = s.volume_l;
    rows_.push_back(r);
    p_sum_pa_ = 0.0;
    p_n_ = 0;
}

void HistoryBridge::flush() {
    if (record_ != nullptr) record_->flush();
    if (hist_ == nullptr || rows_.empty()) return;
    hist_->add_samples(rows_);
    rows_.clear();
}

void HistoryBridge::record(const std::string& kind, const std::string& actor,
                           std::optional<std::string> old_value,
                           std::optional<std::string> new_value, std::optional<std::string> note,
                           double t_s) {
    const std::int64_t t = clock_.ms(t_s);
    json j = {{"class", "event"}, {"time", history::iso_ms(t)}, {"kind", kind}, {"actor", actor}};
    if (old_value) j["old"] = *old_value;
    if (new_value) j["new"] = *new_value;
    if (note) j["note"] = *note;
    to_watchers_.push_back(std::move(j));
    if (hist_ != nullptr)
        hist_->add_event(
            {t, kind, actor, std::move(old_value), std::move(new_value), std::move(note)});
}

void HistoryBridge::remember(const std::string& key, const std::string& value, double t_s) {
    if (hist_ != nullptr) hist_->set_state(key, value, clock_.ms(t_s));
}

void HistoryBridge::loop_alarm(const std::string& code, bool raised, const std::string& message,
                               double t_s) {
    if (hist_ != nullptr) {
        if (raised)
            hist_->alarm_raised(code, clock_.ms(t_s), message);
        else
            hist_->alarm_cleared(code, clock_.ms(t_s));
    }
    record("alarm", "safety", std::nullopt, code + (raised ? " raised" : " cleared"),
           std::nullopt, t_s);
}

void HistoryBridge::set_soft_alarm(std::size_t i, bool on, const std::string& message,
                                   double t_s) {
    SoftAlarm& a = soft_[i];
    if (on) a.message = message;
    if (a.active == on) return;
    a.active = on;
    if (on) a.since_s = t_s;
    const std::int64_t t = clock_.ms(t_s);
    const log::Fields fields{{"SPRAYD_EVENT", "alarm"},
                             {"SPRAYD_ALARM", a.code},
                             {"SPRAYD_ALARM_STATE", on ? "raised" : "cleared"}};
    if (on)
        log::warning(std::string("alarm ") + a.code + ": " + message, fields);
    else
        log::notice(std::string("alarm ") + a.code + " cleared", fields);
    to_watchers_.push_back({{"class", "alarm"},
                            {"code", a.code},
                            {"state", on ? "raised" : "cleared"},
                            {"time", history::iso_ms(t)},
                            {"message", a.message}});
    if (hist_ != nullptr) {
        if (on)
            hist_->alarm_raised(a.code, t, message);
        else
            hist_->alarm_cleared(a.code, t);
    }
}

void HistoryBridge::loop_losses(std::uint64_t samples, std::uint64_t events, double t_s) {
    if (samples == samples_lost_ && events == events_lost_) return;
    if (t_s >= lost_until_s_)  // once a minute at most: the alarm's message keeps the count
        log::warning("history: the io thread fell behind the loop: " +
                     std::to_string(samples - samples_lost_) + " samples and " +
                     std::to_string(events - events_lost_) + " events lost");
    samples_lost_ = samples;
    events_lost_ = events;
    lost_until_s_ = t_s + kLossShown_s;
}

void HistoryBridge::check(std::chrono::steady_clock::time_point now, double t_s) {
    if (hist_ == nullptr || now < next_check_) return;
    next_check_ = now + std::chrono::milliseconds(250);
    const auto h = hist_->status();
    const bool failing = !h.open || !h.ok;
    if (failing) {
        set_soft_alarm(kFailing, true,
                       "History not being written (" + h.problem + "). Control goes on; " +
                           std::to_string(h.rows_dropped) + " rows lost so far, " +
                           std::to_string(h.backlog) + " waiting.",
                       t_s);
    } else if (t_s < lost_until_s_) {
        set_soft_alarm(kFailing, true,
                       "The io thread fell behind the control loop: " +
                           std::to_string(samples_lost_) + " samples and " +
                           std::to_string(events_lost_) +
                           " events never reached the history. Control goes on.",
                       t_s);
    } else if (soft_[kFailing].active) {
        log::notice("history: writing again; " + std::to_string(h.rows_dropped) +
                    " rows were lost in all");
        set_soft_alarm(kFailing, false, "", t_s);
    }
    if (h.rows_dropped > dropped_reported_ && !failing) {
        log::warning("history: " + std::to_string(h.rows_dropped - dropped_reported_) +
                     " rows dropped");
        dropped_reported_ = h.rows_dropped;
    }
    if (soft_[kReset].active && t_s > reset_alarm_until_s_)
        set_soft_alarm(kReset, false, "", t_s);
}

void HistoryBridge::add_soft_alarm_codes(json& list) const {
    for (const auto& a : soft_)
        if (a.active) list.push_back(a.code);
}

void HistoryBridge::add_soft_alarms(json& list) const {
    for (const auto& a : soft_)
        if (a.active)
            list.push_back(
                {{"code", a.code}, {"since", clock_.iso(a.since_s)}, {"message", a.message}});
}

json HistoryBridge::job_start(const std::string& name, const std::string& actor,
                              const RtSample& latest, bool have_sample) {
    history::JobRecord rec;
    rec.name = name;
    return job_start(rec, actor, latest, have_sample);
}

json HistoryBridge::job_start(const history::JobRecord& rec, const std::string& actor,
                              const RtSample& latest, bool have_sample) {
    const std::string& name = rec.name;
    std::optional<std::string> before;
    if (job_) before = job_->name;
    if (job_ && record_ != nullptr) record_->job_stopped();
    job_ = Job{name, clock_.ms(latest.t_s), {}, 0, rec};
    if (have_sample) job_->totals.see(latest.area_ha, latest.volume_l);
    if (record_ != nullptr) record_->job_started();
    if (hist_ != nullptr) hist_->job_start(rec, job_->started_ms);
    record("job", actor, before, name, "started", latest.t_s);
    log::info("job \"" + name + "\" started by " + actor,
              {{"SPRAYD_EVENT", "job_start"}, {"SPRAYD_JOB", name}, {"SPRAYD_ACTOR", actor}});
    return *job_json(latest);
}

std::optional<json> HistoryBridge::job_stop(const std::string& actor, const RtSample& latest) {
    if (!job_) return std::nullopt;
    if (record_ != nullptr) record_->job_stopped();
    json sum = *job_json(latest);
    if (hist_ != nullptr) hist_->job_stop(clock_.ms(latest.t_s));
    record("job", actor, job_->name, std::nullopt,
           "stopped: " + config::format_number(sum["area_ha"].get<double>()) + " ha, " +
               config::format_number(sum["volume_l"].get<double>()) + " L",
           latest.t_s);
    log::info("job \"" + job_->name + "\" stopped by " + actor,
              {{"SPRAYD_EVENT", "job_stop"}, {"SPRAYD_JOB", job_->name}, {"SPRAYD_ACTOR", actor}});
    job_.reset();
    return sum;
}

std::optional<json> HistoryBridge::job_json(const RtSample& latest) const {
    if (!job_) return std::nullopt;
    json j = {{"name", job_->name},
              {"started", history::iso_ms(job_->started_ms)},
              {"area_ha", round_to(job_->totals.area_ha(latest.area_ha), 1e-4)},
              {"volume_l", round_to(job_->totals.volume_l(latest.volume_l), 0.01)},
              {"area_from", "speed x width"}};
    if (record_ != nullptr && record_->has_coverage()) {
        const auto t = record_->totals();
        j["area_ha"] = round_to(t.area_ha, 1e-4);
        j["volume_l"] = round_to(t.volume_l, 0.01);
        j["overlap_ha"] = round_to(t.overlap_ha, 1e-4);
        j["gaps_ha"] = round_to(t.gaps_ha, 1e-4);
        j["area_from"] = "coverage";
    }
    const auto& r = job_->record;
    if (r.field) j["field"] = *r.field;
    if (r.crop) j["crop"] = *r.crop;
    if (r.operator_name) j["operator"] = *r.operator_name;
    if (r.water_lha) j["water_lha"] = *r.water_lha;
    if (r.note) j["note"] = *r.note;
    if (!r.products.empty()) {
        json products = json::array();
        for (const auto& p : r.products)
            products.push_back({{"name", p.name}, {"dose", p.dose}, {"unit", p.unit}});
        j["products"] = std::move(products);
    }
    return j;
}

json HistoryBridge::position_json() const {
    return record_ != nullptr ? record_->position_json() : json(nullptr);
}

json HistoryBridge::status_json() const {
    if (hist_ == nullptr) return nullptr;
    const auto h = hist_->status();
    json j = {{"path", h.path},
              {"ok", h.open && h.ok},
              {"rows_written", h.rows_written},
              {"rows_dropped", h.rows_dropped},
              {"samples_dropped", samples_lost_},
              {"events_dropped", events_lost_},
              {"backlog", h.backlog},
              {"sample_hz", cfg_.history.sample_hz}};
    if (!h.problem.empty()) j["problem"] = h.problem;
    // The background check of the file (PRAGMA quick_check): running, ok, damaged, stopped.
    if (!h.check.empty()) j["integrity_check"] = h.check;
    return j;
}

void HistoryBridge::record_startup(const std::vector<std::string>& restored) {
    std::string note;
    for (const auto& r : restored)
        note += (note.empty() ? "restored " : ", ") + r;
    record("startup", "startup", std::nullopt, "sprayd " + std::string(release()),
           note.empty() ? std::nullopt : std::optional<std::string>(note), 0.0);
    record("mode", "startup", std::nullopt, "off", std::nullopt, 0.0);
    if (hist_ == nullptr) return;
    const auto h = hist_->status();
    if (h.set_aside_as) {
        const std::string msg = "The history database was damaged; it was set aside as " +
                                *h.set_aside_as + " and a new one started.";
        record("history", "sprayd", std::nullopt, "new database", msg, 0.0);
        reset_alarm_until_s_ = 600.0;  // shown for the first 10 minutes
        set_soft_alarm(kReset, true, msg, 0.0);
    }
}

void HistoryBridge::record_shutdown(control::Mode mode, double t_s) {
    record("shutdown", "sprayd", std::string(control::mode_name(mode)),
           "valve holding, sections closed", std::nullopt, t_s);
}

std::vector<json> HistoryBridge::take_events() {
    std::vector<json> out;
    out.swap(to_watchers_);
    return out;
}

}  // namespace sprayd::daemon
