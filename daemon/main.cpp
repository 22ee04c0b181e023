// sprayd: the boom-pressure controller daemon. Runs in the foreground (systemd style), owns the
// 1 kHz control loop, the plant I/O and the control socket.
#include <pthread.h>
#include <systemd/sd-daemon.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

#include "asio.hpp"
#include "can_plant_io.hpp"
#include "control/registry.hpp"
#include "daemon_config.hpp"
#include "history/writer.hpp"
#include "lifecycle.hpp"
#include "log.hpp"
#include "paths.hpp"
#include "reload.hpp"
#include "position_source.hpp"
#include "rt_loop.hpp"
#include "server.hpp"
#include "sim_plant_io.hpp"
#include "version.hpp"
#include "speed_sources.hpp"
#include "systemd_notify.hpp"

namespace asio = boost::asio;
using namespace sprayd;
using namespace sprayd::daemon;

namespace {

/// Start-up cannot go on: the message is logged, the exit status is 1.
struct StartupError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Options {
    std::string config_file, scenario, socket_path, db_path, check_file, speed_replay;
    std::string replay_rate = "1";
    std::string log_level = "info";
    bool sim = false, no_rt = false;
};

std::string default_config_path() {
    if (const char* d = std::getenv("CONFIGURATION_DIRECTORY"); d && *d)
        return std::string(d) + "/sprayd.toml";
    return "/etc/sprayd/sprayd.toml";
}

/// A file option's check (CLI11's own says only "File does not exist"): the path, what is
/// wrong with it, and what the option takes.
CLI::Validator existing_file(const std::string& takes) {
    return CLI::Validator(
        [takes](std::string& path) -> std::string {
            std::error_code ec;
            if (std::filesystem::is_regular_file(path, ec)) return "";
            const bool there = std::filesystem::exists(path, ec);
            return path + (there ? ": is not a file" : ": there is no such file") +
                   ": give the path of " + takes;
        },
        "FILE");
}

/// The command line into `o`; an exit status when there is nothing more to do (--help, an
/// error, --version).
std::optional<int> parse_command_line(int argc, char** argv, Options& o) {
    CLI::App app{
        "sprayd: boom-pressure controller for agricultural sprayers.\n"
        "Runs in the foreground; logs to stderr (the journal under systemd)."};
    app.add_option("--config", o.config_file,
                   "Configuration file (default " + default_config_path() +
                       ", built-in defaults if it does not exist)");
    app.add_flag("--sim", o.sim, "Run on the simulated sprayer (the evaluation model in-process)");
    app.add_option("--scenario", o.scenario,
                   "Scenario for the simulated sprayer (docs/SCENARIOS.md)")
        ->check(existing_file("a scenario file (examples in /usr/share/sprayd/scenarios/)"));
    app.add_option("--socket", o.socket_path,
                   "Control socket (default /run/sprayd/sprayd.sock, or "
                   "$RUNTIME_DIRECTORY/sprayd.sock)");
    app.add_option("--db", o.db_path,
                   "History database (default /var/lib/sprayd/history.db, or "
                   "$STATE_DIRECTORY/history.db)");
    app.add_flag("--no-rt", o.no_rt, "Do not ask for SCHED_FIFO or mlockall (development)");
    app.add_option("--speed-replay", o.speed_replay,
                   "Take the speed from a candump -l log at its own timing (the source \"replay\", "
                   "put first in [speed] order)")
        ->check(existing_file("a candump -l log (candump -l can0 writes one)"));
    app.add_option("--speed-replay-rate", o.replay_rate,
                   "How fast to replay: a factor of the log's timing (0.1 to 1000), or \"max\": "
                   "every speed frame in a control period of its own, as fast as the loop takes "
                   "them")
        ->default_str("1")
        ->check([](const std::string& v) {
            return parse_replay_rate(v) ? std::string()
                                        : "\"" + v + "\" is neither a factor from 0.1 to 1000 "
                                                      "nor \"max\"";
        });
    app.add_option("--check-config", o.check_file,
                   "Check a configuration file, print a summary and exit");
    app.add_option("--log-level", o.log_level,
                   "The least important messages logged: error, warning, notice or info")
        ->default_str("info")
        ->check(CLI::IsMember({"error", "warning", "notice", "info"}));
    app.set_version_flag("--version", "sprayd " + std::string(release()));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // CLI11's own codes (105...) are not sprayd's: a usage error is 2 (sprayd(8)).
        return app.exit(e) == 0 ? 0 : 2;
    }
    return std::nullopt;
}

