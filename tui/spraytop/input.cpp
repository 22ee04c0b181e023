#include "input.hpp"

#include <cmath>

#include "calibrate_keys.hpp"
#include "number.hpp"
#include "wording.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {

constexpr double kJobStopConfirm_s = 3.0;  // j again within this long stops the job
constexpr double kGainMax = 1000.0, kHhatMax_s = 1.0;        // the protocol's ranges

bool is_number_key(int key) {
    return (key >= '0' && key <= '9') || key == '.' || key == ',';
}

std::string str(const json& j, const char* k) {
    const auto it = j.find(k);
    return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}
double num(const json& j, const char* k, double fallback = 0.0) {
    const auto it = j.find(k);
    return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

std::string key_name(int key) {
    if (key == ' ') return "Space";
    if (key >= 33 && key < 127) return std::string(1, static_cast<char>(key));
    if (key == key::left) return "Left";
    if (key == key::right) return "Right";
    return format("code %d", key);
}

// The mode the next key acts on: the one a mode key asked for while its reply is on the way,
// else sprayd's.
const std::string& mode_for_keys(const Ui& ui, const Model& model) {
    return ui.mode_asked.empty() ? model.mode : ui.mode_asked;
}

json ask_mode(Ui& ui, const char* mode) {
    ui.mode_asked = mode;
    return json{{"class", "set_mode"}, {"mode", mode}};
}

// The mode key's reply (or its failure to be sent) has come: sprayd's mode counts again.
void mode_answered(Ui& ui, const json& request) {
    if (str(request, "class") == "set_mode" && str(request, "mode") == ui.mode_asked)
        ui.mode_asked.clear();
}

// The daemon's refusal tells a script to send "force":true; here the next line asks y or n.
std::string without_force_hint(std::string message) {
    if (const auto at = message.find("; send \"force\":true"); at != std::string::npos)
        message.erase(at);
    return message;
}

void open_gains_editor(Ui& ui, const Model& model) {
    auto& g = ui.gains;
    g = GainsEditor{};
    g.open = true;
    g.text = {format("%g", model.gain_E), format("%g", model.gain_a),
              format("%g", model.gain_hhat)};
}

std::vector<json> gains_key(Ui& ui, Model& model, int key, const Now& now) {
    auto& g = ui.gains;
    // One request at a time: the reply decides what comes next. Esc still closes.
    if (g.waiting && key != key::escape) return {};
    if (g.confirm_force) {
        if (key == 'y' || key == 'Y') {
            json request = g.refused_request;
            request["force"] = true;
            g.confirm_force = false;
            g.waiting = true;
            return {request};
        }
        if (key == 'n' || key == 'N' || key == key::escape) {
            g.confirm_force = false;
            g.refusal.clear();
        }
        return {};
    }
    switch (key) {
        case key::escape:
            g.open = false;
            say(ui, Tone::info, "gains unchanged", now.monotonic_s);
            return {};
        case key::tab:
        case key::down:
            g.field = (g.field + 1) % 3;
            g.fresh = true;
            return {};
        case key::back_tab:
        case key::up:
            g.field = (g.field + 2) % 3;
            g.fresh = true;
            return {};
        case key::backspace: {
            auto& t = g.text[static_cast<std::size_t>(g.field)];
            if (g.fresh)
                t.clear();
            else if (!t.empty())
                t.pop_back();
            g.fresh = false;
            g.problem.clear();
            return {};
        }
        case key::enter:
        case '\r': {
            const auto typed = typed_gains(g);
            static const char* names[3] = {"E", "a", "hhat"};
            static const double limits[3] = {kGainMax, kGainMax, kHhatMax_s};
            static const char* units[3] = {"1/s", "1/s", "s"};
            const double current[3] = {model.gain_E, model.gain_a, model.gain_hhat};
            json request = {{"class", "set_gains"}};
            for (int i = 0; i < 3; ++i) {
                const auto& v = typed.values[static_cast<std::size_t>(i)];
                const auto& t = g.text[static_cast<std::size_t>(i)];
                if (!v) {
                    g.problem = format("%s: \"%s\" is not a number; type digits and a point",
                                       names[i], t.c_str());
                    g.field = i;
                    return {};
                }
                if (*v < 0 || *v > limits[i]) {
                    g.problem =
                        format("%s = %g is outside 0 to %g %s", names[i], *v, limits[i], units[i]);
                    g.field = i;
                    return {};
                }
                if (std::fabs(*v - current[i]) > 1e-12) request[names[i]] = *v;
            }
            if (request.size() == 1) {
                g.open = false;
                say(ui, Tone::info, "gains unchanged: nothing was edited", now.monotonic_s);
                return {};
            }
            g.problem.clear();
            g.waiting = true;
            return {request};
        }
        default:
            if (is_number_key(key)) {
                auto& t = g.text[static_cast<std::size_t>(g.field)];
                if (g.fresh) t.clear();
                g.fresh = false;
                if (t.size() < 12) t += key == ',' ? '.' : static_cast<char>(key);
                g.problem.clear();
            } else {
                g.problem = "type a number; Tab goes to the next gain, Enter sends, Esc closes";
            }
            return {};
    }
}

std::vector<json> entry_key(Ui& ui, int key, const Now& now) {
    const Entry entry = ui.entry;
    const bool setpoint = entry == Entry::setpoint;
    if (key == key::escape) {
        ui.entry = Entry::none;
        say(ui, Tone::info, setpoint ? "set-point unchanged" : "target rate unchanged",
            now.monotonic_s);
        return {};
    }
    if (key == key::backspace) {
        if (!ui.entry_text.empty()) ui.entry_text.pop_back();
        return {};
    }
    if (is_number_key(key)) {
        if (ui.entry_text.size() < 12) ui.entry_text += key == ',' ? '.' : static_cast<char>(key);
        ui.message.clear();
        return {};
    }
    if (key != key::enter && key != '\r') {
        say(ui, Tone::error, "type a number (digits and a point); Enter sends, Esc cancels",
            now.monotonic_s);
        return {};
    }
    ui.entry = Entry::none;
    const std::string typed = ui.entry_text;
    if (typed.empty()) {
        say(ui, Tone::info, "nothing typed: nothing sent", now.monotonic_s);
        return {};
    }
    const auto value = parse_typed_number(typed);
    const Units& u = ui.units;
    // The range is the daemon's (status.limits, shown while typing): it refuses what is
    // outside, in the same words to every client.
    if (setpoint) {
        if (!value) {
            say(ui, Tone::error,
                format("\"%s\" is not a number: type the set-point in %s, for example %s",
                       typed.c_str(), u.pressure_unit(),
                       u.system() == UnitSystem::metric ? "3 or 2.5" : "45"),
                now.monotonic_s);
            return {};
        }
        return {json{{"class", "set_pressure"},
                     {"bar", std::round(u.pressure_to_bar(*value) * 1e4) / 1e4}}};
    }
    if (!value) {
        say(ui, Tone::error,
            format("\"%s\" is not a number: type the target rate in %s, for example %s",
                   typed.c_str(), u.rate_unit(), u.system() == UnitSystem::metric ? "200" : "20"),
            now.monotonic_s);
        return {};
    }
    return {json{{"class", "set_rate"}, {"lha", std::round(u.rate_to_lha(*value) * 10.0) / 10.0}}};
}

// j: starts a job when none runs; with one running, asks for a second j before stopping it.
std::vector<json> job_key(Ui& ui, const Model& model, const Now& now) {
    const double now_s = now.monotonic_s;
    if (!model.have_status) {
        say(ui, Tone::error, "the job is not known yet: waiting for sprayd's status", now_s);
        return {};
    }
    if (!model.job) {
        ui.job_stop_asked_s = -1e9;
        return {json{{"class", "job"}, {"action", "start"}}};
    }
    if (now_s - ui.job_stop_asked_s <= kJobStopConfirm_s) {
        ui.job_stop_asked_s = -1e9;
        return {json{{"class", "job"}, {"action", "stop"}}};
    }
    ui.job_stop_asked_s = now_s;
    say(ui, Tone::info,
        format("job \"%s\" is running: press j again to stop it", model.job->name.c_str()),
        now_s);
    return {};
}

}  // namespace

