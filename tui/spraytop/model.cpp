#include "model.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "units.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {

// The daemon leaves fields out rather than sending null; a missing or mistyped field keeps what
// spraytop had, so a newer or older daemon never makes it throw.
double number(const json& j, const char* key, double fallback) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}
std::string text(const json& j, const char* key, const std::string& fallback = "") {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}
bool boolean(const json& j, const char* key, bool fallback) {
    const auto it = j.find(key);
    return it != j.end() && it->is_boolean() ? it->get<bool>() : fallback;
}
// Event values may come as strings or numbers.
std::string value_text(const json& j, const char* key) {
    const auto it = j.find(key);
    if (it == j.end()) return "";
    if (it->is_string()) return it->get<std::string>();
    return it->dump();
}

// The kinds the daemon records itself once it has a history; spraytop then stops deriving them.
bool daemon_records(const std::string& kind) {
    return kind == "setpoint" || kind == "rate" || kind == "gains" || kind == "mode" ||
           kind == "sections" || kind == "controller" || kind == "alarm" || kind == "speed_source";
}

void add_event(Model& model, Event event) {
    if (event.clock.empty()) event.clock = clock_text(event.epoch_s);
    // Newest first; a daemon event may arrive a little out of order with the local ones.
    auto at = std::find_if(model.events.begin(), model.events.end(),
                           [&](const Event& e) { return e.epoch_s <= event.epoch_s; });
    model.events.insert(at, std::move(event));
    while (model.events.size() > kEventsKept)
        model.events.pop_back();
}

void add_local_event(Model& model, const Now& now, const std::string& kind, std::string old_value,
                     std::string new_value, std::string what = "") {
    if (model.history_state == HistoryState::available && daemon_records(kind)) return;
    Event e;
    e.epoch_s = now.epoch_s;
    e.kind = kind;
    e.old_value = std::move(old_value);
    e.new_value = std::move(new_value);
    e.text = std::move(what);
    add_event(model, std::move(e));
}

std::string number_text(double v) {
    return format("%g", v);
}

void alarm_raised(Model& model, const std::string& code, const std::string& message,
                  const std::string& since, const Now& now) {
    for (auto& a : model.alarms) {
        if (a.code != code) continue;
        if (!message.empty()) a.message = message;
        if (!since.empty()) a.since = since;
        return;
    }
    model.alarms.push_back({code, message, since, false});
    model.new_alarm = true;
    add_local_event(model, now, "alarm", "", "", "alarm " + code + " raised");
}

void alarm_cleared(Model& model, const std::string& code, const Now& now) {
    const auto it = std::find_if(model.alarms.begin(), model.alarms.end(),
                                 [&](const ActiveAlarm& a) { return a.code == code; });
    if (it == model.alarms.end()) return;
    model.alarms.erase(it);
    add_local_event(model, now, "alarm", "", "", "alarm " + code + " cleared");
}

void trim_live(Model& model) {
    if (model.live.empty()) return;
    const double oldest = model.live.back().time_s - kLiveKeep_s;
    while (!model.live.empty() && model.live.front().time_s < oldest)
        model.live.pop_front();
}

}  // namespace

std::string clock_text(double epoch_s) {
    const std::time_t seconds = static_cast<std::time_t>(std::floor(epoch_s));
    std::tm parts{};
    localtime_r(&seconds, &parts);
    char buffer[16];
    std::strftime(buffer, sizeof buffer, "%H:%M:%S", &parts);
    return buffer;
}

std::string clock_with_zone_text(double epoch_s) {
    const std::time_t seconds = static_cast<std::time_t>(std::floor(epoch_s));
    std::tm parts{};
    localtime_r(&seconds, &parts);
    char buffer[48];
    std::strftime(buffer, sizeof buffer, "%H:%M:%S %Z", &parts);
    return buffer;
}