int check_config(const std::string& file) {
    // A path that is no readable file is the option's value, not the configuration: a usage
    // error (2), as sprayd(8) says, with what to do.
    if (const auto why = config_file_problem(file)) {
        std::fprintf(stderr, "%s: cannot read the configuration file: %s\n", file.c_str(),
                     why->c_str());
        return 2;
    }
    try {
        const DaemonConfig c = load_daemon_config(file);
        // The scenario is part of what start-up refuses, so it is part of the check.
        if (c.backend == "sim" && !c.scenario.empty())
            (void)sim::load_scenario(c.scenario, c.model.plant, c.boom.sections);
        const GainBound b = gain_bound(c);
        std::printf("%s: ok\n", file.c_str());
        std::printf("  plant I/O %s, controller %s, %d sections x %d nozzles\n", c.backend.c_str(),
                    c.model.controller.c_str(), c.boom.sections, c.boom.nozzles_per_section);
        std::printf("  paper-smc gains E = %g, a = %g, h-hat = %g s; bound E < %.4g (%s)\n",
                    c.model.controllers.paper_smc.E, c.model.controllers.paper_smc.a,
                    c.model.controllers.paper_smc.hhat_s, b.e_max, b.why.c_str());
        std::printf("  socket %s, database %s, control group %s\n", c.socket.c_str(),
                    c.database.c_str(), c.control_group.c_str());
        return 0;
    } catch (const config::ConfigError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
}

// What the last run left in the history replaces the configuration's initial values; the mode
// always starts in off. Values that the present configuration does not allow are ignored.
std::vector<std::string> restore_settings(const sprayd::history::Restored& r, DaemonConfig& cfg) {
    std::vector<std::string> notes;
    auto number = [&](const char* key, double lo, double hi) -> std::optional<double> {
        const auto it = r.state.find(key);
        if (it == r.state.end()) return std::nullopt;
        try {
            std::size_t used = 0;
            const double v = std::stod(it->second, &used);
            if (used == it->second.size() && v >= lo && v <= hi) return v;
        } catch (const std::exception&) {
        }
        log::warning(std::string("history: ignoring the stored ") + key + " = " + it->second +
                     " (outside what the configuration allows)");
        return std::nullopt;
    };
    if (auto v = number("setpoint_bar", cfg.regulation.min_bar, cfg.regulation.max_bar)) {
        cfg.initial_setpoint_bar = *v;
        notes.push_back("set-point " + config::format_number(*v) + " bar");
    }
    if (auto v = number("rate_lha", 1.0, 2000.0)) {
        cfg.initial_rate_lha = *v;
        notes.push_back("rate " + config::format_number(*v) + " L/ha");
    }
    auto& g = cfg.model.controllers.paper_smc;
    const auto E = number("gains_E", 0.0, 1000.0), a = number("gains_a", 0.0, 1000.0),
               h = number("gains_hhat", 0.0, 1.0);
    if (E && a && h && *E >= gain_bound(cfg).e_max) {
        // Forced beyond the bound last time: that was for that session, not for a restart.
        log::warning("history: not restoring E = " + config::format_number(*E) +
                     ", beyond the stability bound " +
                     config::format_number(gain_bound(cfg).e_max) +
                     "; starting with the configured gains");
    } else if (E && a && h) {
        g.E = *E;
        g.a = *a;
        g.hhat_s = *h;
        notes.push_back("gains E=" + config::format_number(*E) + " a=" + config::format_number(*a) +
                        " hhat=" + config::format_number(*h));
    }
    if (const auto it = r.state.find("controller"); it != r.state.end()) {
        bool known = false;
        for (auto n : control::controller_names())
            known = known || n == it->second;
        if (known) {
            cfg.model.controller = it->second;
            notes.push_back("controller " + it->second);
        }
    }
    return notes;
}
}  // namespace