double span_seconds(Span span) {
    switch (span) {
        case Span::ten_seconds:
            return 10.0;
        case Span::one_minute:
            return 60.0;
        case Span::ten_minutes:
            return 600.0;
    }
    return 60.0;
}

const char* span_label(Span span) {
    switch (span) {
        case Span::ten_seconds:
            return "10 s";
        case Span::one_minute:
            return "60 s";
        case Span::ten_minutes:
            return "10 min";
    }
    return "60 s";
}

void say(Ui& ui, Tone tone, std::string message, double now_s) {
    ui.message = std::move(message);
    ui.tone = tone;
    ui.message_s = now_s;
}

std::optional<double> parse_typed_number(const std::string& text) {
    if (text.find('-') != std::string::npos) return std::nullopt;  // no key types a minus
    return tui::parse_decimal(text);
}

TypedGains typed_gains(const GainsEditor& editor) {
    TypedGains out;
    for (std::size_t i = 0; i < 3; ++i)
        out.values[i] = parse_typed_number(editor.text[i]);
    return out;
}

std::string describe(const json& r, const Units& u) {
    const std::string cls = str(r, "class");
    if (cls == "set_mode") return "mode " + str(r, "mode");
    if (cls == "set_pressure") return "set-point " + u.pressure_text(num(r, "bar"));
    if (cls == "set_rate") return "target rate " + u.rate_text(num(r, "lha"));
    if (cls == "nudge") return "nudge " + str(r, "direction");
    if (cls == "jog") return "jog " + str(r, "direction");
    if (cls == "set_section") {
        const bool on = r.value("on", false);
        const auto s = r.find("section");
        if (s != r.end() && s->is_string()) return on ? "all sections on" : "all sections off";
        return format("section %d %s", static_cast<int>(num(r, "section")), on ? "on" : "off");
    }
    if (cls == "set_gains") {
        std::string out = "gains";
        for (const char* k : {"E", "a", "hhat"})
            if (r.contains(k)) out += format(" %s=%g", k, num(r, k));
        if (r.value("force", false)) out += " (forced)";
        return out;
    }
    if (cls == "set_controller") return "controller " + str(r, "name");
    if (cls == "job") return str(r, "action") == "stop" ? "job stop" : "job start";
    if (cls == "calibrate") return "calibrate " + str(r, "action");
    return cls;
}

