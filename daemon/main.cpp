// sprayd: the boom-pressure controller daemon. Runs in the foreground (systemd style), owns the
// 1 kHz control loop, the plant I/O and the control socket.
#include <systemd/sd-daemon.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>

#include "asio.hpp"
#include "can_plant_io.hpp"
#include "control/registry.hpp"
#include "daemon_config.hpp"
#include "history/writer.hpp"
#include "log.hpp"
#include "rt_loop.hpp"
#include "server.hpp"
#include "sim_plant_io.hpp"
#include "version.hpp"

namespace asio = boost::asio;
using namespace sprayd;
using namespace sprayd::daemon;

namespace {

std::string default_config_path() {
    if (const char* d = std::getenv("CONFIGURATION_DIRECTORY"); d && *d)
        return std::string(d) + "/sprayd.toml";
    return "/etc/sprayd/sprayd.toml";
}

int check_config(const std::string& file) {
    try {
        const DaemonConfig c = load_daemon_config(file);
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

}  // namespace

namespace {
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

int main(int argc, char** argv) {
    CLI::App app{
        "sprayd: boom-pressure controller for agricultural sprayers.\n"
        "Runs in the foreground; logs to stderr (the journal under systemd)."};
    std::string config_file, scenario, socket_path, db_path, check_file, speed_replay;
    bool sim = false, no_rt = false;
    app.add_option("--config", config_file,
                   "Configuration file (default " + default_config_path() +
                       ", built-in defaults if it does not exist)");
    app.add_flag("--sim", sim, "Run on the simulated sprayer (the evaluation model in-process)");
    app.add_option("--scenario", scenario, "Scenario for the simulated sprayer (docs/SCENARIOS.md)")
        ->check(CLI::ExistingFile);
    app.add_option("--socket", socket_path,
                   "Control socket (default /run/sprayd/sprayd.sock, or "
                   "$RUNTIME_DIRECTORY/sprayd.sock)");
    app.add_option("--db", db_path,
                   "History database (default /var/lib/sprayd/history.db, or "
                   "$STATE_DIRECTORY/history.db)");
    app.add_flag("--no-rt", no_rt, "Do not ask for SCHED_FIFO or mlockall (development)");
    app.add_option("--speed-replay", speed_replay,
                   "Take the speed from a candump -l log at its own timing (the source \"replay\", "
                   "put first in [speed] order)")
        ->check(CLI::ExistingFile);
    std::string replay_rate = "1";
    app.add_option("--speed-replay-rate", replay_rate,
                   "How fast to replay: a factor of the log's timing (0.1 to 1000), or \"max\": "
                   "every speed frame in a control period of its own, as fast as the loop takes "
                   "them")
        ->default_str("1");
    app.add_option("--check-config", check_file,
                   "Check a configuration file, print a summary and exit")
        ->check(CLI::ExistingFile);
    app.set_version_flag("--version", "sprayd " + std::string(release()));
    CLI11_PARSE(app, argc, argv);

    if (!check_file.empty()) return check_config(check_file);

    // Signals first: a SIGTERM at any moment from here on ends the daemon cleanly (the set
    // holds a signal that arrives before its handler is attached).
    ::signal(SIGPIPE, SIG_IGN);
    // A history file that reaches RLIMIT_FSIZE must fail its write (EFBIG), not kill control.
    ::signal(SIGXFSZ, SIG_IGN);
    asio::io_context ioc;
    asio::signal_set signals(ioc, SIGINT, SIGTERM);

    DaemonConfig cfg;
    try {
        if (!config_file.empty()) {
            cfg = load_daemon_config(config_file);
        } else if (std::filesystem::exists(default_config_path())) {
            config_file = default_config_path();
            cfg = load_daemon_config(config_file);
        } else {
            log::notice("no configuration file at " + default_config_path() +
                        ": using the built-in defaults");
        }
    } catch (const config::ConfigError& e) {
        log::error(e.what());
        return 1;
    }
    apply_environment_defaults(cfg);
    if (!socket_path.empty()) cfg.socket = socket_path;
    if (!db_path.empty()) cfg.database = db_path;
    if (sim) cfg.backend = "sim";
    if (!scenario.empty()) cfg.scenario = scenario;

    // History: opened first, because it remembers what the operator last asked for.
    std::unique_ptr<history::Writer> hist;
    std::vector<std::string> restored_notes;
    if (cfg.history.enabled) {
        history::WriterConfig hc;
        hc.path = cfg.database;
        hc.commit_interval_s = cfg.history.commit_interval_s;
        hc.samples_days = cfg.history.samples_days;
        hc.seconds_days = cfg.history.seconds_days;
        hc.minutes_days = cfg.history.minutes_days;
        hc.max_backlog_rows =
            static_cast<std::size_t>(cfg.history.max_backlog_s * cfg.history.sample_hz);
        hist = std::make_unique<history::Writer>(hc);
        hist->open();
        const auto st = hist->status();
        if (st.set_aside_as)
            log::error("history: " + cfg.database + " was corrupt; set aside as " +
                       *st.set_aside_as + ", a new one started");
        if (!st.open)
            log::error("history: " + st.problem + "; control goes on without a history");
        else
            log::info("history: " + cfg.database);
        restored_notes = restore_settings(hist->restored(), cfg);
        for (const auto& n : restored_notes)
            log::info("restored from the history: " + n);
    }

    // Plant I/O.
    std::unique_ptr<PlantIo> io;
    try {
        if (cfg.backend == "sim") {
            sim::Scenario sc;
            sc.plant = cfg.model.plant;
            if (!cfg.scenario.empty()) sc = sim::load_scenario(cfg.scenario, cfg.model.plant);
            io = std::make_unique<SimPlantIo>(sc, cfg.boom.sections, cfg.boom.nozzles_per_section,
                                              cfg.initial_setpoint_bar);
            log::info("plant: simulated sprayer" +
                      (cfg.scenario.empty() ? std::string() : ", scenario " + cfg.scenario));
        } else {
            io = std::make_unique<CanPlantIo>(open_socketcan(cfg.can), cfg.can, cfg.boom.sections,
                                              cfg.boom.nozzles_per_section);
            log::info("plant: CAN on " + cfg.can.interface);
        }
    } catch (const config::ConfigError& e) {
        log::error(e.what());
        return 1;
    } catch (const std::exception& e) {
        log::error(std::string("cannot open the plant I/O: ") + e.what());
        return 1;
    }

    // Controllers: every one built now, so a switch at run time allocates nothing.
    std::vector<std::unique_ptr<control::Controller>> controllers;
    std::vector<std::string> names;
    std::size_t active = 0;
    for (auto n : control::controller_names()) {
        if (n == cfg.model.controller) active = names.size();
        names.emplace_back(n);
        controllers.push_back(control::make_controller(n, cfg.model.controllers, cfg.period_s));
    }
    control::Supervisor sup(cfg.safety, cfg.regulation, cfg.boom.nozzle);
    sup.set_pressure_setpoint(cfg.initial_setpoint_bar);
    sup.set_rate(cfg.initial_rate_lha);
    sup.set_mode(control::Mode::off);  // start-up is always in off

    RtOptions ro;
    ro.period_s = cfg.period_s;
    ro.realtime = !no_rt;
    ro.priority = cfg.rt_priority;
    ro.lock_memory = cfg.lock_memory;
    double replay_scale = 1.0;  // 0: as fast as possible
    if (replay_rate != "max") {
        try {
            std::size_t used = 0;
            replay_scale = std::stod(replay_rate, &used);
            if (used != replay_rate.size() || !(replay_scale >= 0.1 && replay_scale <= 1000.0))
                throw std::invalid_argument("range");
        } catch (const std::exception&) {
            log::error("--speed-replay-rate: \"" + replay_rate +
                       "\" is neither a factor from 0.1 to 1000 nor \"max\"");
            return 1;
        }
    } else {
        replay_scale = 0.0;
    }
    if (!speed_replay.empty()) {
        auto& order = cfg.speed.order;
        std::erase_if(
            order, [](const speed::SourceSetting& o) { return o.source == speed::Source::replay; });
        // Compressed time shows the log's accelerations scale^2 times larger; with "max" the
        // log's timing is gone altogether, so the bound does not apply to it.
        const double accel_scale = replay_scale > 0.0 ? replay_scale * replay_scale
                                                      : std::numeric_limits<double>::infinity();
        const double stale_s = replay_scale > 0.0 ? 0.3 : 1.0;
        order.insert(order.begin(), {speed::Source::replay, stale_s, accel_scale});
    }
    RtLoop rt(ro, *io, sup, std::move(controllers), active, cfg.speed);
    std::unique_ptr<ReplaySpeedSource> replay;
    if (!speed_replay.empty()) {
        try {
            replay = std::make_unique<ReplaySpeedSource>(speed_replay, cfg.speed_can, replay_scale);
        } catch (const config::ConfigError& e) {
            log::error(e.what());
            return 1;
        }
        rt.set_replay_speed(replay.get());
        log::info("speed: replaying " + speed_replay + " (" + std::to_string(replay->ours()) + " " +
                  cfg.speed_can.message + " frames of " + std::to_string(replay->frames()) + ")");
    }
    std::unique_ptr<GpsdSpeedSource> gpsd_speed;
    for (const auto& o : cfg.speed.order) {
        if (o.source != speed::Source::gpsd) continue;
        gpsd_speed = std::make_unique<GpsdSpeedSource>(cfg.speed_gpsd);
        rt.set_gpsd_speed(gpsd_speed.get());
        log::info("speed: GPS speed over ground from gpsd at " + cfg.speed_gpsd.host + ":" +
                  cfg.speed_gpsd.port);
    }
    std::unique_ptr<CanSpeedSource> can_speed;
    for (const auto& o : cfg.speed.order) {
        if (o.source != speed::Source::can) continue;
        try {
            can_speed = std::make_unique<CanSpeedSource>(open_socketcan_speed(cfg.speed_can),
                                                         cfg.speed_can);
            rt.set_can_speed(can_speed.get());
            log::info("speed: " + cfg.speed_can.message + " speed on " + cfg.speed_can.interface);
        } catch (const std::exception& e) {
            // Not fatal: the source counts as lost and the next one in the order stands in.
            log::warning(std::string("speed source can unavailable: ") + e.what());
        }
    }

    Server server(ioc, cfg, rt, names, active, hist.get());
    try {
        server.start();
    } catch (const std::exception& e) {
        log::error(std::string("cannot serve the control socket: ") + e.what());
        return 1;
    }
    if (hist) {
        hist->start();
        server.record_startup(restored_notes);
    }
    rt.start();
    if (replay) replay->start();
    if (gpsd_speed) gpsd_speed->start();
    log::info("serving " + cfg.socket + "; controller " + names[active] + "; mode off");

    asio::steady_timer warn_timer(ioc, std::chrono::milliseconds(100));
    warn_timer.async_wait([&](boost::system::error_code ec) {
        if (!ec && !rt.startup_warnings().empty()) log::warning(rt.startup_warnings());
    });

    // STATUS= for systemctl status, at the configured period.
    asio::steady_timer status_timer(ioc);
    std::function<void()> status_tick = [&] {
        sd_notify(0, ("STATUS=" + server.systemd_status()).c_str());
        status_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(cfg.status_period_s)));
        status_timer.async_wait([&](boost::system::error_code ec) {
            if (!ec) status_tick();
        });
    };
    status_tick();

    // WATCHDOG=1 only while the control loop is alive: its heartbeat must have moved.
    asio::steady_timer wd_timer(ioc);
    std::uint64_t usec = 0;
    std::uint64_t last_beat = rt.heartbeat();
    bool stalled_logged = false;
    std::function<void()> wd_tick = [&] {
        const std::uint64_t beat = rt.heartbeat();
        if (beat != last_beat) {
            sd_notify(0, "WATCHDOG=1");
            stalled_logged = false;
        } else if (!stalled_logged) {
            log::error("control loop stalled: withholding the watchdog");
            stalled_logged = true;
        }
        last_beat = beat;
        wd_timer.expires_after(std::chrono::microseconds(usec / 2));
        wd_timer.async_wait([&](boost::system::error_code ec) {
            if (!ec) wd_tick();
        });
    };
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
        wd_timer.expires_after(std::chrono::microseconds(usec / 2));
        wd_timer.async_wait([&](boost::system::error_code ec) {
            if (!ec) wd_tick();
        });
    }

    signals.async_wait([&](boost::system::error_code ec, int sig) {
        if (ec) return;
        log::info(std::string("stopping on ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT"));
        sd_notify(0, "STOPPING=1");
        rt.stop();  // the valve holds, sections close
        server.stop();
        status_timer.cancel();
        wd_timer.cancel();
        warn_timer.cancel();
        ioc.stop();
    });
    sd_notify(0, "READY=1");  // serving, the loop running, every handler in place
    ioc.run();
    rt.stop();
    server.record_shutdown();
    server.stop();
    if (hist) hist->stop();  // the last rows committed
    log::info("stopped: valve holding, sections closed");
    return 0;
}
