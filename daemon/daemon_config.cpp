#include "daemon_config.hpp"

#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

#include "control/stability.hpp"
#include "record_config.hpp"

namespace sprayd::daemon {

namespace {

void read_id(config::TableReader& t, std::string_view key, std::uint32_t& id, bool extended) {
    double v = static_cast<double>(id);
    t.number(key, v, 0.0, extended ? 536870911.0 : 2047.0);
    id = static_cast<std::uint32_t>(v);
}

// `hi_key` (value `hi`) must lie above `lo_key` (value `lo`), or at least at it where
// `or_equal`; `why` says what goes wrong otherwise.
void must_exceed(std::vector<config::Problem>& problems, const std::string& hi_key, double hi,
                 const std::string& lo_key, double lo, const std::string& why,
                 bool or_equal = false) {
    if (hi > lo || (or_equal && hi == lo)) return;
    problems.push_back({hi_key, "is " + config::format_number(hi) + "; must be " +
                                    (or_equal ? "at least " : "above ") + lo_key + " (" +
                                    config::format_number(lo) + "): " + why});
}

// Limits that only make sense in one order, across tables (the ones within one table are
// checked where it is read).
void check_ordered_limits(const DaemonConfig& c, std::vector<config::Problem>& problems) {
    const auto& s = c.safety;
    const auto& r = c.regulation;
    const auto& h = c.history;
    must_exceed(problems, "safety.signal_max_bar", s.signal_max_bar, "safety.overpressure_bar",
                s.overpressure_bar,
                "an overpressure would read as a short (out of range) and the valve would hold "
                "instead of opening");
    must_exceed(problems, "regulation.regulation_off_below_kmh", r.regulation_off_below_kmh,
                "regulation.sprayer_off_below_kmh", r.sprayer_off_below_kmh,
                "the boom closes first, then regulation stops, as the sprayer slows down", true);
    must_exceed(problems, "history.seconds_days", h.seconds_days, "history.samples_days",
                h.samples_days, "the per-second statistics outlive the raw samples", true);
    must_exceed(problems, "history.minutes_days", h.minutes_days, "history.seconds_days",
                h.seconds_days, "the per-minute statistics outlive the per-second ones", true);
}

void read_daemon(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("daemon");
    t.text("socket", c.socket);
    t.text("database", c.database);
    t.text("control_group", c.control_group);
    t.number("status_period_s", c.status_period_s, 0.1, 60.0, "s");
    t.number("slow_client_timeout_s", c.slow_client_timeout_s, 0.1, 600.0, "s");
    t.finish();
}

void read_history(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("history");
    auto& h = c.history;
    t.boolean("enabled", h.enabled);
    t.number("sample_hz", h.sample_hz, 1.0, 1000.0, "Hz");
    t.number("commit_interval_s", h.commit_interval_s, 0.05, 1.0, "s");
    t.number("samples_days", h.samples_days, 0.01, 3650.0, "days");
    t.number("seconds_days", h.seconds_days, 0.01, 3650.0, "days");
    t.number("minutes_days", h.minutes_days, 0.01, 36500.0, "days");
    t.number("max_backlog_s", h.max_backlog_s, 1.0, 3600.0, "s");
    t.number("position_hz", h.position_hz, 0.1, 50.0, "Hz");
    const double every = 1000.0 / h.sample_hz;
    if (std::abs(every - std::round(every)) > 1e-9)
        t.problem("sample_hz", "is " + config::format_number(h.sample_hz) +
                                   " Hz; it must divide the 1000 Hz loop (1, 2, 5, 10, 20, "
                                   "50, 100, 200, 250, 500, 1000, ...)");
    t.finish();
}

void read_rt(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("rt");
    t.integer("priority", c.rt_priority, 1, 99);
    t.boolean("lock_memory", c.lock_memory);
    double period_us = c.period_s * 1e6;
    t.number("period_us", period_us, 1000.0, 1000.0, "us (the control law is designed at 1 kHz)");
    c.period_s = period_us * 1e-6;
    t.finish();
}

void read_plant_io(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("plant_io");
    t.choice("backend", c.backend, {"sim", "can"});
    t.text("scenario", c.scenario);
    t.finish();
}

void read_can(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("can");
    auto& k = c.can;
    t.text("interface", k.interface);
    t.number("interface_wait_s", c.can_wait_s, 0.0, 600.0, "s");
    t.boolean("pressure_extended", k.pressure_extended);
    read_id(t, "pressure_id", k.pressure_id, k.pressure_extended);
    t.integer("pressure_byte", k.pressure_byte, 0, 7);
    t.integer("pressure_length", k.pressure_length, 1, 4);
    if (k.pressure_length == 3) t.problem("pressure_length", "is 3; must be 1, 2 or 4 (bytes)");
    if (k.pressure_byte + k.pressure_length > 8)
        t.problem("pressure_byte", "is " + std::to_string(k.pressure_byte) +
                                       "; with pressure_length " +
                                       std::to_string(k.pressure_length) +
                                       " the value must end within the 8 data bytes");
    t.boolean("pressure_signed", k.pressure_signed);
    t.boolean("pressure_big_endian", k.pressure_big_endian);
    t.number("pressure_scale_bar", k.pressure_scale_bar, 1e-9, 10.0, "bar per bit");
    t.number("pressure_offset_bar", k.pressure_offset_bar, -100.0, 100.0, "bar");
    t.boolean("motor_extended", k.motor_extended);
    read_id(t, "motor_id", k.motor_id, k.motor_extended);
    t.number("motor_scale_v", k.motor_scale_v, 1e-6, 1.0, "V per bit");
    t.boolean("sections_extended", k.sections_extended);
    read_id(t, "sections_id", k.sections_id, k.sections_extended);
    // The driver must be able to carry the largest voltage sprayd commands.
    if (32767.0 * k.motor_scale_v < c.model.plant.motor.supply_v)
        t.problem("motor_scale_v",
                  "is " + config::format_number(k.motor_scale_v) +
                      " V per bit; an int16 then reaches only " +
                      config::format_number(32767.0 * k.motor_scale_v) + " V, below the " +
                      config::format_number(c.model.plant.motor.supply_v) + " V supply");
    t.finish();
}

void read_boom(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("boom");
    auto& b = c.boom;
    t.integer("sections", b.sections, 1, 32);
    t.integer("nozzles_per_section", b.nozzles_per_section, 1, 100);
    t.number("nozzle_flow_lpm", b.nozzle.flow_lpm, 0.01, 100.0, "L/min");
    t.number("nozzle_pressure_bar", b.nozzle.pressure_bar, 0.1, 20.0, "bar");
    t.number("nozzle_exponent", b.nozzle.exponent, 0.2, 1.0);
    t.number("nozzle_spacing_m", b.nozzle.spacing_m, 0.05, 5.0, "m");
    t.number("antenna_forward_m", b.antenna_forward_m, -50.0, 50.0, "m");
    t.number("antenna_right_m", b.antenna_right_m, -50.0, 50.0, "m");
    t.seen("section_widths_m");  // a list: read_record_settings
    t.finish();
}

void read_safety(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("safety");
    auto& s = c.safety;
    t.number("overpressure_bar", s.overpressure_bar, 0.5, 20.0, "bar");
    t.number("overpressure_clear_bar", s.overpressure_clear_bar, 0.0, 20.0, "bar");
    t.number("overpressure_clear_s", s.overpressure_clear_s, 0.0, 10.0, "s");
    t.number("open_voltage_v", s.open_voltage_v, 1.0, 48.0, "V");
    t.number("signal_min_bar", s.signal_min_bar, -10.0, 0.0, "bar");
    t.number("signal_max_bar", s.signal_max_bar, 1.0, 100.0, "bar");
    t.number("signal_timeout_s", s.signal_timeout_s, 0.002, 0.04,
             "s (alarms must come within 50 ms)");
    t.number("stuck_s", s.stuck_s, 0.0, 60.0, "s");
    t.number("off_target_pct", s.off_target_pct, 1.0, 100.0, "%");
    t.number("off_target_s", s.off_target_s, 0.0, 600.0, "s");
    t.number("debounce_s", s.debounce_s, 0.0, 0.04, "s (alarms must come within 50 ms)");
    t.number("switch_limit_bar", s.switch_limit_bar, 0.0, 20.0, "bar (0 = off)");
    t.number("switch_max_wait_s", s.switch_max_wait_s, 0.0, 5.0, "s");
    t.number("pump_flow_lpm", s.pump_flow_lpm, 1.0, 5000.0, "L/min");
    if (s.switch_limit_bar > s.overpressure_bar)
        t.problem("switch_limit_bar", "is " + config::format_number(s.switch_limit_bar) +
                                          "; must be at most overpressure_bar (" +
                                          config::format_number(s.overpressure_bar) +
                                          "), or 0 to switch the sections at once");
    if (s.signal_timeout_s + s.debounce_s > 0.04)
        t.problem("signal_timeout_s", "plus debounce_s is " +
                                          config::format_number(s.signal_timeout_s + s.debounce_s) +
                                          " s; must be at most 0.04 s so that alarms reach "
                                          "clients within 50 ms");
    if (s.overpressure_clear_bar >= s.overpressure_bar)
        t.problem("overpressure_clear_bar", "is " +
                                                config::format_number(s.overpressure_clear_bar) +
                                                "; must be below overpressure_bar (" +
                                                config::format_number(s.overpressure_bar) + ")");
    const double pump_lpm = c.model.plant.pump.mean_flow_lpm;
    if (c.backend == "sim" && s.pump_flow_lpm > pump_lpm * (1.0 + 1e-9))
        t.problem("pump_flow_lpm", "is " + config::format_number(s.pump_flow_lpm) +
                                       "; must be at most the simulated pump's flow ([plant.pump] "
                                       "mean_flow_lpm = " +
                                       config::format_number(pump_lpm) +
                                       "): a higher figure predicts the closed boom too low");
    const double relief = c.model.plant.check_valve.crack_bar;
    if (c.backend == "sim" && s.overpressure_bar >= relief)
        t.problem("overpressure_bar", "is " + config::format_number(s.overpressure_bar) +
                                          "; must be under the relief valve (" +
                                          config::format_number(relief) + " bar)");
    t.finish();
}

void read_regulation(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("regulation");
    auto& r = c.regulation;
    t.number("min_bar", r.min_bar, 0.1, 20.0, "bar");
    t.number("max_bar", r.max_bar, 0.1, 20.0, "bar");
    t.number("regulation_off_below_kmh", r.regulation_off_below_kmh, 0.0, 30.0, "km/h");
    t.number("sprayer_off_below_kmh", r.sprayer_off_below_kmh, 0.0, 30.0, "km/h");
    t.number("speed_filter_s", r.speed_filter_s, 0.0, 10.0, "s");
    t.number("setpoint_rate_bar_s", r.setpoint_rate_bar_s, 0.01, 100.0, "bar/s");
    t.number("jog_voltage_v", r.jog_voltage_v, 1.0, 48.0, "V");
    t.number("nudge_pct", r.nudge_pct, 1.0, 50.0, "%");
    t.number("initial_setpoint_bar", c.initial_setpoint_bar, 0.0, 20.0, "bar");
    t.number("initial_rate_lha", c.initial_rate_lha, 1.0, 2000.0, "L/ha");
    if (c.initial_setpoint_bar < r.min_bar || c.initial_setpoint_bar > r.max_bar)
        t.problem("initial_setpoint_bar", "is " + config::format_number(c.initial_setpoint_bar) +
                                              "; must be within min_bar .. max_bar (" +
                                              config::format_number(r.min_bar) + " .. " +
                                              config::format_number(r.max_bar) + " bar)");
    if (r.max_bar <= r.min_bar)
        t.problem("max_bar", "is " + config::format_number(r.max_bar) +
                                 "; must be above min_bar (" + config::format_number(r.min_bar) +
                                 ")");
    if (r.max_bar >= c.safety.overpressure_bar)
        t.problem("max_bar", "is " + config::format_number(r.max_bar) +
                                 "; must be below safety.overpressure_bar (" +
                                 config::format_number(c.safety.overpressure_bar) + ")");
    t.finish();
}

void read_gains(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("gains");
    t.number("h_max_s", c.gains.h_max_s, 0.001, 2.0, "s");
    t.number("delta_max_v", c.gains.delta_max_v, 0.0, 14.0, "V");
    const auto& d = c.model.controllers.paper_smc.design;
    if (c.gains.delta_max_v > d.c1_v - d.c0_v)
        t.problem("delta_max_v", "is " + config::format_number(c.gains.delta_max_v) +
                                     "; must be at most design.c1_v - design.c0_v (" +
                                     config::format_number(d.c1_v - d.c0_v) +
                                     " V), (42) of the paper");
    t.finish();
}

void read_speed(config::TableReader& root, DaemonConfig& c) {
    auto t = root.table("speed");
    std::vector<std::string> order;
    std::vector<std::string_view> names;
    for (const auto& o : c.speed.order)
        order.emplace_back(speed::source_name(o.source));
    for (std::size_t i = 0; i < speed::kSourceCount; ++i)
        names.emplace_back(speed::source_name(static_cast<speed::Source>(i)));
    t.strings("order", order, names);
    if (order.empty()) t.problem("order", "is empty; name at least one speed source");
    // Indexed by speed::Source: how long each source's last reading stays good, by default.
    // The typed speed (fixed) never goes stale, so it has no key.
    std::array<double, speed::kSourceCount> stale = {0.3, 1.5, 0.3, 0.5, 1e9};
    for (std::size_t i = 0; i < speed::kSourceCount; ++i)
        if (static_cast<speed::Source>(i) != speed::Source::fixed)
            t.number(std::string(names[i]) + "_stale_s", stale[i], 0.01, 60.0, "s");
    t.number("max_accel_mps2", c.speed.max_accel_mps2, 0.1, 100.0, "m/s^2");
    {
        auto sc = t.table("can");
        c.speed_can.interface = c.can.interface;
        sc.text("interface", c.speed_can.interface);
        sc.choice("message", c.speed_can.message,
                  {"auto", "wheel", "ground", "machine_selected", "ccvs"});
        sc.integer("source_address", c.speed_can.source_address, -1, 253);
        sc.finish();
    }
    {
        auto sg = t.table("gpsd");
        sg.text("host", c.speed_gpsd.host);
        int port = std::stoi(c.speed_gpsd.port);
        sg.integer("port", port, 1, 65535);
        c.speed_gpsd.port = std::to_string(port);
        sg.finish();
    }
    c.speed.order.clear();
    for (const auto& o : order) {
        const speed::Source src = *speed::parse_source(o);
        c.speed.order.push_back({src, stale[static_cast<std::size_t>(src)]});
    }
    t.finish();
}

void read_all(const toml::table& doc, DaemonConfig& c, std::vector<config::Problem>& problems) {
    config::TableReader root(&doc, "", problems);
    config::read_model_settings(root, c.model);

    read_daemon(root, c);
    read_history(root, c);
    read_rt(root, c);
    read_plant_io(root, c);
    read_can(root, c);
    read_boom(root, c);
    read_safety(root, c);
    read_regulation(root, c);
    read_gains(root, c);
    read_speed(root, c);
    {
        auto t = root.table("calibrate");
        calibrate::read_calibrate_params(t, c.calibrate);
    }
    read_record_settings(doc, root, c, problems);
    root.finish();

    check_ordered_limits(c, problems);
    if (auto why = socket_path_problem(c.socket)) problems.push_back({"daemon.socket", *why});

    // Cross-table checks.
    const int boom_nozzles = c.boom.sections * c.boom.nozzles_per_section;
    if (c.backend == "sim" && boom_nozzles != c.model.plant.nozzle.count)
        problems.push_back(
            {"boom.nozzles_per_section", "gives " + std::to_string(boom_nozzles) + " nozzles (" +
                                             std::to_string(c.boom.sections) + " sections x " +
                                             std::to_string(c.boom.nozzles_per_section) +
                                             "); the simulated plant has plant.nozzle.count = " +
                                             std::to_string(c.model.plant.nozzle.count)});
    if (c.model.controller == "paper-smc") {
        const GainBound b = gain_bound(c);
        const double E = c.model.controllers.paper_smc.E;
        if (E >= b.e_max)
            problems.push_back(
                {"controller.paper-smc.E", "is " + config::format_number(E) + "; must be below " +
                                               config::format_number(b.e_max) + ": " + b.why});
    }
}

}  // namespace

config::ModelSettings daemon_model_defaults() {
    config::ModelSettings m;
    m.controllers.paper_smc.E = control::tuned_paper_smc_params().E;
    return m;
}

GainBound gain_bound(const DaemonConfig& c, const model::ReducedParams& design,
                     const std::string& design_name) {
    const double h = c.gains.h_max_s;
    GainBound b{control::e_max_theorem2(h),
                "Theorem 2, E < pi/(2 h_max) with gains.h_max_s = " + config::format_number(h) +
                    " s",
                design_name};
    if (c.gains.delta_max_v <= 0.0) return b;
    const std::string settings = " with h_max = " + config::format_number(h) +
                                 " s, delta_max = " + config::format_number(c.gains.delta_max_v) +
                                 " V, c0 = " + config::format_number(design.c0_v) +
                                 " V, c1 = " + config::format_number(design.c1_v) + " V of " +
                                 design_name;
    if (auto t4 = control::e_max_theorem4(h, design.c0_v, design.c1_v, c.gains.delta_max_v)) {
        if (*t4 < b.e_max) {
            b.e_max = *t4;
            b.why = "Theorem 4, E < pi (c1 - c0) / (2 h_max (c1 - c0 + delta_max))" + settings;
        }
        return b;
    }
    // A design whose gap c1 - c0 is narrower than delta_max (a calibration can measure one; the
    // configuration's check only sees [design]) is outside (42): Theorem 4 proves nothing there,
    // and Theorem 2 would ignore the dead zone's uncertainty and raise the bound as the gap
    // narrows. (47) carried on below (42) keeps it falling with the gap, to 0 with no gap.
    const double gap_v = std::max(0.0, design.c1_v - design.c0_v);
    b.e_max = std::numbers::pi * gap_v / (2.0 * h * (gap_v + c.gains.delta_max_v));
    b.why = "no theorem applies: delta_max is above c1 - c0, outside Theorem 4's (42); the bound is "
            "(47) carried below it, pi (c1 - c0) / (2 h_max (c1 - c0 + delta_max))" +
            settings + ". Lower [gains] delta_max_v to at most c1 - c0";
    return b;
}

GainBound gain_bound(const DaemonConfig& c) {
    return gain_bound(c, c.model.controllers.paper_smc.design,
                      c.design_configured ? "the stored calibration" : "[design]");
}

DaemonConfig parse_daemon_config(std::string_view text, std::string_view source) {
    const toml::table doc = config::parse_text(text, source);
    std::vector<config::Problem> problems;
    DaemonConfig c;
    read_all(doc, c, problems);
    config::throw_if_any(problems, source);
    return c;
}

std::optional<std::string> config_file_problem(const std::string& file) {
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) {
        const int err = errno;
        if (err == ENOENT)
            return "there is no such file: give the path of an existing sprayd.toml (the "
                   "installed one is /etc/sprayd/sprayd.toml; sprayd.toml(5) describes its keys)";
        return std::string(std::strerror(err)) +
               ": give a path sprayd can reach (every directory on it searchable)";
    }
    if (S_ISDIR(st.st_mode))
        return "is a directory, not a configuration file: give the path of the sprayd.toml in "
               "it (for example " +
               file + "/sprayd.toml)";
    if (::access(file.c_str(), R_OK) != 0)
        return std::string(std::strerror(errno)) +
               ": the file must be readable by the user sprayd runs as (ls -l " + file + ")";
    return std::nullopt;
}

