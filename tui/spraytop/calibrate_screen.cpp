#include "calibrate_screen.hpp"

#include <algorithm>
#include <cmath>

#include "calibrate_keys.hpp"
#include "local_time.hpp"
#include "units.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {

// The estimates as the protocol lists them, their units and the design key they replace (as
// sprayctl calibrate prints them).
struct Row {
    const char* key;
    const char* unit;
    const char* design_key;
};
constexpr Row kRows[] = {
    {"km_close", "deg/(V s)", "km_deg_per_vs"},
    {"km_open", "deg/(V s)", "km_deg_per_vs"},
    {"c0_close", "V", "c0_v"},
    {"c1_close", "V", "c1_v"},
    {"c0_open", "V", "c0_v"},
    {"c1_open", "V", "c1_v"},
    {"delay_close_s", "s", "delay_closing_s"},
    {"delay_open_s", "s", "delay_opening_s"},
    {"lag_s", "s", nullptr},
    {"alpha", "sqrt(Pa)", "alpha"},
    {"beta", "sqrt(Pa) deg", "beta"},
    {"gamma", "deg", "gamma_deg"},
    {"ripple_hz", "Hz", nullptr},
};

std::string str(const json& j, const char* k) {
    const auto it = j.find(k);
    return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}
double num(const json& j, const char* k, double fallback = 0.0) {
    const auto it = j.find(k);
    return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

struct Area {
    Frame& f;
    int left, right, row, last;
    bool line(const std::string& text, Role role) {
        for (const auto& l : wrap(text, right - left)) {
            if (row > last) return false;
            f.put(left, row++, l, role, right);
        }
        return row <= last;
    }
};

void progress(Area& a, const json& cal, const Model& m, const Units& u) {
    const double pct = std::clamp(num(cal, "percent"), 0.0, 100.0);
    a.line(format("running %.0f s, phase %s (started by %s)", num(cal, "elapsed_s"),
                  str(cal, "phase").c_str(), str(cal, "by").c_str()),
           Role::value);
    const int bar = std::max(10, a.right - a.left - 8);
    const int done = static_cast<int>(std::lround(pct / 100.0 * bar));
    if (a.row <= a.last) {
        int x = a.f.put(a.left, a.row, "[", Role::label);
        a.f.fill(x, a.row, done, U'#', Role::good);
        a.f.fill(x + done, a.row, bar - done, U'-', Role::dim);
        a.f.put(x + bar, a.row, format("] %3.0f %%", pct), Role::label, a.right);
        ++a.row;
    }
    a.line("measuring: " + str(cal, "measuring"), Role::normal);
    a.line("pressure " + u.pressure_text(m.pressure_bar), Role::pressure);
    a.line("Esc aborts it: the valve holds (0 V) and the mode goes off.", Role::warn);
}

// The result beside the design, each estimate with its sd or the reason it was refused.
void results(Area& a, const json& r, const json& design, const std::string& title) {
    a.line(title, Role::title);
    if (a.row <= a.last)
        a.f.put(a.left, a.row++,
                format("%-14s %11s %10s %11s  %s", "", "measured", "sd", "design", "unit"),
                Role::label, a.right);
    const json refused = r.value("refused", json::object());
    for (const Row& row : kRows) {
        if (a.row > a.last) return;
        const std::string d = row.design_key && design.contains(row.design_key)
                                  ? format("%.5g", num(design, row.design_key))
                                  : "";
        const int x = a.f.put(a.left, a.row, format("%-14s", row.key), Role::label, a.right);
        if (r.contains(row.key) && r[row.key].is_number()) {
            a.f.put(x + 1, a.row,
                    format("%11.5g %10.3g %11s  %s", num(r, row.key),
                           num(r, (std::string(row.key) + "_sd").c_str()), d.c_str(), row.unit),
                    Role::value, a.right);
        } else {
            a.f.put(x + 1, a.row,
                    format("%11s %10s %11s  ", "refused", "", d.c_str()) + str(refused, row.key),
                    Role::error, a.right);
        }
        ++a.row;
    }
    if (r.contains("e_max") && r["suggested"].is_object()) {
        const json& s = r["suggested"];
        // paper-smc's gains, each with its unit, on one line of an 80-column screen.
        a.line(format("Theorem 2: E < %.4g 1/s; suggested E=%.4g 1/s a=%.4g 1/s hhat=%.4g s",
                      num(r, "e_max"), num(s, "E"), num(s, "a"), num(s, "hhat")),
               Role::normal);
    }
    for (const auto& n : r.value("notes", json::array()))
        if (n.is_string()) a.line("note: " + n.get<std::string>(), Role::dim);
}

void idle(Area& a, const json& cal, const CalibrateUi& c) {
    if (const std::string o = str(cal, "outcome"); !o.empty())
        a.line("last run: " + o, Role::normal);
    if (c.confirm_start) {
        a.line(
            "Start a calibration? The boom must be open and the pressure steady within "
            "[calibrate]'s limits: the valve will move, the pressure will change, for up "
            "to 2 minutes.",
            Role::alarm);
        a.line("y: start    n or Esc: back", Role::alarm);
        return;
    }
    if (str(cal, "state") == "fitting") {
        a.line("fitting the record: seconds, longer on a small gas charge", Role::value);
        return;
    }
    const json design = cal.value("design", json::object());
    if (cal.contains("pending") && cal["pending"].is_object()) {
        results(a, cal["pending"], design,
                format("result, waiting (%.0f s run): y keeps it, d discards it",
                       num(cal["pending"], "duration_s")));
        return;
    }
    a.line(
        "Enter starts a calibration: sprayd measures the valve and the circuit with the "
        "boom open (docs/CALIBRATE.md).",
        Role::normal);
    if (cal.contains("stored") && cal["stored"].is_object()) {
        const json& s = cal["stored"];
        results(a, s.value("values", json::object()), design,
                format("stored %s by %s%s", tui::local_time_text(str(s, "when")).c_str(),
                       str(s, "by").c_str(),
                       s.value("in_use", false) ? ", in use" : ", in use once the mode is off"));
    } else {
        a.line("no calibration is stored: the controllers run on [design]", Role::dim);
    }
}

}  // namespace