std::optional<double> parse_iso_time(const std::string& s) {
    std::tm parts{};
    int year = 0, month = 0, day = 0, hour = 0, minute = 0;
    double second = 0.0;
    if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%lfZ", &year, &month, &day, &hour, &minute,
                    &second) != 6)
        return std::nullopt;
    parts.tm_year = year - 1900;
    parts.tm_mon = month - 1;
    parts.tm_mday = day;
    parts.tm_hour = hour;
    parts.tm_min = minute;
    parts.tm_sec = 0;
    return static_cast<double>(timegm(&parts)) + second;
}

std::string sections_text(const std::vector<bool>& sections) {
    std::string out;
    std::size_t i = 0;
    while (i < sections.size()) {
        if (!sections[i]) {
            ++i;
            continue;
        }
        std::size_t j = i;
        while (j + 1 < sections.size() && sections[j + 1])
            ++j;
        if (!out.empty()) out += ' ';
        out += std::to_string(i + 1);
        if (j > i) out += "-" + std::to_string(j + 1);
        i = j + 1;
    }
    return out.empty() ? "none" : out;
}

void change_mode(Model& model, const std::string& mode, const Now& now) {
    if (mode.empty() || mode == model.mode) return;
    if (!model.mode.empty()) add_local_event(model, now, "mode", model.mode, mode);
    model.mode = mode;
}

void change_sections(Model& model, std::vector<bool> sections, const Now& now) {
    if (sections == model.sections) return;
    if (!model.sections.empty())
        add_local_event(model, now, "sections", sections_text(model.sections),
                        sections_text(sections));
    model.sections = std::move(sections);
}

void change_pressure_setpoint(Model& model, double bar, const Now& now) {
    if (model.have_status && bar != model.pressure_setpoint_bar)
        add_local_event(model, now, "setpoint", number_text(model.pressure_setpoint_bar),
                        number_text(bar));
    model.pressure_setpoint_bar = bar;
}

void change_target_rate(Model& model, double lha, const Now& now) {
    if (model.have_status && lha != model.target_rate_lha)
        add_local_event(model, now, "rate", number_text(model.target_rate_lha), number_text(lha));
    model.target_rate_lha = lha;
}

void change_gains(Model& model, double E, double a, double hhat, const Now& now) {
    if (model.have_status && (E != model.gain_E || a != model.gain_a || hhat != model.gain_hhat))
        add_local_event(model, now, "gains",
                        format("E=%g a=%g hhat=%g", model.gain_E, model.gain_a, model.gain_hhat),
                        format("E=%g a=%g hhat=%g", E, a, hhat));
    model.gain_E = E;
    model.gain_a = a;
    model.gain_hhat = hhat;
}

void change_controller(Model& model, const std::string& controller, const Now& now) {
    if (controller.empty() || controller == model.controller) return;
    if (model.have_status && !model.controller.empty())
        add_local_event(model, now, "controller", model.controller, controller);
    model.controller = controller;
}

void on_connected(Model& model, const json& banner, const Now& now) {
    Event e;
    e.epoch_s = now.epoch_s;
    e.kind = "link";
    e.text = model.ever_connected ? "reconnected to sprayd" : "connected to sprayd";
    add_event(model, std::move(e));
    model.link = Link::connected;
    model.link_error.clear();
    model.link_changed_s = now.monotonic_s;
    model.last_message_s = now.monotonic_s;
    model.attempts = 0;
    model.ever_connected = true;
    model.release = text(banner, "release");
    model.plant = text(banner, "plant");
    model.user = text(banner, "user");
    model.writable = boolean(banner, "writable", false);
    model.refused_as_read_only = false;
    model.have_sample_offset = false;  // a restarted daemon counts `t` from 0 again
    model.rt.recent.clear();           // ... and its missed periods: the last minute starts anew
    model.history_state = HistoryState::unknown;
}

void on_connection_failed(Model& model, const std::string& why, const Now& now) {
    if (model.link == Link::connected) {
        Event e;
        e.epoch_s = now.epoch_s;
        e.kind = "link";
        e.text = "lost the connection to sprayd";
        add_event(model, std::move(e));
    }
    if (model.link != Link::disconnected) model.link_changed_s = now.monotonic_s;
    model.link = Link::disconnected;
    model.link_error = why;
    ++model.attempts;
    model.have_status = false;
}

