#include "requests.hpp"

#include <algorithm>
#include <cmath>

#include "config/settings.hpp"
#include "history/export.hpp"
#include "history/schema.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"
#include "record_request.hpp"
#include "request_fields.hpp"
#include "units/round.hpp"
#include "version.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using protocol::Error;

namespace {

constexpr double kMinRate_lha = 1.0, kMaxRate_lha = 2000.0;  // fixed by the protocol
constexpr double kMaxTypedSpeed_kmh = 60.0;

json busy(const json& id) {
    return protocol::error(id, Error::busy, "the control loop is busy; try again");
}
double now_t(const RequestContext& c) {
    return c.telemetry.latest().t_s;
}
// A write's reply; dispatch() names its class.
json ok(json fields, const json& id) {
    fields["ok"] = true;
    return with_id(std::move(fields), id);
}

// The set-point and the rate: from their own requests and from nudge.
json apply_setpoint(RequestContext& c, Session& s, double bar,
                    const std::optional<std::string>& note, const json& id) {
    if (!c.rt.push_command({RtCommand::Kind::set_pressure, 0, bar, 0, 0})) return busy(id);
    c.history.record("setpoint", s.peer().user, config::format_number(c.intent.setpoint_bar),
                     config::format_number(bar), note, now_t(c));
    c.history.remember("setpoint_bar", config::format_number(bar), now_t(c));
    c.intent.setpoint_bar = bar;
    log::info((note ? *note + ": " : std::string()) + "pressure set-point " +
                  config::format_number(bar) + " bar by " + s.peer().user,
              {{"SPRAYD_EVENT", "setpoint"},
               {"SPRAYD_SETPOINT_BAR", config::format_number(bar)},
               {"SPRAYD_ACTOR", s.peer().user}});
    return ok({{"setpoint_bar", bar}}, id);
}

json apply_rate(RequestContext& c, Session& s, double lha,
                const std::optional<std::string>& note, const json& id) {
    if (!c.rt.push_command({RtCommand::Kind::set_rate, 0, lha, 0, 0})) return busy(id);
    c.history.record("rate", s.peer().user, config::format_number(c.intent.rate_lha),
                     config::format_number(lha), note, now_t(c));
    c.history.remember("rate_lha", config::format_number(lha), now_t(c));
    c.intent.rate_lha = lha;
    log::info((note ? *note + ": " : std::string()) + "target rate " +
                  config::format_number(lha) + " L/ha by " + s.peer().user,
              {{"SPRAYD_EVENT", "rate"},
               {"SPRAYD_RATE_LHA", config::format_number(lha)},
               {"SPRAYD_ACTOR", s.peer().user}});
    return ok({{"target_rate_lha", lha}}, id);
}

// The ranges a client may send, so that no client keeps its own copy of them.
json limits_json(const DaemonConfig& cfg) {
    const auto& r = cfg.regulation;
    auto range = [](double lo, double hi) { return json{{"min", lo}, {"max", hi}}; };
    return {{"setpoint_bar", range(r.min_bar, r.max_bar)},
            {"rate_lha", range(kMinRate_lha, kMaxRate_lha)},
            {"speed_kmh", range(0.0, kMaxTypedSpeed_kmh)},
            {"sections", range(1, cfg.boom.sections)},
            {"nudge_pct", r.nudge_pct}};
}

// The gain bound on the design the controllers run on (status.calibration.design: [design], or
// a calibration applied at start-up or since), as status shows it and set_gains and
// set_controller judge by.
GainBound bound_in_use(const RequestContext& c) {
    const json cal = c.calibration.status_json();
    const json d = cal.value("design", json::object());
    if (!d.contains("c0_v") || !d.contains("c1_v")) return gain_bound(c.cfg);
    model::ReducedParams design = c.cfg.model.controllers.paper_smc.design;
    design.c0_v = d["c0_v"].get<double>();
    design.c1_v = d["c1_v"].get<double>();
    return gain_bound(c.cfg, design, cal.value("design_in_use", "[design]"));
}

json gain_bound_json(const GainBound& b) {
    return {{"E_max", units::round_to(b.e_max, 1e-4)}, {"why", b.why}, {"design", b.design}};
}

json sections_array(std::uint32_t mask, int n_sections) {
    json sec = json::array();
    for (int i = 0; i < n_sections; ++i)
        sec.push_back(((mask >> i) & 1u) != 0);
    return sec;
}

json on_status(RequestContext& c, Session&, const json&, const json& id) {
    json st = c.telemetry.status_json(c.clients());
    st["limits"] = limits_json(c.cfg);
    // What the section valves do (closed in off, and when the sprayer stops), beside the
    // operator's request in "sections".
    st["sections_open"] = sections_array(c.telemetry.latest().sections_applied, c.cfg.boom.sections);
    if (json cal = c.calibration.status_json(); !cal.empty()) st["calibration"] = std::move(cal);
    st["gain_bound"] = gain_bound_json(bound_in_use(c));
    return with_id(std::move(st), id);
}

json on_version(RequestContext& c, Session& s, const json&, const json& id) {
    return with_id(banner(c.cfg, s.peer()), id);
}

// The slowest watch: one frame every 100 s. Slower rates are typing mistakes, and their
// intervals would not fit the clock's duration type.
constexpr double kMinWatchHz = 0.01;

json on_watch(RequestContext&, Session& s, const json& req, const json& id) {
    json err;
    double hz = 10.0;
    if (req.contains("hz") && !need_number(req, "hz", 0.0, 1e6, "Hz", hz, err, id,
                                           " (0 turns watching off; the slowest rate is " +
                                               config::format_number(kMinWatchHz) + " Hz)"))
        return err;
    if (hz > 0.0 && hz < kMinWatchHz) {
        need_number(req, "hz", kMinWatchHz, 1e6, "Hz", hz, err, id, " (or 0: watching off)");
        return err;
    }
    double count = -1.0;
    if (req.contains("count") && !need_number(req, "count", 1.0, 1e12, "frames", count, err, id))
        return err;
    const double used = std::min<double>(hz, protocol::kMaxWatchHz);
    s.watch.hz = used;
    s.watch.left = count > 0 ? static_cast<long>(count) : -1;
    s.watch.next_frame = std::chrono::steady_clock::now();
    json r = {{"enabled", used > 0}, {"hz", used}};
    if (hz > protocol::kMaxWatchHz)
        r["note"] = "capped at " + std::to_string(protocol::kMaxWatchHz) + " Hz";
    return with_id(r, id);
}

json on_set_mode(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    std::string m;
    if (!need_string(req, "mode", m, err, id, "off, manual, pressure, rate")) return err;
    const auto mode = control::parse_mode(m);
    if (!mode)
        return protocol::error(id, Error::bad_value,
                               "mode \"" + m + "\" is not one of off, manual, pressure, rate");
    if (!c.rt.push_command({RtCommand::Kind::set_mode, static_cast<std::uint32_t>(*mode), 0, 0, 0}))
        return busy(id);
    c.history.record("mode", s.peer().user, std::string(control::mode_name(c.intent.mode)), m,
                     std::nullopt, now_t(c));
    c.intent.mode = *mode;  // a following request sees the mode it asked for
    log::info("mode " + m + " by " + s.peer().user,
              {{"SPRAYD_EVENT", "mode"}, {"SPRAYD_MODE", m}, {"SPRAYD_ACTOR", s.peer().user}});
    return ok({{"mode", m}}, id);
}

json on_set_pressure(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    double bar = 0;
    const auto& r = c.cfg.regulation;
    if (!need_number(req, "bar", r.min_bar, r.max_bar, "bar", bar, err, id,
                     " (the nozzles' range: regulation.min_bar to regulation.max_bar)"))
        return err;
    // In rate mode the set-point follows the speed: a typed one would be confirmed, not used.
    if (c.intent.mode == control::Mode::rate)
        return protocol::error(
            id, Error::wrong_mode,
            "in rate mode the pressure follows the speed and the target rate (" +
                config::format_number(c.intent.rate_lha) +
                " L/ha): change the target rate instead, or switch to pressure mode first");
    return apply_setpoint(c, s, bar, std::nullopt, id);
}

json on_set_rate(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    double lha = 0;
    if (!need_number(req, "lha", kMinRate_lha, kMaxRate_lha, "L/ha", lha, err, id)) return err;
    return apply_rate(c, s, lha, std::nullopt, id);
}

json on_set_speed(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    double kmh = 0;
    if (!need_number(req, "kmh", 0.0, kMaxTypedSpeed_kmh, "km/h", kmh, err, id)) return err;
    if (!c.rt.push_command({RtCommand::Kind::set_speed, 0, kmh, 0, 0})) return busy(id);
    c.history.record("speed", s.peer().user, std::nullopt, config::format_number(kmh), "typed",
                     now_t(c));
    log::info("typed speed " + config::format_number(kmh) + " km/h by " + s.peer().user);
    return ok({{"speed_kmh", kmh}}, id);
}

json on_set_section(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    const int n_sections = c.cfg.boom.sections;
    std::uint32_t mask = c.intent.sections;
    const std::uint32_t all = n_sections >= 32 ? ~0u : ((1u << n_sections) - 1u);
    if (!req.contains("on"))
        return protocol::error(id, Error::missing_field, "\"on\" is required (true or false)");
    if (!req["on"].is_boolean())
        return protocol::error(id, Error::bad_value, "\"on\" must be true or false");
    const bool on = req["on"].get<bool>();
    if (req.contains("section") && req["section"].is_string() && req["section"] == "all") {
        mask = on ? all : 0u;
    } else {
        double n = 0;
        if (!need_number(req, "section", 1, n_sections, "", n, err, id,
                         " (the boom's sections, or \"all\")"))
            return err;
        if (n != std::floor(n))
            return protocol::error(id, Error::bad_value,
                                   "\"section\" must be a whole number or \"all\"");
        const std::uint32_t bit = 1u << (static_cast<int>(n) - 1);
        mask = on ? (mask | bit) : (mask & ~bit);
    }
    if (!c.rt.push_command({RtCommand::Kind::set_sections, mask, 0, 0, 0})) return busy(id);
    c.history.record("sections", s.peer().user, history::sections_label(c.intent.sections),
                     history::sections_label(mask), std::nullopt, now_t(c));
    c.intent.sections = mask;  // a following request builds on it
    const json sec = sections_array(mask, n_sections);
    log::info("sections " + sec.dump() + " by " + s.peer().user);
    return ok({{"sections", sec}}, id);
}

json on_jog(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    std::string dir;
    if (!need_string(req, "direction", dir, err, id, "open, close")) return err;
    if (dir != "open" && dir != "close")
        return protocol::error(id, Error::bad_value,
                               "direction \"" + dir + "\" is not open or close");
    double ms = 0;
    if (!need_number(req, "ms", 1.0, 5000.0, "ms", ms, err, id)) return err;
    if (c.intent.mode != control::Mode::manual)
        return protocol::error(id, Error::wrong_mode,
                               "jog needs manual mode; the mode is " +
                                   std::string(control::mode_name(c.intent.mode)));
    if (!c.rt.push_command({RtCommand::Kind::jog, dir == "close" ? 1u : 0u, ms, 0, 0}))
        return busy(id);
    log::info("jog " + dir + " " + config::format_number(ms) + " ms by " + s.peer().user);
    return ok({{"direction", dir}, {"ms", ms}}, id);
}

// One nudge of `value`: up multiplies by 1 + nudge_pct, down divides by it, and the opposite
// of the last nudge gives back the value before it.
double nudged(double value, int direction, double k, double grid, double lo, double hi,
              Intent::Nudge& last) {
    double next = 0.0;
    if (last.direction == -direction && value == last.after)
        next = last.before;
    else
        next = std::clamp(units::round_to(direction > 0 ? value * k : value / k, grid), lo, hi);
    last = {direction, value, next};
    return next;
}

json on_nudge(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    std::string dir;
    if (!need_string(req, "direction", dir, err, id, "up, down")) return err;
    if (dir != "up" && dir != "down")
        return protocol::error(id, Error::bad_value, "direction \"" + dir + "\" is not up or down");
    const int d = dir == "up" ? 1 : -1;
    const double k = 1.0 + c.cfg.regulation.nudge_pct / 100.0;
    const std::string note = "nudge " + dir;
    Intent& in = c.intent;
    if (in.mode == control::Mode::rate) {
        const double lha =
            nudged(in.rate_lha, d, k, 0.1, kMinRate_lha, kMaxRate_lha, in.rate_nudge);
        return apply_rate(c, s, lha, note, id);
    }
    if (in.mode == control::Mode::pressure) {
        const auto& r = c.cfg.regulation;
        const double bar =
            nudged(in.setpoint_bar, d, k, 0.001, r.min_bar, r.max_bar, in.setpoint_nudge);
        return apply_setpoint(c, s, bar, note, id);
    }
    return protocol::error(id, Error::wrong_mode,
                           "nudge needs pressure or rate mode; the mode is " +
                               std::string(control::mode_name(in.mode)));
}

std::string gains_text(double E, double a, double hhat) {
    return "E=" + config::format_number(E) + " a=" + config::format_number(a) +
           " hhat=" + config::format_number(hhat);
}

json on_set_gains(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    Intent& g = c.intent;
    double E = g.E, a = g.a, hhat = g.hhat_s;
    if (req.contains("E") && !need_number(req, "E", 0.0, 1000.0, "1/s", E, err, id)) return err;
    if (req.contains("a") && !need_number(req, "a", 0.0, 1000.0, "1/s", a, err, id)) return err;
    if (req.contains("hhat") && !need_number(req, "hhat", 0.0, 1.0, "s", hhat, err, id))
        return err;
    if (!req.contains("E") && !req.contains("a") && !req.contains("hhat"))
        return protocol::error(id, Error::missing_field,
                               "give at least one of \"E\", \"a\", \"hhat\"");
    bool force = false;
    if (!optional_flag(req, "force", force, err, id)) return err;
    const GainBound b = bound_in_use(c);
    const bool unstable = E >= b.e_max;
    const std::string beyond =
        "the stability bound E_max = " + config::format_number(b.e_max) + " (" + b.why + ")";
    if (unstable && !force)
        return protocol::error(id, Error::unstable_gains,
                               "E = " + config::format_number(E) + " is not below " +
                                   config::format_number(b.e_max) + " (" + b.why +
                                   "); send \"force\":true to apply it anyway");
    if (!c.rt.push_command({RtCommand::Kind::set_gains, 0, E, a, hhat})) return busy(id);
    c.history.record("gains", s.peer().user, gains_text(g.E, g.a, g.hhat_s),
                     gains_text(E, a, hhat),
                     unstable ? std::optional<std::string>("forced beyond " + beyond)
                              : std::nullopt,
                     now_t(c));
    c.history.remember("gains_E", config::format_number(E), now_t(c));
    c.history.remember("gains_a", config::format_number(a), now_t(c));
    c.history.remember("gains_hhat", config::format_number(hhat), now_t(c));
    g.E = E;
    g.a = a;
    g.hhat_s = hhat;
    const std::string what = "gains " + gains_text(E, a, hhat) + " by " + s.peer().user;
    if (unstable)
        log::warning(what + ", FORCED beyond " + beyond);
    else
        log::info(what);
    return ok({{"forced", unstable}, {"gains", {{"E", E}, {"a", a}, {"hhat", hhat}, {"ud", g.ud}}}},
              id);
}

json on_set_controller(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    const auto& names = c.telemetry.controller_names();
    std::string name, list;
    for (const auto& n : names)
        list += (list.empty() ? "" : ", ") + n;
    if (!need_string(req, "name", name, err, id, list)) return err;
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
        return protocol::error(id, Error::bad_value,
                               "controller \"" + name + "\" is not one of " + list);
    const auto idx = static_cast<std::size_t>(it - names.begin());
    bool force = false;
    if (!optional_flag(req, "force", force, err, id)) return err;
    const GainBound bound = bound_in_use(c);
    const double E = c.intent.E;
    const bool unstable = name == "paper-smc" && E >= bound.e_max;
    if (unstable && !force)
        return protocol::error(id, Error::unstable_gains,
                               "paper-smc's E = " + config::format_number(E) + " is not below " +
                                   config::format_number(bound.e_max) + " (" + bound.why +
                                   "); send \"force\":true to run it anyway");
    if (unstable)
        log::warning("controller paper-smc FORCED with E = " + config::format_number(E) +
                     " beyond the stability bound, by " + s.peer().user);
    if (!c.rt.push_command({RtCommand::Kind::set_controller, static_cast<std::uint32_t>(idx), 0,
                            0, 0}))
        return busy(id);
    c.history.record("controller", s.peer().user, names.at(c.intent.controller), name,
                     unstable ? std::optional<std::string>("forced beyond the stability bound")
                              : std::nullopt,
                     now_t(c));
    c.history.remember("controller", name, now_t(c));
    c.intent.controller = idx;
    log::info("controller " + name + " by " + s.peer().user);
    return ok({{"controller", name}}, id);
}

json on_history(RequestContext& c, Session& s, const json& req, const json& id) {
    return c.exports.history(s, req, id, c.clock.ms(now_t(c)));
}

json on_export(RequestContext& c, Session& s, const json& req, const json& id) {
    return c.exports.start_export(s, req, id);
}

json on_job_export(RequestContext& c, Session& s, const json& req, const json& id) {
    return c.exports.start_job_export(s, req, id);
}

// spraytop's field view: the running job's coverage as a small picture (docs/PROTOCOL.md).
json on_job_map(RequestContext& c, Session&, const json&, const json& id) {
    const RecordBridge* r = c.history.record_bridge();
    const RtSample& latest = c.telemetry.latest();
    json j = r != nullptr ? r->map_json() : json{{"cols", 0}, {"rows", 0}, {"cells", json::array()}};
    j["class"] = "job_map";
    j["job"] = c.history.job_json(latest).value_or(json(nullptr));
    return with_id(std::move(j), id);
}

json on_job(RequestContext& c, Session& s, const json& req, const json& id) {
    json err;
    std::string action;
    if (!need_string(req, "action", action, err, id, "start, stop")) return err;
    const RtSample& latest = c.telemetry.latest();
    if (action == "start") {
        std::string name = "job " + history::iso_ms(c.clock.ms(latest.t_s)).substr(0, 16);
        if (req.contains("name")) {
            if (!req["name"].is_string() || req["name"].get<std::string>().empty() ||
                characters(req["name"].get<std::string>()) > 100)
                return protocol::error(id, Error::bad_value,
                                       "\"name\" must be a text of 1 to 100 characters");
            name = req["name"].get<std::string>();
        }
        bool switch_jobs = false;
        if (!optional_flag(req, "switch", switch_jobs, err, id)) return err;
        if (const auto running = c.history.job_json(latest); running && !switch_jobs)
            return protocol::error(
                id, Error::bad_value,
                "the job \"" + running->value("name", std::string()) + "\" is running (started " +
                    running->value("started", std::string()) +
                    "): stop it first, or start the new one with \"switch\":true to close it");
        history::JobRecord rec;
        rec.name = name;
        if (auto bad = read_job_record(req, s.peer().user, c.cfg, rec, id)) return *bad;
        return ok({{"job", c.history.job_start(rec, s.peer().user, latest,
                                               c.telemetry.have_sample())}},
                  id);
    }
    if (action == "stop") {
        auto sum = c.history.job_stop(s.peer().user, latest);
        if (!sum) return protocol::error(id, Error::bad_value, "no job is running");
        return ok({{"stopped", std::move(*sum)}}, id);
    }
    return protocol::error(id, Error::bad_value, "action \"" + action + "\" is not start or stop");
}

// The operator has seen the safety alarms: those whose condition has gone are cleared; one
// still active stays (docs/PROTOCOL.md, "Alarm codes").
json on_ack(RequestContext& c, Session& s, const json&, const json& id) {
    const RtSample& latest = c.telemetry.latest();
    json cleared = json::array(), active = json::array();
    for (std::size_t i = 0; i < control::kAlarmCount; ++i) {
        const auto a = static_cast<control::Alarm>(i);
        const std::uint32_t bit = 1u << i;
        if (!control::is_safety_alarm(a) || !(latest.alarms & bit)) continue;
        ((latest.latched_alarms & bit) ? cleared : active).push_back(control::alarm_code(a));
    }
    if (!c.rt.push_command({RtCommand::Kind::acknowledge, 0, 0, 0, 0})) return busy(id);
    c.history.record("ack", s.peer().user, std::nullopt, cleared.dump(),
                     active.empty() ? std::nullopt
                                    : std::optional<std::string>("still active: " + active.dump()),
                     now_t(c));
    log::info("alarms acknowledged by " + s.peer().user + ": " + cleared.dump(),
              {{"SPRAYD_EVENT", "ack"},
               {"SPRAYD_ALARMS_CLEARED", cleared.dump()},
               {"SPRAYD_ACTOR", s.peer().user}});
    return ok({{"cleared", cleared}, {"still_active", active}}, id);
}

json on_calibrate(RequestContext& c, Session& s, const json& req, const json& id) {
    json latest = c.telemetry.status_json(c.clients());
    return c.calibration.handle(s.peer().user, req, id, now_t(c), latest);
}

constexpr RequestSpec kRequests[] = {
    {"status", Access::read_only, on_status},
    {"version", Access::read_only, on_version},
    {"watch", Access::read_only, on_watch},
    {"set_mode", Access::write, on_set_mode},
    {"set_pressure", Access::write, on_set_pressure},
    {"set_rate", Access::write, on_set_rate},
    {"set_speed", Access::write, on_set_speed},
    {"set_section", Access::write, on_set_section},
    {"jog", Access::write, on_jog},
    {"nudge", Access::write, on_nudge},
    {"set_gains", Access::write, on_set_gains},
    {"set_controller", Access::write, on_set_controller},
    {"history", Access::read_only, on_history},
    {"export", Access::read_only, on_export},
    {"job_export", Access::read_only, on_job_export},
    {"job_map", Access::read_only, on_job_map},
    {"job", Access::write, on_job},
    {"ack", Access::write, on_ack},
    {"calibrate", Access::write, on_calibrate},
};

std::string known_names() {
    std::string list;
    for (const auto& r : kRequests)
        list += (list.empty() ? "" : ", ") + std::string(r.name);
    return list;
}

}  // namespace