namespace {

/// The configuration file (or the built-in defaults), then the command line over it.
DaemonConfig load_config(Options& o) {
    DaemonConfig cfg;
    try {
        if (!o.config_file.empty()) {
            cfg = load_daemon_config(o.config_file);
        } else if (std::filesystem::exists(default_config_path())) {
            o.config_file = default_config_path();
            cfg = load_daemon_config(o.config_file);
        } else {
            log::notice("no configuration file at " + default_config_path() +
                        ": using the built-in defaults");
        }
        apply_environment_defaults(cfg);
        if (!o.socket_path.empty()) cfg.socket = o.socket_path;
        if (!o.db_path.empty()) cfg.database = o.db_path;
        if (o.sim) cfg.backend = "sim";
        if (!o.scenario.empty()) cfg.scenario = o.scenario;
        check_overrides(cfg);
    } catch (const config::ConfigError& e) {
        throw StartupError(e.what());
    }
    return cfg;
}

/// The history, opened first because it remembers what the operator last asked for; `notes`
/// gets what was restored from it. Null when the history is off.
std::unique_ptr<history::Writer> open_history(DaemonConfig& cfg, std::vector<std::string>& notes) {
    if (!cfg.history.enabled) return nullptr;
    try {
        if (const auto made = make_last_directory(cfg.database, 0750, "the history"))
            log::notice("made the directory " + *made + " for the history");
    } catch (const std::runtime_error& e) {
        // The writer's open then fails and says so: control goes on without a history.
        log::error(std::string("history: ") + e.what());
    }
    history::WriterConfig hc;
    hc.path = cfg.database;
    hc.commit_interval_s = cfg.history.commit_interval_s;
    hc.samples_days = cfg.history.samples_days;
    hc.seconds_days = cfg.history.seconds_days;
    hc.minutes_days = cfg.history.minutes_days;
    hc.max_backlog_rows =
        static_cast<std::size_t>(cfg.history.max_backlog_s * cfg.history.sample_hz);
    auto hist = std::make_unique<history::Writer>(hc);
    hist->open();
    const auto st = hist->status();
    if (st.set_aside_as)
        log::error("history: " + cfg.database + " was corrupt; set aside as " + *st.set_aside_as +
                   ", a new one started");
    if (!st.open)
        log::error("history: " + st.problem + "; control goes on without a history");
    else
        log::info("history: " + cfg.database);
    notes = restore_settings(hist->restored(), cfg);
    for (const auto& n : notes)
        log::info("restored from the history: " + n);
    return hist;
}

// The CAN adapter may come up after sprayd at boot (a USB adapter, its driver and the can
// modules loading, the interface not yet made): a bounded wait, said in the log and in the
// unit's status, then a clear failure naming the interface.
int open_can_waiting(const DaemonConfig& cfg) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    for (int attempt = 1;; ++attempt) {
        try {
            return open_socketcan(cfg.can);
        } catch (const std::system_error& e) {
            const int err = e.code().value();
            const bool not_yet = err == ENODEV || err == ENXIO || err == EAFNOSUPPORT;
            const double waited_s = std::chrono::duration<double>(clock::now() - start).count();
            if (!not_yet) throw;
            if (waited_s >= cfg.can_wait_s)
                throw std::runtime_error(
                    std::string(e.what()) + " (waited " +
                    config::format_number(std::round(waited_s)) + " s for it, [can] interface_wait_s; check the adapter and `ip link show " +
                    cfg.can.interface + "`)");
            if (attempt == 1)
                log::warning("CAN interface " + cfg.can.interface + " is not there yet (" +
                             e.code().message() + "); waiting up to " +
                             config::format_number(cfg.can_wait_s) + " s for it");
            sd_notify(0, ("STATUS=waiting for CAN interface " + cfg.can.interface + " (" +
                          config::format_number(std::round(waited_s)) + " s of " +
                          config::format_number(cfg.can_wait_s) + " s)")
                             .c_str());
            std::this_thread::sleep_for(std::chrono::milliseconds(250));
        }
    }
}

std::unique_ptr<PlantIo> open_plant_io(const DaemonConfig& cfg) {
    try {
        if (cfg.backend == "sim") {
            sim::Scenario sc;
            sc.plant = cfg.model.plant;
            if (!cfg.scenario.empty())
                sc = sim::load_scenario(cfg.scenario, cfg.model.plant, cfg.boom.sections);
            log::info("plant: SIMULATOR, the simulated sprayer" +
                      (cfg.scenario.empty() ? std::string() : ", scenario " + cfg.scenario));
            return std::make_unique<SimPlantIo>(sc, cfg.boom.sections, cfg.boom.nozzles_per_section,
                                                cfg.initial_setpoint_bar,
                                                cfg.safety.overpressure_clear_bar);
        }
        auto io = std::make_unique<CanPlantIo>(open_can_waiting(cfg), cfg.can, cfg.boom.sections,
                                               cfg.boom.nozzles_per_section);
        log::info("plant: CAN on " + cfg.can.interface);
        return io;
    } catch (const config::ConfigError& e) {
        throw StartupError(e.what());
    } catch (const std::exception& e) {
        throw StartupError(std::string("cannot open the plant I/O: ") + e.what());
    }
}