DaemonConfig load_daemon_config(const std::string& file) {
    if (const auto why = config_file_problem(file))
        throw config::ConfigError(file + ": cannot read the configuration file: " + *why,
                                  {{file, *why}});
    std::ifstream in(file);
    if (!in)
        throw config::ConfigError(file + ": cannot read the configuration file",
                                  {{file, "cannot read"}});
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_daemon_config(ss.str(), file);
}

std::optional<std::string> socket_path_problem(const std::string& path) {
    constexpr std::size_t max = sizeof(sockaddr_un::sun_path) - 1;
    if (path.empty()) return "is empty; name the control socket's path";
    if (path.size() > max)
        return "is " + std::to_string(path.size()) +
               " characters long; a Unix socket path holds "
               "at most " +
               std::to_string(max) + ": pick a shorter one";
    return std::nullopt;
}

void check_overrides(const DaemonConfig& c) {
    std::vector<config::Problem> problems;
    if (auto why = socket_path_problem(c.socket)) problems.push_back({"--socket", *why});
    config::throw_if_any(problems, "the command line");
}

void apply_environment_defaults(DaemonConfig& c) {
    if (const char* rd = std::getenv("RUNTIME_DIRECTORY");
        rd && *rd && c.socket == "/run/sprayd/sprayd.sock")
        c.socket = std::string(rd) + "/sprayd.sock";
    if (const char* sd = std::getenv("STATE_DIRECTORY");
        sd && *sd && c.database == "/var/lib/sprayd/history.db")
        c.database = std::string(sd) + "/history.db";
}

}  // namespace sprayd::daemon
