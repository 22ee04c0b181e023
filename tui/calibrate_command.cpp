#include "calibrate_command.hpp"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "client.hpp"
#include "local_time.hpp"

namespace sprayd::tui {

using nlohmann::json;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_interrupt(int) {
    g_interrupted = 1;
}

// The estimates as the protocol lists them, with their units and the [design] key they replace.
struct Row {
    const char* key;
    const char* unit;
    const char* design_key;
};
constexpr Row kRows[] = {
    {"km_close", "deg/(V s)", "km_deg_per_vs"}, {"km_open", "deg/(V s)", "km_deg_per_vs"},
    {"c0_close", "V", "c0_v"},                  {"c1_close", "V", "c1_v"},
    {"c0_open", "V", "c0_v"},                   {"c1_open", "V", "c1_v"},
    {"delay_close_s", "s", "delay_closing_s"},  {"delay_open_s", "s", "delay_opening_s"},
    {"lag_s", "s", nullptr},                    {"alpha", "sqrt(Pa)", "alpha"},
    {"beta", "sqrt(Pa) deg", "beta"},           {"gamma", "deg", "gamma_deg"},
    {"ripple_hz", "Hz", nullptr},
};

void print_result(const json& r, const json& design) {
    std::printf("%-14s %14s %12s %14s  %s\n", "", "measured", "sd", "[design]", "unit");
    const json refused = r.value("refused", json::object());
    for (const Row& row : kRows) {
        std::string d = "";
        if (row.design_key && design.contains(row.design_key)) {
            char b[32];
            std::snprintf(b, sizeof b, "%.5g", design[row.design_key].get<double>());
            d = b;
        }
        if (r.contains(row.key)) {
            std::printf("%-14s %14.5g %12.3g %14s  %s\n", row.key, r[row.key].get<double>(),
                        r.value(std::string(row.key) + "_sd", 0.0), d.c_str(), row.unit);
        } else {
            std::printf("%-14s %14s %12s %14s  %s: %s\n", row.key, "refused", "", d.c_str(),
                        row.unit, refused.value(row.key, "").c_str());
        }
    }
    if (r.contains("e_max")) {
        const json s = r["suggested"];
        const double E = s.value("E", 0.0), a = s.value("a", 0.0), hhat = s.value("hhat", 0.0);
        std::printf(
            "Theorem 2: E must stay below %.4g 1/s for the larger delay; suggested for "
            "paper-smc: E = %.4g 1/s, a = %.4g 1/s, hhat = %.4g s (to use them: sprayctl "
            "gains E=%.4g a=%.4g hhat=%.4g)\n",
            r["e_max"].get<double>(), E, a, hhat, E, a, hhat);
    }
    std::printf("lag measured at %.2f bar; %s\n", r.value("lag_at_bar", 0.0),
                r.value("angle_reference", false)
                    ? "K_m, beta, gamma from the open end stop"
                    : "no angle reference: K_m, beta, gamma relative to [design]'s K_m");
    for (const auto& n : r.value("notes", json::array()))
        std::printf("note: %s\n", n.get<std::string>().c_str());
}

bool refused(const json& r) {
    if (r.value("class", "") != "error") return false;
    std::fprintf(stderr, "sprayctl calibrate: %s: %s\n", r.value("code", "error").c_str(),
                 r.value("message", "").c_str());
    return true;
}

json calibrate(Client& c, const std::string& action, json extra = json::object()) {
    extra["class"] = "calibrate";
    extra["action"] = action;
    return c.request(extra);
}

bool ask_keep() {
    if (!::isatty(0)) return false;
    std::printf("Keep this calibration (the controllers take it with the mode off)? [y/N] ");
    std::fflush(stdout);
    std::string line;
    if (!std::getline(std::cin, line)) return false;
    return !line.empty() && (line[0] == 'y' || line[0] == 'Y');
}

// Follows the run until it ends; Ctrl-C aborts it. Returns the last `calibrate show`.
json follow(Client& c, bool as_json) {
    std::string last;
    bool abort_sent = false;
    for (;;) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        if (g_interrupted && !abort_sent) {
            abort_sent = true;
            std::fprintf(stderr, "\nsprayctl: aborting the calibration\n");
            refused(calibrate(c, "abort"));
        }
        const json st = calibrate(c, "show");
        if (refused(st)) return st;
        const std::string state = st.value("state", "idle");
        if (state == "running") {
            // A line when the phase or the whole percent moves on, not every 250 ms: a
            // two-minute run stays readable in a log.
            const double percent = st.value("percent", 0.0);
            const std::string phase = st.value("phase", "");
            const std::string step = phase + " " + std::to_string(static_cast<int>(percent));
            if (step != last) {
                std::fprintf(as_json ? stderr : stdout, "[%5.1f%%] %6.1f s  %-20s %s\n", percent,
                             st.value("elapsed_s", 0.0), phase.c_str(),
                             st.value("measuring", "").c_str());
                std::fflush(as_json ? stderr : stdout);
                last = step;
            }
            continue;
        }
        if (state == "fitting") {
            // The fits take seconds after the sequence's last phase: say so once, not nothing.
            if (last != "fitting") {
                std::fprintf(as_json ? stderr : stdout,
                             "fitting the record: seconds, longer on a small gas charge\n");
                std::fflush(as_json ? stderr : stdout);
                last = "fitting";
            }
            continue;
        }
        return st;
    }
}

}  // namespace