void calibrate_screen(Frame& f, const Model& m, const Ui& ui, int x, int y, int w, int h) {
    for (int r = y; r < y + h; ++r)
        f.fill(x, r, w, U' ', Role::normal);
    f.box(x, y, w, h, " calibration: the valve and the circuit ", Role::border);
    Area a{f, x + 2, x + w - 2, y + 1, y + h - 2};
    const auto& c = ui.calibrate;
    // The outcome of the screen's last request first: it is what the technician just did.
    if (!c.problem.empty()) a.line(c.problem, Role::error);
    if (!c.note.empty()) a.line(c.note, Role::dim);
    if (c.waiting) a.line("sent; waiting for sprayd...", Role::dim);
    if (!m.calibration.is_object() || calibrate_state(m).empty()) {
        a.line("waiting for sprayd's status...", Role::dim);
        return;
    }
    if (calibrate_state(m) == "running")
        progress(a, m.calibration, m, ui.units);
    else
        idle(a, m.calibration, c);
}

std::vector<std::pair<std::string, std::string>> calibrate_key_bar(const Model& m, const Ui& ui) {
    if (ui.calibrate.confirm_start) return {{"y", "Start (the valve moves)"}, {"n", "Back"}};
    if (calibrate_state(m) == "running") return {{"Esc", "Abort calibration"}};
    std::vector<std::pair<std::string, std::string>> keys;
    if (calibrate_pending(m)) {
        keys.push_back({"y", "Keep result"});
        keys.push_back({"d", "Discard"});
        keys.push_back({"Enter", "Run again"});
    } else {
        keys.push_back({"Enter", "Start calibration"});
    }
    keys.push_back({"Esc", "Close"});
    return keys;
}

}  // namespace sprayd::spraytop
