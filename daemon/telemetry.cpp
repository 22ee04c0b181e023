#include "telemetry.hpp"

#include <cmath>
#include <cstdio>

#include "history/export.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"
#include "units/round.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using units::round_to;

namespace {
std::string speed_source_label(std::uint32_t value) {
    return value == RtSample::kNoSpeedSource
               ? std::string("none")
               : std::string(speed::source_name(static_cast<speed::Source>(value)));
}
}  // namespace

Telemetry::Telemetry(const DaemonConfig& cfg, RtLoop& rt, TimeBase& clock, HistoryBridge& history,
                     Intent& intent, std::vector<std::string> controller_names)
    : cfg_(cfg),
      rt_(rt),
      clock_(clock),
      history_(history),
      intent_(intent),
      controller_names_(std::move(controller_names)) {
    latest_.setpoint_bar = intent.setpoint_bar;
    latest_.rate_lha = intent.rate_lha;
    latest_.controller = static_cast<std::uint8_t>(intent.controller);
}

void Telemetry::drain() {
    rt_.drain_samples([this](const RtSample& s) { take_sample(s); });
    history_.flush();
    rt_.drain_events([this](const RtEvent& e) { take_event(e); });
    history_.loop_losses(rt_.samples_dropped(), rt_.events_dropped(), latest_.t_s);
}

void Telemetry::take_sample(const RtSample& s) {
    if (!have_sample_) clock_.anchor(s.t_s);
    latest_ = s;
    have_sample_ = true;
    recent_pa_[recent_pos_] = s.pressure_pa;
    recent_pos_ = (recent_pos_ + 1) % recent_pa_.size();
    recent_n_ = std::min(recent_n_ + 1, recent_pa_.size());
    history_.sample(s);
}

void Telemetry::take_event(const RtEvent& e) {
    if (e.kind == RtEvent::Kind::speed_source_changed) {
        const std::string to = speed_source_label(e.value);
        log::notice("speed source is now " + to);
        events_.push_back({{"class", "speed_source"}, {"source", to}, {"time", clock_.iso(e.t_s)}});
        history_.record("speed_source", "sprayd", speed_source_, to, std::nullopt, e.t_s);
        speed_source_ = to;
        return;
    }
    if (e.kind == RtEvent::Kind::sections_by_scenario) {
        if (e.value != intent_.sections)
            history_.record("sections", "scenario", history::sections_label(intent_.sections),
                            history::sections_label(e.value), std::nullopt, e.t_s);
        intent_.sections = e.value;
        log::info("scenario switched sections to mask " + std::to_string(e.value));
        return;
    }
    const auto idx = static_cast<std::size_t>(e.alarm);
    const bool raised = e.kind == RtEvent::Kind::alarm_raised;
    if (raised) alarm_since_s_[idx] = e.t_s;
    const std::string code(control::alarm_code(e.alarm));
    const std::string message(control::alarm_message(e.alarm));
    const log::Fields fields{{"SPRAYD_EVENT", "alarm"},
                             {"SPRAYD_ALARM", code},
                             {"SPRAYD_ALARM_STATE", raised ? "raised" : "cleared"}};
    if (raised)
        log::warning("alarm " + code + ": " + message, fields);
    else
        log::notice("alarm " + code + " cleared", fields);
    history_.loop_alarm(code, raised, message, e.t_s);
    events_.push_back({{"class", "alarm"},
                       {"code", code},
                       {"state", raised ? "raised" : "cleared"},
                       {"time", clock_.iso(e.t_s)},
                       {"message", message}});
}

void Telemetry::fan_out(const std::list<std::shared_ptr<Session>>& sessions,
                        std::chrono::steady_clock::time_point now) {
    for (auto& ev : history_.take_events())
        events_.push_back(std::move(ev));
    std::vector<std::string> lines;
    for (const auto& ev : events_)
        lines.push_back(protocol::to_line(ev));
    events_.clear();
    std::string frame;
    // Sending may close a session (and edit the list): a copy, in storage kept from tick to tick.
    watchers_.assign(sessions.begin(), sessions.end());
    for (const auto& s : watchers_) {
        Watch& w = s->watch;
        if (w.hz <= 0) continue;
        for (const auto& l : lines)
            s->send(l);
        if (!have_sample_ || now < w.next_frame) continue;
        if (frame.empty()) frame = protocol::to_line(sample_json());
        w.next_frame += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / w.hz));
        if (w.next_frame < now) w.next_frame = now;
        s->send_frame(frame, now);
        if (w.left > 0 && --w.left == 0) w.hz = 0;
    }
    watchers_.clear();
}

double Telemetry::mean_pressure_pa() const {
    if (recent_n_ == 0) return latest_.pressure_pa;
    double sum = 0.0;
    for (std::size_t i = 0; i < recent_n_; ++i)
        sum += recent_pa_[i];
    return sum / static_cast<double>(recent_n_);
}

// The active set-point: in rate mode the one the rate asks for at this speed.
double Telemetry::setpoint_bar() const {
    const RtSample& s = latest_;
    return s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar;
}