std::vector<json> handle_key(Ui& ui, Model& model, int key, const Now& now) {
    const double now_s = now.monotonic_s;
    if (ui.help) {
        if (key == '?' || key == key::f1 || key == key::escape || key == 'q' || key == 'h' ||
            key == key::enter || key == ' ')
            ui.help = false;
        return {};
    }
    if (ui.gains.open) return gains_key(ui, model, key, now);
    if (ui.calibrate.open) return calibrate_key(ui, model, key, now);
    if (ui.entry != Entry::none) return entry_key(ui, key, now);

    switch (key) {
        case key::redraw:
            return {};  // the terminal's business (app.cpp)
        case 'q':
        case 'Q':
        case key::f10:
            ui.quit = true;
            return {};
        case '?':
        case 'h':
        case key::f1:
            ui.help = true;
            return {};
        case 'p':
            return {ask_mode(ui, "pressure")};
        case 'r':
            return {ask_mode(ui, "rate")};
        case 'm':
            return {ask_mode(ui, "manual")};
        case 'o':
            return {ask_mode(ui, "off")};
        case 's':
            if (mode_for_keys(ui, model) == "rate") {
                // The same refusal as the daemon gives sprayctl: the set-point would not be used.
                say(ui, Tone::error,
                    "in rate mode the pressure follows the speed and the target rate: press t "
                    "to change the rate, or p for pressure mode first",
                    now_s);
                return {};
            }
            ui.entry = Entry::setpoint;
            ui.entry_text.clear();
            return {};
        case 't':
            ui.entry = Entry::rate;
            ui.entry_text.clear();
            return {};
        case '+':
        case '=':
            return {json{{"class", "nudge"}, {"direction", "up"}}};
        case '-':
        case '_':
            return {json{{"class", "nudge"}, {"direction", "down"}}};
        case 'a':
            return {json{{"class", "set_section"}, {"section", "all"}, {"on", true}}};
        case 'n':
            return {json{{"class", "set_section"}, {"section", "all"}, {"on", false}}};
        case key::up:
        case key::down: {
            const std::string& mode = mode_for_keys(ui, model);
            if (mode != "manual") {
                say(ui, Tone::error,
                    "the arrow keys jog the valve in manual mode only (press m); the mode is " +
                        (mode.empty() ? std::string("not known yet") : mode),
                    now_s);
                return {};
            }
            // Closing the return valve sends more flow to the boom: up means more pressure.
            return {json{{"class", "jog"},
                         {"direction", key == key::up ? "close" : "open"},
                         {"ms", ui.jog_ms}}};
        }
        case 'g':
            if (!model.have_status) {
                say(ui, Tone::error, "the gains are not known yet: waiting for sprayd's status",
                    now_s);
                return {};
            }
            open_gains_editor(ui, model);
            return {};
        case 'v':
        case key::tab:
            ui.span = ui.span == Span::ten_seconds  ? Span::one_minute
                      : ui.span == Span::one_minute ? Span::ten_minutes
                                                    : Span::ten_seconds;
            return {};
        case 'u':
            ui.units = Units(next_unit_system(ui.units.system()));
            say(ui, Tone::info,
                format("units %s: %s, %s, %s", unit_system_name(ui.units.system()),
                       ui.units.pressure_unit(), ui.units.speed_unit(), ui.units.rate_unit()),
                now_s);
            return {};
        case 'j':
            return job_key(ui, model, now);
        case kCalibrateKey:
            open_calibrate(ui);
            return {};
        case 'f':
            ui.field = !ui.field;
            return {};
        case key::escape:
            ui.message.clear();  // nothing to cancel here: Esc only clears the message line
            return {};
        case ' ':
            if (model.alarms.empty()) {
                say(ui, Tone::info, "no alarm to acknowledge", now_s);
            } else {
                acknowledge_alarms(model);
                say(ui, Tone::info, "alarms acknowledged; they stay listed until they clear",
                    now_s);
            }
            return {};
        default:
            break;
    }
    if (key >= '1' && key <= '9') {
        const int section = key - '0';
        if (model.sections.empty()) {
            say(ui, Tone::error, "the sections are not known yet: waiting for sprayd's status",
                now_s);
            return {};
        }
        const int count = static_cast<int>(model.sections.size());
        if (section > count) {
            say(ui, Tone::error,
                format("there is no section %d: this boom has %d (1 to %d)", section, count, count),
                now_s);
            return {};
        }
        const bool on = !model.sections[static_cast<std::size_t>(section - 1)];
        return {json{{"class", "set_section"}, {"section", section}, {"on", on}}};
    }
    say(ui, Tone::error, "the key " + key_name(key) + " does nothing here; ? shows the keys",
        now_s);
    return {};
}