/// A simulated sprayer without a scenario's speed has none to give: "sim" leaves the speed
/// order, so that its silence is not taken for a lost source (speed_fallback at start-up).
void drop_silent_sim_speed(DaemonConfig& cfg, const PlantIo& io) {
    if (cfg.backend != "sim" || io.gives_speed()) return;
    const auto n = std::erase_if(cfg.speed.order, [](const speed::SourceSetting& s) {
        return s.source == speed::Source::sim;
    });
    if (n > 0)
        log::info("speed: the simulated sprayer has no scenario speed; type one with "
                  "\"sprayctl set speed KMH\"");
}

/// Every controller, built now so that a switch at run time allocates nothing.
struct Controllers {
    std::vector<std::unique_ptr<control::Controller>> all;
    std::vector<std::string> names;
    std::size_t active = 0;
};
Controllers build_controllers(const DaemonConfig& cfg) {
    Controllers c;
    for (auto n : control::controller_names()) {
        if (n == cfg.model.controller) c.active = c.names.size();
        c.names.emplace_back(n);
        c.all.push_back(control::make_controller(n, cfg.model.controllers, cfg.period_s));
    }
    return c;
}

SpeedOptions speed_options(const Options& o) {
    const auto scale = parse_replay_rate(o.replay_rate);
    if (!scale)
        throw StartupError("--speed-replay-rate: \"" + o.replay_rate +
                           "\" is neither a factor from 0.1 to 1000 nor \"max\"");
    return {o.speed_replay, *scale};
}

RtOptions rt_options(const DaemonConfig& cfg, const Options& o) {
    RtOptions ro;
    ro.period_s = cfg.period_s;
    ro.realtime = !o.no_rt;
    ro.priority = cfg.rt_priority;
    ro.lock_memory = cfg.lock_memory;
    return ro;
}

/// "SIMULATOR, " on the simulated sprayer: wherever a person reads the daemon's state
/// (`systemctl status`, the journal) nobody takes it for a sprayer under control.
std::string simulator_prefix(const DaemonConfig& cfg) {
    return cfg.backend == "sim" ? "SIMULATOR, " : "";
}

void log_started(const DaemonConfig& cfg, const std::string& controller) {
    const std::string plant = cfg.backend == "sim"
                                  ? "SIMULATOR (the simulated sprayer, no valve is driven)"
                                  : "CAN on " + cfg.can.interface;
    log::info("sprayd " + std::string(release()) + " serving " + cfg.socket + "; plant " + plant +
                  "; controller " + controller + "; mode off",
              {{"SPRAYD_EVENT", "startup"},
               {"SPRAYD_BACKEND", cfg.backend},
               {"SPRAYD_MODE", "off"},
               {"SPRAYD_CONTROLLER", controller}});
}

/// From the configuration to the io thread's end; returns the exit status.
// The loop locks every page sprayd maps (mlockall): a thread's whole stack is then resident,
// and glibc's default stack is RLIMIT_STACK (8 MiB) per thread. No thread of sprayd recurses
// deeply (SQLite, the coverage union and JSON stay well under 1 MiB), so 2 MiB is ample and
// keeps the daemon near 20 MiB rather than 50. AddressSanitizer's frames need the default.
void small_thread_stacks() {
#ifndef __SANITIZE_ADDRESS__
    pthread_attr_t a;
    if (pthread_attr_init(&a) != 0) return;
    if (pthread_attr_setstacksize(&a, std::size_t{2} << 20) == 0) pthread_setattr_default_np(&a);
    pthread_attr_destroy(&a);
#endif
}