json Telemetry::alarms_json() const {
    json a = json::array();
    for (std::size_t i = 0; i < control::kAlarmCount; ++i) {
        if (!(latest_.alarms & (1u << i))) continue;
        const auto al = static_cast<control::Alarm>(i);
        a.push_back({{"code", control::alarm_code(al)},
                     {"since", clock_.iso(alarm_since_s_[i])},
                     {"message", control::alarm_message(al)},
                     // A safety alarm whose condition has gone stays until `ack`.
                     {"active", (latest_.latched_alarms & (1u << i)) == 0}});
    }
    history_.add_soft_alarms(a);
    return a;
}

json Telemetry::sample_json() const {
    const RtSample& s = latest_;
    json alarms = json::array();
    for (std::size_t i = 0; i < control::kAlarmCount; ++i)
        if (s.alarms & (1u << i))
            alarms.push_back(control::alarm_code(static_cast<control::Alarm>(i)));
    history_.add_soft_alarm_codes(alarms);
    return {{"class", "sample"},
            {"t", round_to(s.t_s, 0.001)},
            {"mode", control::mode_name(s.mode)},
            {"pressure_bar", round_to(mean_pressure_pa() * 1e-5, 1e-4)},
            {"pressure_raw_bar", round_to(s.pressure_pa * 1e-5, 1e-4)},
            {"setpoint_bar", round_to(setpoint_bar(), 1e-4)},
            {"speed_kmh", round_to(s.speed_kmh, 1e-3)},
            {"valve_deg_est", round_to(s.valve_deg_est, 1e-4)},
            {"voltage_v", round_to(s.voltage_v, 1e-3)},
            {"sections", s.sections_requested},
            {"alarms", alarms}};
}

json Telemetry::status_json(std::size_t clients) const {
    const RtSample& s = latest_;
    json sections = json::array();
    for (int i = 0; i < cfg_.boom.sections; ++i)
        sections.push_back(((s.sections_requested >> i) & 1u) != 0);
    const auto lat = rt_.latency().summary();
    const Intent& g = intent_;
    json j = {
        {"time", clock_.iso(s.t_s)},
        {"uptime_s", round_to(s.t_s, 0.001)},
        {"mode", control::mode_name(s.mode)},
        {"regulating", s.regulating},
        {"pressure_bar", round_to(mean_pressure_pa() * 1e-5, 1e-4)},
        {"pressure_raw_bar", round_to(s.pressure_pa * 1e-5, 1e-4)},
        {"setpoint_bar", round_to(setpoint_bar(), 1e-4)},
        // What was asked (the loop takes it up within a period, the sample shows it after the
        // next drain): a status right after `set rate` shows the new one.
        {"pressure_setpoint_bar", g.setpoint_bar},
        {"target_rate_lha", g.rate_lha},
        {"actual_rate_lha", round_to(s.actual_rate_lha, 0.1)},
        {"area_ha", round_to(s.area_ha, 1e-4)},
        {"volume_l", round_to(s.volume_l, 0.01)},
        {"speed_filtered_kmh", round_to(s.speed_filtered_kmh, 1e-3)},
        {"speed_kmh", round_to(s.speed_kmh, 1e-3)},
        {"speed_source", speed_source_label(s.speed_source)},
        {"controller", controller_names_.at(s.controller)},
        {"controllers", controller_names_},
        {"gains", {{"E", g.E}, {"a", g.a}, {"hhat", g.hhat_s}, {"ud", g.ud}}},
        {"valve_deg_est", round_to(s.valve_deg_est, 1e-4)},
        {"voltage_v", round_to(s.voltage_v, 1e-3)},
        {"sections", sections},
        {"nozzles_open", s.nozzles_open},
        {"alarms", alarms_json()},
        {"plant", cfg_.backend},
        {"clients", clients},
        {"rt",
         {{"period_us", static_cast<int>(std::lround(rt_.period_s() * 1e6))},
          {"cycles", s.cycle},
          {"overruns", rt_.overruns()},
          {"latency_us",
           {{"p50", lat.p50}, {"p99", lat.p99}, {"p999", lat.p999}, {"max", lat.max}}}}},
    };
    if (!std::isnan(s.valve_deg_true)) j["valve_deg_sim"] = round_to(s.valve_deg_true, 1e-4);
    for (std::size_t i = 0; i < speed::kSourceCount; ++i)
        if (const SpeedSource* src = rt_.speed_source(static_cast<speed::Source>(i)))
            src->add_status(j);
    if (json h = history_.status_json(); !h.is_null()) j["history"] = std::move(h);
    if (auto job = history_.job_json(s)) j["job"] = std::move(*job);
    if (json pos = history_.position_json(); !pos.is_null()) j["position"] = std::move(pos);
    return j;
}

std::string Telemetry::systemd_status() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "mode %s, %.2f bar (set-point %.2f bar)%s",
                  std::string(control::mode_name(latest_.mode)).c_str(),
                  mean_pressure_pa() * 1e-5, setpoint_bar(), latest_.alarms ? ", ALARM" : "");
    return buf;
}

}  // namespace sprayd::daemon