void handle_reply(Ui& ui, Model& model, const json& request, const json& reply, const Now& now) {
    const double now_s = now.monotonic_s;
    const std::string cls = str(request, "class");
    const std::string what = describe(request, ui.units);
    if (cls == "calibrate") return calibrate_reply(ui, model, request, reply, now);
    mode_answered(ui, request);
    if (str(reply, "class") == "error") {
        const std::string code = str(reply, "code");
        // In the words sprayctl shows: "pressure 9 bar is outside ...", not the JSON field.
        const std::string message = tui::plain_words(request, str(reply, "message"));
        if (code == "not_authorized") model.refused_as_read_only = true;
        if (cls == "set_gains" && ui.gains.open) {
            // The editor shows the refusal where the operator is looking.
            ui.gains.waiting = false;
            if (code == "unstable_gains" && !request.value("force", false)) {
                ui.gains.confirm_force = true;
                ui.gains.refusal = without_force_hint(message);
                ui.gains.refused_request = request;
            } else {
                ui.gains.problem = "refused: " + message;
            }
            return;
        }
        say(ui, Tone::error, what + " refused: " + message, now_s);
        return;
    }
    if (cls == "set_mode") {
        // At once, so that a jog right after m is not refused here for an old mode.
        change_mode(model, str(reply, "mode"), now);
        say(ui, Tone::ok, "mode " + model.mode, now_s);
    } else if (cls == "set_pressure" || (cls == "nudge" && reply.contains("setpoint_bar"))) {
        const double bar = num(reply, "setpoint_bar", model.pressure_setpoint_bar);
        change_pressure_setpoint(model, bar, now);
        say(ui, Tone::ok, "set-point " + ui.units.pressure_text(bar), now_s);
    } else if (cls == "set_rate" || (cls == "nudge" && reply.contains("target_rate_lha"))) {
        const double lha = num(reply, "target_rate_lha", model.target_rate_lha);
        change_target_rate(model, lha, now);
        say(ui, Tone::ok, "target rate " + ui.units.rate_text(lha), now_s);
    } else if (cls == "set_section") {
        if (const auto it = reply.find("sections"); it != reply.end() && it->is_array()) {
            std::vector<bool> sections;
            for (const auto& v : *it)
                sections.push_back(v.is_boolean() && v.get<bool>());
            change_sections(model, std::move(sections), now);
        }
        say(ui, Tone::ok, what + "; open: " + sections_text(model.sections), now_s);
    } else if (cls == "set_gains") {
        if (const auto g = reply.find("gains"); g != reply.end() && g->is_object())
            change_gains(model, num(*g, "E", model.gain_E), num(*g, "a", model.gain_a),
                         num(*g, "hhat", model.gain_hhat), now);
        ui.gains = GainsEditor{};
        if (reply.value("forced", false))
            say(ui, Tone::error,
                format("gains E=%g a=%g hhat=%g applied BEYOND the stability bound E < %g; the "
                       "override is recorded",
                       model.gain_E, model.gain_a, model.gain_hhat, model.gain_E_max),
                now_s);
        else
            say(ui, Tone::ok,
                format("gains E=%g a=%g hhat=%g applied", model.gain_E, model.gain_a,
                       model.gain_hhat),
                now_s);
    } else if (cls == "set_controller") {
        change_controller(model, str(reply, "controller"), now);
        say(ui, Tone::ok, "controller " + model.controller, now_s);
    } else if (cls == "job") {
        if (const auto j = reply.find("job"); j != reply.end() && j->is_object()) {
            model.job = Job{str(*j, "name"), str(*j, "started"), num(*j, "area_ha"),
                            num(*j, "volume_l")};
            say(ui, Tone::ok, "job \"" + model.job->name + "\" started; j twice stops it", now_s);
        } else if (const auto st = reply.find("stopped"); st != reply.end() && st->is_object()) {
            model.job.reset();
            say(ui, Tone::ok,
                format("job \"%s\" stopped: %.2f ha, %.0f L", str(*st, "name").c_str(),
                       num(*st, "area_ha"), num(*st, "volume_l")),
                now_s);
        }
    } else if (cls == "jog") {
        say(ui, Tone::ok,
            format("valve %s for %g ms",
                   str(request, "direction") == "open" ? "opening" : "closing", num(request, "ms")),
            now_s);
    } else {
        say(ui, Tone::ok, what, now_s);
    }
}

void handle_not_sent(Ui& ui, const json& request, const std::string& why, double now_s) {
    mode_answered(ui, request);
    if (str(request, "class") == "set_gains") ui.gains.waiting = false;
    if (str(request, "class") == "calibrate") {
        ui.calibrate.waiting = false;
        ui.calibrate.problem = "calibrate " + str(request, "action") + " not sent: " + why;
    }
    say(ui, Tone::error, describe(request, ui.units) + " not sent: " + why, now_s);
}

}  // namespace sprayd::spraytop