int serve(asio::io_context& ioc, Lifecycle& life, Options& o) {
    const SpeedOptions so = speed_options(o);
    DaemonConfig cfg = load_config(o);
    put_replay_first(cfg, so);
    // A stored calibration first: the gains restored from the history are judged by the bound on
    // the design the controllers will run on.
    if (const std::string cal = apply_stored_calibration(cfg); !cal.empty()) log::info(cal);
    if (const GainBound b = gain_bound(cfg);
        cfg.design_configured && cfg.model.controllers.paper_smc.E >= b.e_max)
        log::warning("controller.paper-smc.E = " +
                     config::format_number(cfg.model.controllers.paper_smc.E) +
                     " is not below the bound " + config::format_number(b.e_max) + " (" + b.why +
                     "): lower it with set_gains before running paper-smc");
    std::vector<std::string> restored;
    const std::unique_ptr<history::Writer> hist = open_history(cfg, restored);
    const std::unique_ptr<PlantIo> io = open_plant_io(cfg);
    drop_silent_sim_speed(cfg, *io);
    Controllers ctl = build_controllers(cfg);
    calibrate::Sequence calibration(cfg.calibrate, cfg.period_s);
    control::Supervisor sup(cfg.safety, cfg.regulation, cfg.boom.nozzle);
    sup.set_design(cfg.model.controllers.sprayd.design,
                   cfg.boom.sections * cfg.boom.nozzles_per_section);
    sup.set_pressure_setpoint(cfg.initial_setpoint_bar);
    sup.set_rate(cfg.initial_rate_lha);
    sup.set_mode(control::Mode::off);  // start-up is always in off
    RtLoop rt(rt_options(cfg, o), *io, sup, std::move(ctl.all), ctl.active, cfg.speed);
    rt.set_calibration(&calibration);
    SpeedSources speeds;
    try {
        speeds = make_speed_sources(cfg, so);
    } catch (const config::ConfigError& e) {
        throw StartupError(e.what());
    }
    for (std::size_t i = 0; i < speeds.size(); ++i)
        rt.set_speed_source(static_cast<speed::Source>(i), speeds[i].get());

    Server server(ioc, cfg, rt, ctl.names, ctl.active, hist.get());
    try {
        server.set_position_source(make_position_source(cfg));
    } catch (const config::ConfigError& e) {
        throw StartupError(e.what());
    }
    try {
        server.start();
    } catch (const std::exception& e) {
        throw StartupError(std::string("cannot serve the control socket: ") + e.what());
    }
    if (hist) {
        hist->start();
        server.record_startup(restored);
    }
    rt.start();
    for (auto& s : speeds)
        if (s) s->start();
    log_started(cfg, ctl.names[ctl.active]);
    SystemdNotifier notifier(ioc, rt, cfg.status_period_s,
                             [&] { return simulator_prefix(cfg) + server.systemd_status(); });
    notifier.start();
    sd_notify(0, "READY=1");  // serving, the loop running, every handler in place
    ConfigReloader reloader(o.config_file, cfg);
    life.on_reload([&] {
        sd_notify(0, "RELOADING=1");
        const ReloadResult r = reloader.reload();
        const log::Fields fields{{"SPRAYD_EVENT", "reload"},
                                 {"SPRAYD_RELOAD", r.valid ? "applied" : "kept"}};
        for (const auto& line : ConfigReloader::describe(r, o.config_file))
            r.valid ? log::notice(line, fields) : log::error(line, fields);
        server.record_reload(r);
        sd_notify(0, "READY=1");
    });
    const int status = life.run([&] {
        sd_notify(0, "STOPPING=1");
        rt.stop();  // the valve holds, sections close
        server.stop();
        notifier.stop();
        ioc.stop();
    });
    for (auto& s : speeds)
        if (s) s->stop();
    server.record_shutdown();
    if (hist) hist->stop();  // the last rows committed
    log::info("stopped: valve holding, sections closed", {{"SPRAYD_EVENT", "stop"}});
    return status;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (const auto rc = parse_command_line(argc, argv, o)) return *rc;
    if (!o.check_file.empty()) return check_config(o.check_file);
    log::set_max_priority(log::parse_level(o.log_level).value_or(6));
    ::signal(SIGPIPE, SIG_IGN);
    // A history file that reaches RLIMIT_FSIZE must fail its write (EFBIG), not kill control.
    ::signal(SIGXFSZ, SIG_IGN);
    small_thread_stacks();
    asio::io_context ioc;
    // Signals next: from here on none of them ends sprayd without the safe stop (the set holds
    // a signal that arrives before its handler is attached).
    Lifecycle life(ioc);
    try {
        return serve(ioc, life, o);
    } catch (const StartupError& e) {
        // One entry per line of the message (a configuration's list of problems).
        std::string_view what = e.what();
        for (std::size_t nl; (nl = what.find('\n')) != std::string_view::npos;
             what.remove_prefix(nl + 1))
            log::error(what.substr(0, nl));
        log::error(what);
        return 1;
    }
}