std::span<const RequestSpec> request_table() {
    return kRequests;
}

json dispatch(RequestContext& c, Session& s, const json& req) {
    const json id = req.contains("id") ? req["id"] : json(nullptr);
    if (!req.contains("class"))
        return protocol::error(id, Error::missing_field,
                               "\"class\" is required: the request's name, e.g. \"status\"");
    if (!req["class"].is_string())
        return protocol::error(id, Error::bad_value, "\"class\" must be a string");
    const std::string cls = req["class"].get<std::string>();
    const auto* spec = std::find_if(std::begin(kRequests), std::end(kRequests),
                                    [&](const RequestSpec& r) { return r.name == cls; });
    if (spec == std::end(kRequests))
        return protocol::error(id, Error::unknown_command,
                               "unknown request \"" + cls + "\"; known: " + known_names());
    if (spec->access == Access::write && !s.peer().writer)
        return protocol::error(id, Error::not_authorized,
                               "user " + s.peer().user + " may only read; \"" + cls +
                                   "\" needs root or membership of group " + c.cfg.control_group);
    // Only calibrate may drive the valve while it runs: any other write ends it first.
    if (spec->access == Access::write && spec->name != "calibrate")
        c.calibration.abort_for(cls, s.peer().user, now_t(c));
    json reply = spec->handle(c, s, req, id);
    // A reply is named after its request: the table is the one place a name is written.
    if (reply.is_object() && !reply.contains("class")) reply["class"] = spec->name;
    return reply;
}

json banner(const DaemonConfig& cfg, const Peer& p) {
    return {{"class", "version"},
            {"release", release()},
            {"proto_major", protocol::kProtoMajor},
            {"proto_minor", protocol::kProtoMinor},
            {"plant", cfg.backend},
            {"user", p.user},
            {"writable", p.writer}};
}

}  // namespace sprayd::daemon
