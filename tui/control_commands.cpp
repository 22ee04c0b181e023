#include "control_commands.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "client.hpp"
#include "local_time.hpp"
#include "number.hpp"
#include "record_status.hpp"
#include "usage_error.hpp"
#include "wording.hpp"

namespace sprayd::tui {

using nlohmann::json;

namespace {

double parse_number(const std::string& s, const std::string& what) {
    const auto v = parse_decimal(s);
    if (!v)
        throw Usage(what + ": \"" + s +
                    "\" is not a number (digits with a decimal point or comma: 3.5 or 3,5)");
    return *v;
}

// What `set` takes: the unit its number is in, the spellings of it that may follow the
// number ("3bar", "3 bar"), and other units a user may type, with the factor to this one.
struct Quantity {
    const char* what;
    const char* unit;
    std::vector<std::string> spellings;
    std::vector<std::pair<std::string, double>> others;
};

const Quantity kPressure{"pressure", "bar", {"bar"}, {{"psi", 1.0 / 14.503774}, {"kpa", 0.01}}};
const Quantity kRate{"rate", "L/ha", {"l/ha", "lha"}, {{"gal/ac", 9.353958}}};
const Quantity kSpeed{"speed", "km/h", {"km/h", "kmh", "kph"}, {{"mph", 1.609344}, {"m/s", 3.6}}};

std::string lower(std::string s) {
    for (char& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The number of `set`, with or without its unit; another unit is refused with the conversion.
double parse_quantity(const std::string& typed, const Quantity& q) {
    const auto end = typed.find_first_not_of("0123456789.,-");
    const std::string digits = typed.substr(0, end);
    std::string unit = end == std::string::npos ? "" : lower(typed.substr(end));
    unit.erase(0, unit.find_first_not_of(' '));
    const bool ours = unit.empty() ||
                      std::find(q.spellings.begin(), q.spellings.end(), unit) != q.spellings.end();
    const auto v = parse_decimal(digits);
    if (v && !ours) {
        for (const auto& [other, factor] : q.others) {
            if (unit != other) continue;
            char b[256];
            std::snprintf(b, sizeof b,
                          "%s: \"%s\" is in %s; sprayctl takes the %s in %s (%g %s = %.4g %s): "
                          "type that number alone",
                          q.what, typed.c_str(), other.c_str(), q.what, q.unit, *v, other.c_str(),
                          *v * factor, q.unit);
            throw Usage(b);
        }
    }
    if (!v || !ours)
        throw Usage(std::string(q.what) + ": \"" + typed + "\" is not a number in " + q.unit +
                    " (digits with a decimal point or comma: 3.5 or 3,5; the unit may follow)");
    return *v;
}

// `set 3bar`, `set 3 bar`, `set 45psi`: a number without the word that says what it sets. The
// command it takes, the word told by the unit where one is typed; empty when `a` starts with
// no number.
std::string set_without_its_word(const std::vector<std::string>& a) {
    if (a.empty() || a.size() > 2 || a[0].empty() || a[0].find_first_of("0123456789") != 0)
        return "";
    const std::string typed = a.size() == 2 ? a[0] + " " + a[1] : a[0];
    const auto end = typed.find_first_not_of("0123456789.,-");
    std::string unit = end == std::string::npos ? "" : lower(typed.substr(end));
    unit.erase(0, unit.find_first_not_of(' '));
    for (const Quantity* q : {&kPressure, &kRate, &kSpeed}) {
        bool known =
            std::find(q->spellings.begin(), q->spellings.end(), unit) != q->spellings.end();
        for (const auto& other : q->others)
            known = known || other.first == unit;
        if (!unit.empty() && known)
            return "say what " + typed + " sets: sprayctl set " + q->what + " " + typed;
    }
    const std::string n = typed.substr(0, end);
    return "say what " + typed + " sets: sprayctl set pressure " + n + " (bar), set rate " + n +
           " (L/ha) or set speed " + n + " (km/h)";
}

// Why requested sections are closed: off mode, or the sprayer stopped (rate mode at 0 km/h).
std::string closed_why(const json& st) {
    const json req = st.value("sections", json::array());
    const json open = st.value("sections_open", req);
    bool closed = false;
    for (std::size_t i = 0; i < req.size() && i < open.size(); ++i)
        closed = closed || (req[i].get<bool>() && !open[i].get<bool>());
    if (!closed) return "";
    if (st.value("mode", "") == "off") return "off mode closes them (sprayctl mode ...)";
    return "the sprayer is too slow or stopped; they open when it moves";
}

void print_status(const json& st) {
    auto num = [&](const char* k, int prec) {
        char b[32];
        std::snprintf(b, sizeof b, "%.*f", prec, st.value(k, 0.0));
        return std::string(b);
    };
    if (st.value("plant", "") == "sim")
        std::printf("plant       SIMULATOR: the simulated sprayer, no valve is driven\n");
    std::printf("mode        %s%s\n", st.value("mode", "?").c_str(),
                st.value("regulating", false) ? " (regulating)" : "");
    std::printf("pressure    %s bar   set-point %s bar\n", num("pressure_bar", 2).c_str(),
                num("setpoint_bar", 2).c_str());
    std::printf("speed       %s km/h (%s)   target rate %s L/ha\n", num("speed_kmh", 1).c_str(),
                st.value("speed_source", "none").c_str(), num("target_rate_lha", 0).c_str());
    std::printf("valve       %s deg (estimate)   motor %s V\n", num("valve_deg_est", 2).c_str(),
                num("voltage_v", 2).c_str());
    std::string sec;
    int i = 1;
    for (const auto& s : st.value("sections", json::array())) {
        sec += s.get<bool>() ? "[" + std::to_string(i) + "]" : " " + std::to_string(i) + " ";
        ++i;
    }
    std::printf("sections    %s  (%d nozzles open)\n", sec.c_str(), st.value("nozzles_open", 0));
    if (const std::string why = closed_why(st); !why.empty())
        std::printf("            requested, but the valves are closed: %s\n", why.c_str());
    const json g = st.value("gains", json::object());
    const json b = st.value("gain_bound", json::object());
    std::printf(
        "controller  %s   paper-smc gains E=%g 1/s a=%g 1/s hhat=%g s (E must stay below %.4g "
        "1/s: %s)\n",
        st.value("controller", "?").c_str(), g.value("E", 0.0), g.value("a", 0.0),
        g.value("hhat", 0.0), b.value("E_max", 0.0), b.value("why", "").c_str());
    const json alarms = st.value("alarms", json::array());
    if (alarms.empty()) std::printf("alarms      none\n");
    for (const auto& a : alarms) {
        std::printf("ALARM       %s since %s: %s\n", a.value("code", "").c_str(),
                    local_time_text(a.value("since", "")).c_str(), a.value("message", "").c_str());
        if (!a.value("active", true))
            std::printf("            its condition has gone: sprayctl ack clears it\n");
    }
    const json rt = st.value("rt", json::object());
    const json lat = rt.value("latency_us", json::object());
    std::printf(
        "rt          %d us period, %llu overruns; wake-up latency p50 %g us, p99 %g us, "
        "p99.9 %g us, max %g us\n",
        rt.value("period_us", 0), static_cast<unsigned long long>(rt.value("overruns", 0ull)),
        lat.value("p50", 0.0), lat.value("p99", 0.0), lat.value("p999", 0.0),
        lat.value("max", 0.0));
    print_record_status(st);
}

// Connects until the banner comes, every 50 ms, for at most `timeout_s`.
int wait_for_daemon(const std::string& path, double timeout_s) {
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(
                                             std::chrono::duration<double>(timeout_s));
    std::string why;
    for (;;) {
        try {
            Client c(path, 1.0);
            return 0;
        } catch (const ConnectError& e) {
            why = e.what();
        }
        if (clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::fprintf(stderr, "sprayctl wait: sprayd did not answer within %g s: %s\n", timeout_s,
                 why.c_str());
    return 2;
}

// Sends one request; prints the daemon's refusal on stderr. Returns the exit code.
int send(Client& c, const json& req, bool print_json) {
    const json r = c.request(req);
    if (r.value("class", "") == "error") return report_refusal(req, r, print_json, "");
    if (print_json) std::printf("%s\n", r.dump().c_str());
    return 0;
}

// Acknowledges the latched safety alarms and says what that did.
int acknowledge(Client& c, const json& req, bool print_json) {
    const json r = c.request(req);
    if (r.value("class", "") == "error") return report_refusal(req, r, print_json, "ack");
    if (print_json) {
        std::printf("%s\n", r.dump().c_str());
        return 0;
    }
    auto names = [](const json& list) {
        std::string out;
        for (const auto& x : list)
            out += (out.empty() ? "" : ", ") + x.get<std::string>();
        return out;
    };
    const json cleared = r.value("cleared", json::array());
    const json active = r.value("still_active", json::array());
    if (cleared.empty() && active.empty()) std::printf("no safety alarm to acknowledge\n");
    if (!cleared.empty()) std::printf("cleared: %s\n", names(cleared).c_str());
    if (!active.empty())
        std::printf("still active: %s (its condition has not gone; it stays until it does)\n",
                    names(active).c_str());
    return 0;
}

}  // namespace

void add_control_commands(CLI::App& app, ControlOptions& opt) {
    app.add_option(
        "--socket", opt.socket,
        "sprayd's control socket (default $SPRAYD_SOCKET, then /run/sprayd/sprayd.sock)");
    app.add_flag("--json", opt.json, "Print the daemon's replies as JSON (one object per line)");
    auto words = [&](CLI::App* sub, const char* help) {
        // Not required here: run_control says what the command takes when words are missing.
        sub->add_option("args", opt.args, help);
    };
    auto* wait = app.add_subcommand(
        "wait", "Wait until sprayd answers on its socket (after starting it): exit 0 then, 2 "
                "if it does not within --timeout");
    wait->add_option("--timeout", opt.wait_s, "Seconds to wait (default 10)")
        ->check(CLI::Range(0.1, 3600.0));
    app.add_subcommand("status", "Show what sprayd is doing");
    auto* w = app.add_subcommand("watch", "Stream telemetry (Ctrl-C to stop)");
    w->add_option("--hz", opt.hz, "Frames per second (the daemon caps it at 100)")
        ->check(CLI::Range(0.1, 1000.0));
    w->add_option("--count", opt.count, "Stop after N frames")->check(CLI::PositiveNumber);
    auto* set = app.add_subcommand(
        "set", "set pressure BAR | set rate LHA | set speed KMH (the typed speed source)");
    words(set, "pressure BAR, rate LHA or speed KMH");
    set->footer(
        "The number may carry its unit: set pressure 3bar, set pressure 3,5 bar, set rate "
        "150L/ha, set speed 6km/h.\nAnother unit (psi, kPa, gal/ac, mph, m/s) is not applied: "
        "sprayctl says what the number is in bar, L/ha or km/h (set pressure 45psi: 45 psi = "
        "3.103 bar), to be typed alone.");
    words(app.add_subcommand("mode", "mode off|manual|pressure|rate"), "the mode");
    auto* g = app.add_subcommand("gains",
                                 "gains E=.. a=.. hhat=.. [--force]: the paper controller's gains");
    words(g, "E=VALUE a=VALUE hhat=VALUE (any of them; E and a in 1/s, hhat in s)");
    g->add_flag("--force", opt.force, "Apply gains beyond the stability bound (recorded)");
    words(app.add_subcommand("section", "section N|all on|off"),
          "section number (or all) and on|off");
    words(app.add_subcommand("jog", "jog open|close MS (manual mode)"),
          "open|close and milliseconds");
    words(
        app.add_subcommand("nudge", "nudge up|down: the set-point or rate by the configured step"),
        "up or down");
    app.add_subcommand("ack",
                       "Acknowledge the safety alarms: those whose condition has gone are "
                       "cleared, one still active stays");
    auto* ctl = app.add_subcommand("controller",
                                   "controller NAME [--force]: switch the running controller");
    words(ctl, "controller name");
    ctl->add_flag("--force", opt.force,
                  "Switch even to gains beyond the stability bound (recorded)");
    for (auto* sub : app.get_subcommands({}))
        sub->fallthrough();
}

int run_control(CLI::App& app, const ControlOptions& opt) {
    const std::string path = opt.socket.empty() ? default_socket() : opt.socket;
    CLI::App* sub = nullptr;
    for (auto* s : app.get_subcommands())
        sub = s;
    if (sub == nullptr) return 2;
    const std::string cmd = sub->get_name();
    const auto& a = opt.args;
    try {
        // Check the words before connecting: a usage error needs no daemon.
        json req;
        if (cmd == "set") {
            if (const std::string fix = set_without_its_word(a); !fix.empty()) throw Usage(fix);
            if (a.size() != 2 && a.size() != 3)
                throw Usage("usage: sprayctl set pressure BAR | set rate LHA | set speed KMH");
            const std::string typed = a.size() == 3 ? a[1] + " " + a[2] : a[1];  // "3 bar"
            if (a[0] == "pressure")
                req = {{"class", "set_pressure"}, {"bar", parse_quantity(typed, kPressure)}};
            else if (a[0] == "rate")
                req = {{"class", "set_rate"}, {"lha", parse_quantity(typed, kRate)}};
            else if (a[0] == "speed")
                req = {{"class", "set_speed"}, {"kmh", parse_quantity(typed, kSpeed)}};
            else
                throw Usage("set: \"" + a[0] + "\" is not pressure, rate or speed");
        } else if (cmd == "mode") {
            if (a.size() != 1) throw Usage("usage: sprayctl mode off|manual|pressure|rate");
            if (a[0] != "off" && a[0] != "manual" && a[0] != "pressure" && a[0] != "rate")
                throw Usage("mode: \"" + a[0] + "\" is not off, manual, pressure or rate");
            req = {{"class", "set_mode"}, {"mode", a[0]}};
        } else if (cmd == "gains") {
            if (a.empty())
                throw Usage(
                    "usage: sprayctl gains E=VALUE a=VALUE hhat=VALUE (any of them; E and "
                    "a in 1/s, hhat in s) [--force]");
            req = {{"class", "set_gains"}};
            for (const auto& w : a) {
                const auto eq = w.find('=');
                if (eq == std::string::npos)
                    throw Usage("gains: \"" + w + "\" is not NAME=VALUE (E=.., a=.., hhat=..)");
                const std::string k = w.substr(0, eq);
                if (k != "E" && k != "a" && k != "hhat")
                    throw Usage("gains: \"" + k + "\" is not E, a or hhat");
                req[k] = parse_number(w.substr(eq + 1), k);
            }
            if (opt.force) req["force"] = true;
        } else if (cmd == "section") {
            if (a.size() != 2 || (a[1] != "on" && a[1] != "off"))
                throw Usage("usage: sprayctl section N|all on|off");
            req = {{"class", "set_section"}, {"on", a[1] == "on"}};
            if (a[0] == "all")
                req["section"] = "all";
            else
                req["section"] = parse_number(a[0], "section");
        } else if (cmd == "jog") {
            if (a.size() != 2 || (a[0] != "open" && a[0] != "close"))
                throw Usage("usage: sprayctl jog open|close MS");
            req = {
                {"class", "jog"}, {"direction", a[0]}, {"ms", parse_number(a[1], "milliseconds")}};
        } else if (cmd == "nudge") {
            if (a.size() != 1 || (a[0] != "up" && a[0] != "down"))
                throw Usage("usage: sprayctl nudge up|down");
            req = {{"class", "nudge"}, {"direction", a[0]}};
        } else if (cmd == "ack") {
            req = {{"class", "ack"}};
        } else if (cmd == "controller") {
            if (a.size() != 1)
                throw Usage(
                    "usage: sprayctl controller NAME [--force] (`sprayctl status --json` "
                    "lists them under \"controllers\")");
            req = {{"class", "set_controller"}, {"name", a[0]}};
            if (opt.force) req["force"] = true;
        }

        if (cmd == "wait") return wait_for_daemon(path, opt.wait_s);
        Client c(path);
        if (cmd == "status") {
            const json st = c.request({{"class", "status"}});
            if (st.value("class", "") == "error")
                return report_refusal({{"class", "status"}}, st, opt.json, "status");
            if (opt.json)
                std::printf("%s\n", st.dump().c_str());
            else
                print_status(st);
            return 0;
        }
        if (cmd == "watch") {
            json w = {{"class", "watch"}, {"hz", opt.hz}};
            if (opt.count > 0) w["count"] = opt.count;
            const json r = c.request(w);
            if (r.value("class", "") == "error") return report_refusal(w, r, opt.json, "watch");
            long seen = 0;
            if (!opt.json)
                std::printf("%9s %8s %8s %9s %7s %7s %-9s %s\n", "t_s", "bar", "set_bar",
                            "valve_deg", "motor_v", "km/h", "mode", "alarms");
            while (opt.count <= 0 || seen < opt.count) {
                auto m = c.next_message(5.0);
                if (!m) {
                    std::fprintf(stderr, "sprayctl: no telemetry from sprayd for 5 s\n");
                    return 1;
                }
                const std::string cls = m->value("class", "");
                if (opt.json) {
                    std::printf("%s\n", m->dump().c_str());
                } else if (cls == "sample") {
                    std::string al;
                    for (const auto& x : m->value("alarms", json::array()))
                        al += x.get<std::string>() + " ";
                    std::printf("%9.3f %8.3f %8.3f %9.3f %7.2f %7.1f %-9s %s\n", m->value("t", 0.0),
                                m->value("pressure_bar", 0.0), m->value("setpoint_bar", 0.0),
                                m->value("valve_deg_est", 0.0), m->value("voltage_v", 0.0),
                                m->value("speed_kmh", 0.0), m->value("mode", "").c_str(),
                                al.c_str());
                } else if (cls == "alarm") {
                    std::printf("ALARM %s %s: %s\n", m->value("code", "").c_str(),
                                m->value("state", "").c_str(), m->value("message", "").c_str());
                }
                std::fflush(stdout);
                if (cls == "sample") ++seen;
            }
            return 0;
        }
        if (cmd == "ack") return acknowledge(c, req, opt.json);
        return send(c, req, opt.json);
    } catch (const Usage& e) {
        std::fprintf(stderr, "sprayctl %s: %s\n", cmd.c_str(), e.what());
        return 2;
    } catch (const ConnectError& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    }
}

}  // namespace sprayd::tui