void add_calibrate_command(CLI::App& app, CalibrateOptions& opt) {
    auto* c = app.add_subcommand(
        "calibrate",
        "Measure the valve and the circuit (K_m, dead zone, delays, lag, map (20), ripple) "
        "with the boom open; Ctrl-C aborts");
    c->add_flag("--dry-run", opt.dry_run, "Check that it can start and show the plan; move nothing");
    c->add_flag("--yes", opt.yes, "Keep the result without asking");
    c->add_flag("--show", opt.show, "Show the stored calibration (and a result waiting)");
    c->add_flag("--forget", opt.forget, "Remove the stored calibration (the controllers take [design] with the mode off)");
    c->add_flag("--discard", opt.discard, "Drop a result waiting for confirmation");
    c->fallthrough();
}

int run_calibrate(const CalibrateOptions& opt, const std::string& socket, bool as_json) {
    try {
        Client c(socket.empty() ? default_socket() : socket);
        if (opt.show || opt.forget || opt.discard) {
            const json r = calibrate(c, opt.forget ? "forget" : opt.discard ? "discard" : "show");
            if (refused(r)) return 1;
            if (as_json || opt.forget || opt.discard) {
                std::printf("%s\n", r.dump().c_str());
                return 0;
            }
            const json design = r.value("design", json::object());
            if (r.contains("stored")) {
                const json s = r["stored"];
                std::printf("stored calibration of %s by %s%s\n",
                            local_time_text(s.value("when", "")).c_str(),
                            s.value("by", "").c_str(),
                            s.value("in_use", false) ? " (in use)"
                                                     : " (in use once the mode is off)");
                print_result(s.value("values", json::object()), design);
            } else {
                std::printf("no stored calibration: the controllers use [design]\n");
            }
            if (r.contains("pending")) {
                std::printf("\nresult waiting for confirmation (sprayctl calibrate --yes keeps "
                            "the next one; --discard drops it):\n");
                print_result(r["pending"], design);
            }
            return 0;
        }
        const json plan = calibrate(c, "start", {{"dry_run", opt.dry_run}});
        if (refused(plan)) return 1;
        if (opt.dry_run || !as_json) {
            const json p = plan.value("plan", json::object());
            if (as_json) {
                std::printf("%s\n", plan.dump().c_str());
                return 0;
            }
            std::printf("%s: %g to %g bar, at most %g s, at most %g V\n",
                        opt.dry_run ? "would run" : "running", p.value("min_bar", 0.0),
                        p.value("max_bar", 0.0), p.value("max_s", 0.0),
                        p.value("voltage_max_v", 0.0));
            for (const auto& ph : p.value("phases", json::array()))
                std::printf("  %-20s %s\n", ph.value("phase", "").c_str(),
                            ph.value("measuring", "").c_str());
            if (opt.dry_run) return 0;
        }
        struct sigaction sa {};
        sa.sa_handler = on_interrupt;
        sa.sa_flags = SA_RESTART;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, nullptr);
        sigaction(SIGTERM, &sa, nullptr);
        const json end = follow(c, as_json);
        if (end.value("class", "") == "error") return 1;
        if (!end.contains("pending")) {
            std::fprintf(stderr, "sprayctl: calibration %s; the valve holds, mode off\n",
                         end.value("outcome", "ended").c_str());
            if (as_json) std::printf("%s\n", end.dump().c_str());
            return 1;
        }
        const json result = end["pending"];
        if (!as_json) print_result(result, end.value("design", json::object()));
        const bool keep = opt.yes || (!as_json && ask_keep());
        json out = {{"result", result}, {"confirmed", false}};
        if (keep) {
            const json r = calibrate(c, "confirm");
            if (refused(r)) return 1;
            out["confirmed"] = true;
            out["stored"] = r.value("stored", "");
            if (!as_json)
                std::printf("stored in %s; the controllers take it %s\n",
                            r.value("stored", "").c_str(), r.value("takes_effect", "").c_str());
        } else if (!as_json) {
            std::printf("not kept: the result waits (sprayctl calibrate --show); a new run or "
                        "--discard drops it\n");
        }
        if (as_json) std::printf("%s\n", out.dump().c_str());
        return 0;
    } catch (const ConnectError& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    }
}

}  // namespace sprayd::tui