void apply_message(Model& model, const json& message, const Now& now) {
    if (!message.is_object()) return;
    model.last_message_s = now.monotonic_s;
    const std::string cls = text(message, "class");
    if (cls == "status")
        apply_status(model, message, now);
    else if (cls == "sample")
        apply_sample(model, message, now);
    else if (cls == "alarm")
        apply_alarm(model, message, now);
    else if (cls == "speed_source")
        apply_speed_source(model, message, now);
    else if (cls == "event")
        apply_event(model, message, now);
    else if (cls == "history")
        apply_history(model, message, now);
    else if (cls == "job_map")
        apply_job_map(model.record, message);
}

void apply_limits(Limits& l, const json& status) {
    const auto it = status.find("limits");
    if (it == status.end() || !it->is_object()) return;
    if (const auto p = it->find("setpoint_bar"); p != it->end() && p->is_object()) {
        l.setpoint_min_bar = number(*p, "min", l.setpoint_min_bar);
        l.setpoint_max_bar = number(*p, "max", l.setpoint_max_bar);
    }
    if (const auto r = it->find("rate_lha"); r != it->end() && r->is_object()) {
        l.rate_min_lha = number(*r, "min", l.rate_min_lha);
        l.rate_max_lha = number(*r, "max", l.rate_max_lha);
    }
    l.nudge_pct = number(*it, "nudge_pct", l.nudge_pct);
}

void apply_status(Model& model, const json& s, const Now& now) {
    if (const auto c = s.find("calibration"); c != s.end()) model.calibration = *c;
    change_mode(model, text(s, "mode", model.mode), now);
    model.regulating = boolean(s, "regulating", model.regulating);
    model.pressure_bar = number(s, "pressure_bar", model.pressure_bar);
    model.setpoint_bar = number(s, "setpoint_bar", model.setpoint_bar);

    change_pressure_setpoint(model, number(s, "pressure_setpoint_bar", model.pressure_setpoint_bar),
                             now);
    change_target_rate(model, number(s, "target_rate_lha", model.target_rate_lha), now);

    model.actual_rate_lha = number(s, "actual_rate_lha", model.actual_rate_lha);
    model.speed_kmh = number(s, "speed_kmh", model.speed_kmh);
    model.speed_source = text(s, "speed_source", model.speed_source);
    model.valve_deg_est = number(s, "valve_deg_est", model.valve_deg_est);
    model.voltage_v = number(s, "voltage_v", model.voltage_v);
    if (s.contains("valve_deg_sim"))
        model.valve_deg_sim = number(s, "valve_deg_sim", 0.0);
    else
        model.valve_deg_sim.reset();
    if (const auto it = s.find("sections"); it != s.end() && it->is_array()) {
        std::vector<bool> sections;
        for (const auto& v : *it)
            sections.push_back(v.is_boolean() && v.get<bool>());
        change_sections(model, std::move(sections), now);
    }
    model.sections_open = model.sections;  // a daemon that does not say: as requested
    if (const auto it = s.find("sections_open"); it != s.end() && it->is_array()) {
        model.sections_open.clear();
        for (const auto& v : *it)
            model.sections_open.push_back(v.is_boolean() && v.get<bool>());
    }
    model.nozzles_open = static_cast<int>(number(s, "nozzles_open", model.nozzles_open));
    apply_limits(model.limits, s);
    if (const auto it = s.find("job"); it != s.end() && it->is_object())
        model.job = Job{text(*it, "name"), text(*it, "started"), number(*it, "area_ha", 0.0),
                        number(*it, "volume_l", 0.0)};
    else
        model.job.reset();
    apply_record_status(model.record, s);
    model.area_ha = number(s, "area_ha", model.area_ha);
    model.volume_l = number(s, "volume_l", model.volume_l);

    change_controller(model, text(s, "controller", model.controller), now);
    if (const auto it = s.find("controllers"); it != s.end() && it->is_array()) {
        model.controllers.clear();
        for (const auto& v : *it)
            if (v.is_string()) model.controllers.push_back(v.get<std::string>());
    }
    if (const auto it = s.find("gains"); it != s.end() && it->is_object()) {
        change_gains(model, number(*it, "E", model.gain_E), number(*it, "a", model.gain_a),
                     number(*it, "hhat", model.gain_hhat), now);
        model.gain_ud = number(*it, "ud", model.gain_ud);
    }
    if (const auto it = s.find("gain_bound"); it != s.end() && it->is_object()) {
        model.gain_E_max = number(*it, "E_max", model.gain_E_max);
        model.gain_bound_why = text(*it, "why", model.gain_bound_why);
    }
    if (const auto it = s.find("rt"); it != s.end() && it->is_object()) {
        auto& rt = model.rt;
        rt.cycles = static_cast<long long>(number(*it, "cycles", static_cast<double>(rt.cycles)));
        const auto overruns =
            static_cast<long long>(number(*it, "overruns", static_cast<double>(rt.overruns)));
        if (model.have_status && overruns > rt.overruns) rt.overruns_grew_s = now.monotonic_s;
        rt.overruns = overruns;
        rt.recent.emplace_back(now.monotonic_s, overruns);
        while (rt.recent.size() > 1 && now.monotonic_s - rt.recent[1].first >= 60.0)
            rt.recent.pop_front();
        rt.overruns_minute_ago = rt.recent.front().second;
        rt.period_us = static_cast<int>(number(*it, "period_us", rt.period_us));
        if (const auto l = it->find("latency_us"); l != it->end() && l->is_object()) {
            rt.latency_p50_us = number(*l, "p50", rt.latency_p50_us);
            rt.latency_p99_us = number(*l, "p99", rt.latency_p99_us);
            rt.latency_p999_us = number(*l, "p999", rt.latency_p999_us);
            rt.latency_max_us = number(*l, "max", rt.latency_max_us);
        }
    }
    if (const auto it = s.find("alarms"); it != s.end() && it->is_array()) {
        // The status holds the whole set: raise what is new, clear what is gone.
        std::vector<std::string> codes;
        for (const auto& a : *it) {
            if (!a.is_object()) continue;
            codes.push_back(text(a, "code"));
            alarm_raised(model, codes.back(), text(a, "message"), text(a, "since"), now);
        }
        std::vector<std::string> gone;
        for (const auto& a : model.alarms)
            if (std::find(codes.begin(), codes.end(), a.code) == codes.end())
                gone.push_back(a.code);
        for (const auto& code : gone)
            alarm_cleared(model, code, now);
    }
    model.have_status = true;
}

void apply_sample(Model& model, const json& s, const Now& now) {
    change_mode(model, text(s, "mode", model.mode), now);
    model.pressure_bar = number(s, "pressure_bar", model.pressure_bar);
    model.setpoint_bar = number(s, "setpoint_bar", model.setpoint_bar);
    model.speed_kmh = number(s, "speed_kmh", model.speed_kmh);
    model.valve_deg_est = number(s, "valve_deg_est", model.valve_deg_est);
    model.voltage_v = number(s, "voltage_v", model.voltage_v);
    if (const auto it = s.find("sections");
        it != s.end() && it->is_number_integer() && !model.sections.empty()) {
        const auto mask = it->get<long long>();
        std::vector<bool> sections(model.sections.size());
        for (std::size_t i = 0; i < sections.size() && i < 63; ++i)
            sections[i] = ((mask >> i) & 1) != 0;
        change_sections(model, std::move(sections), now);
    }
    if (const auto it = s.find("alarms"); it != s.end() && it->is_array()) {
        std::vector<std::string> codes;
        for (const auto& c : *it)
            if (c.is_string()) codes.push_back(c.get<std::string>());
        for (const auto& code : codes)
            alarm_raised(model, code, "", "", now);
        std::vector<std::string> gone;
        for (const auto& a : model.alarms)
            if (std::find(codes.begin(), codes.end(), a.code) == codes.end())
                gone.push_back(a.code);
        for (const auto& code : gone)
            alarm_cleared(model, code, now);
    }

    // Plot on the steady clock, spaced by the daemon's own sample times.
    if (const auto it = s.find("t"); it != s.end() && it->is_number()) {
        const double t = it->get<double>();
        if (!model.have_sample_offset ||
            (!model.live.empty() && t + model.sample_offset_s < model.live.back().time_s)) {
            model.sample_offset_s = now.monotonic_s - t;
            model.have_sample_offset = true;
        }
        model.live.push_back({t + model.sample_offset_s, model.pressure_bar, model.setpoint_bar});
        trim_live(model);
    }
}

void apply_alarm(Model& model, const json& a, const Now& now) {
    const std::string code = text(a, "code");
    if (code.empty()) return;
    if (text(a, "state") == "cleared")
        alarm_cleared(model, code, now);
    else
        alarm_raised(model, code, text(a, "message"), text(a, "time"), now);
}

void apply_speed_source(Model& model, const json& m, const Now& now) {
    const std::string source = text(m, "source");
    if (source.empty() || source == model.speed_source) return;
    if (model.history_state != HistoryState::available) {
        Event e;
        e.epoch_s = parse_iso_time(text(m, "time")).value_or(now.epoch_s);
        e.kind = "speed_source";
        e.text = "speed source " + (model.speed_source.empty() ? "?" : model.speed_source) +
                 " -> " + source;
        add_event(model, std::move(e));
    }
    model.speed_source = source;
}

void apply_event(Model& model, const json& m, const Now& now) {
    Event e;
    e.epoch_s = parse_iso_time(text(m, "time")).value_or(now.epoch_s);
    e.kind = text(m, "kind");
    e.actor = text(m, "actor");
    e.old_value = value_text(m, "old");
    e.new_value = value_text(m, "new");
    e.note = value_text(m, "note");
    e.from_daemon = true;
    add_event(model, std::move(e));
}

void apply_history(Model& model, const json& reply, const Now& now) {
    model.history_received_s = now.monotonic_s;
    if (text(reply, "class") == "error") {
        model.history_state = HistoryState::unavailable;
        model.history_code = text(reply, "code");
        model.history_note = text(reply, "message");
        return;
    }
    const bool first = model.history_state != HistoryState::available;
    model.history_state = HistoryState::available;
    model.history_note.clear();
    model.history_every_s = number(reply, "every_s", 0.0);

    const auto t = reply.find("t");
    const auto p = reply.find("pressure_bar");
    const auto sp = reply.find("setpoint_bar");
    if (t != reply.end() && p != reply.end() && sp != reply.end() && t->is_array() &&
        p->is_array() && sp->is_array() && t->size() == p->size() && t->size() == sp->size()) {
        model.history.clear();
        // `t` counts back from the daemon's newest sample, which is about now.
        for (std::size_t i = 0; i < t->size(); ++i) {
            if (!(*t)[i].is_number() || !(*p)[i].is_number() || !(*sp)[i].is_number()) continue;
            model.history.push_back({now.monotonic_s + (*t)[i].get<double>(), (*p)[i].get<double>(),
                                     (*sp)[i].get<double>()});
        }
    }
    if (const auto ev = reply.find("events"); ev != reply.end() && ev->is_array()) {
        if (first || !ev->empty()) {
            // The daemon's record replaces what spraytop derived for the same kinds.
            std::erase_if(model.events,
                          [](const Event& e) { return e.from_daemon || daemon_records(e.kind); });
            for (const auto& e : *ev)
                if (e.is_object()) apply_event(model, e, now);
        }
    }
}

void acknowledge_alarms(Model& model) {
    for (auto& a : model.alarms)
        a.acknowledged = true;
}

std::vector<PlotPoint> plot_points(const Model& model, double from_s) {
    std::vector<PlotPoint> out;
    const double live_start = model.live.empty() ? 1e300 : model.live.front().time_s;
    for (const auto& point : model.history)
        if (point.time_s >= from_s && point.time_s < live_start) out.push_back(point);
    for (const auto& point : model.live)
        if (point.time_s >= from_s) out.push_back(point);
    return out;
}

}  // namespace sprayd::spraytop
