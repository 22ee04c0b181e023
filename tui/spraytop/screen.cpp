#include "screen.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "plot.hpp"

namespace sprayd::spraytop {

namespace {

constexpr int kLabel = 9;         // the left column's labels: "sections "
constexpr int kLeftRows = 15;     // rows the left column needs
constexpr double kStale_s = 3.0;  // no message for this long: say the values may be old
constexpr int kScaleWidth = 5;    // "  4 ┤"

struct Line {
    std::string text;
    Role role;
};

int left_width(int width) {
    return width >= 160 ? 44 : width >= 120 ? 38 : 32;
}

// ---- big digits --------------------------------------------------------------------------
// Three rows of half blocks: six pixel rows, the bottom one blank, like a seven-segment display.
struct Glyph {
    std::array<const char*, 3> rows;
};
const Glyph* big_glyph(char c) {
    static const Glyph digits[10] = {{{"█▀█", "█ █", "▀▀▀"}}, {{"▀█ ", " █ ", "▀▀▀"}},
                                     {{"▀▀█", "█▀▀", "▀▀▀"}}, {{"▀▀█", " ▀█", "▀▀▀"}},
                                     {{"█ █", "▀▀█", "  ▀"}}, {{"█▀▀", "▀▀█", "▀▀▀"}},
                                     {{"█▀▀", "█▀█", "▀▀▀"}}, {{"▀▀█", "  █", "  ▀"}},
                                     {{"█▀█", "█▀█", "▀▀▀"}}, {{"█▀█", "▀▀█", "▀▀▀"}}};
    static const Glyph point{{" ", " ", "▀"}};
    static const Glyph minus{{"   ", "▀▀▀", "   "}};
    if (c >= '0' && c <= '9') return &digits[c - '0'];
    if (c == '.') return &point;
    if (c == '-') return &minus;
    return nullptr;
}

int big_width(const std::string& text) {
    int w = 0;
    for (const char c : text)
        if (const Glyph* g = big_glyph(c)) w += columns(g->rows[0]) + 1;
    return std::max(w - 1, 0);
}

int draw_big(Frame& f, int x, int y, const std::string& text, Role role) {
    for (const char c : text) {
        const Glyph* g = big_glyph(c);
        if (g == nullptr) continue;
        for (int r = 0; r < 3; ++r)
            f.put(x, y + r, g->rows[static_cast<std::size_t>(r)], role);
        x += columns(g->rows[0]) + 1;
    }
    return x;
}

// ---- words -------------------------------------------------------------------------------
std::string mode_word(const std::string& mode) {
    if (mode == "pressure") return "PRESSURE";
    if (mode == "rate") return "RATE";
    if (mode == "manual") return "MANUAL";
    if (mode == "off") return "OFF";
    return mode.empty() ? "--" : mode;
}

std::string latency_text(double us) {
    return us < 1000.0 ? format("%.0f µs", us) : format("%.1f ms", us / 1000.0);
}

std::string kind_word(const std::string& kind) {
    if (kind == "setpoint") return "set-point";
    if (kind == "rate") return "target rate";
    if (kind == "speed_source") return "speed source";
    if (kind == "speed") return "typed speed";
    return kind;
}

// Set-point and rate values in events are in bar and L/ha; shown in the operator's units.
std::string event_value(const std::string& kind, const std::string& value, const Units& u) {
    const auto v = parse_typed_number(value);
    if (!v) return value;
    if (kind == "setpoint") return format("%.*f", u.pressure_decimals(), u.pressure_from_bar(*v));
    if (kind == "rate") return format("%.*f", u.rate_decimals(), u.rate_from_lha(*v));
    return value;
}

// The daemon writes sections as "1 2 3"; none is an empty string.
std::string event_sections(const std::string& value) {
    return value.empty() ? "none" : value;
}

std::string event_text(const Event& e, const Units& u) {
    if (!e.text.empty()) return e.text;
    std::string out = kind_word(e.kind) + " ";
    std::string from = event_value(e.kind, e.old_value, u);
    std::string to = event_value(e.kind, e.new_value, u);
    if (e.kind == "sections") {
        from = event_sections(from);
        to = event_sections(to);
    }
    out += from.empty() ? to : from + " → " + to;
    if (e.kind == "setpoint") out += std::string(" ") + u.pressure_unit();
    if (e.kind == "rate") out += std::string(" ") + u.rate_unit();
    if (!e.note.empty()) out += " (" + e.note + ")";
    return out;
}

// Joins parts with a space while they fit in `width`.
std::string fit(const std::vector<std::string>& parts, int width) {
    std::string out;
    for (const auto& p : parts) {
        const std::string next = out.empty() ? p : out + " " + p;
        if (columns(next) > width) break;
        out = next;
    }
    return out;
}

// ---- the rows ----------------------------------------------------------------------------
void header(Frame& f, const Model& m, const Ui& ui) {
    const int w = f.width();
    f.fill(0, 0, w, U' ', Role::title);
    int x = f.put(1, 0, "spraytop", Role::title);
    x = f.put(x + 2, 0, " " + (m.connected() ? mode_word(m.mode) : std::string("--")) + " ",
              Role::mode_badge);
    if (m.connected() && m.read_only()) x = f.put(x + 1, 0, " READ-ONLY ", Role::read_only);
    if (m.link == Link::disconnected) x = f.put(x + 1, 0, " DISCONNECTED ", Role::alarm);
    std::vector<std::string> right;
    if (m.connected()) {
        right.push_back("sprayd " + m.release);
        right.push_back(m.plant == "sim" ? (w >= 100 ? "simulated sprayer" : "sim") : m.plant);
        if (!m.user.empty()) right.push_back(m.user);
    }
    if (w >= 100) right.push_back(ui.units.system() == UnitSystem::metric ? "metric" : "imperial");
    right.push_back(m.clock);
    std::string text;
    for (const auto& r : right)
        text += (text.empty() ? "" : " · ") + r;
    if (columns(text) < w - x - 2) f.put_right(w - 1, 0, text, Role::title);
}

std::vector<Line> banner(const Model& m, int width) {
    std::vector<Line> out;
    auto add = [&](const std::string& text, Role role, std::size_t max_lines) {
        for (auto& line : wrap(text, width - 2)) {
            if (out.size() >= max_lines) break;
            out.push_back({std::move(line), role});
        }
    };
    if (m.link == Link::connecting) {
        add("connecting to sprayd at " + m.socket_path + " ...", Role::warn, 3);
        return out;
    }
    if (m.link == Link::disconnected) {
        add(format("DISCONNECTED from sprayd, retrying every second (attempt %d): ", m.attempts) +
                m.link_error,
            Role::alarm, 3);
        return out;
    }
    if (m.now.monotonic_s - m.last_message_s > kStale_s)
        add(format("no news from sprayd for %.0f s: the values shown may be old",
                   m.now.monotonic_s - m.last_message_s),
            Role::warn, 1);
    std::size_t shown = 0;
    for (const auto& a : m.alarms) {
        if (out.size() >= 3) break;
        const std::string since =
            parse_iso_time(a.since) ? clock_text(*parse_iso_time(a.since)) : std::string();
        std::string text = (a.acknowledged ? "alarm (acknowledged) " : "ALARM ") + a.code + ": " +
                           (a.message.empty() ? "(reading the details)" : a.message);
        if (!since.empty()) text += " Since " + since + ".";
        if (!a.acknowledged) text += " Space acknowledges.";
        const std::size_t room = m.alarms.size() - shown > 1 ? out.size() + 2 : 3;
        add(text, a.acknowledged ? Role::warn : Role::alarm, std::min<std::size_t>(room, 3));
        ++shown;
    }
    if (shown < m.alarms.size() && !out.empty()) {
        std::string rest = format("+%zu more alarms:", m.alarms.size() - shown);
        for (std::size_t i = shown; i < m.alarms.size(); ++i)
            rest += " " + m.alarms[i].code;
        out.back() = {rest, Role::alarm};
    }
    if (out.empty()) out.push_back({"no alarms", Role::good});
    return out;
}

std::vector<Line> bottom(const Model& m, const Ui& ui, int width, int lines) {
    std::vector<Line> out;
    if (ui.entry != Entry::none) {
        const bool setpoint = ui.entry == Entry::setpoint;
        out.push_back({format("%s in %s: ", setpoint ? "set-point" : "target rate",
                              setpoint ? ui.units.pressure_unit() : ui.units.rate_unit()) +
                           ui.entry_text + "_",
                       Role::entry});
        out.push_back({"Enter sends, Esc cancels", Role::dim});
        if (!ui.message.empty() && ui.tone == Tone::error) out[1] = {ui.message, Role::error};
        return out;
    }
    const double age = m.now.monotonic_s - ui.message_s;
    const double keep = ui.tone == Tone::error ? kErrorShownFor_s : kNudgeShownFor_s;
    if (ui.message.empty() || age > keep) return out;
    const Role role = ui.tone == Tone::error ? Role::error
                      : ui.tone == Tone::ok  ? Role::good
                                             : Role::normal;
    auto wrapped = wrap(ui.message, width - 2);
    if (static_cast<int>(wrapped.size()) > lines) {
        wrapped.resize(static_cast<std::size_t>(lines));
        std::u32string last = decode_utf8(wrapped.back());
        if (static_cast<int>(last.size()) >= width - 3)
            last.resize(static_cast<std::size_t>(width - 3));
        last += U'…';
        std::string text;
        for (const char32_t c : last)
            text += encode_utf8(c);
        wrapped.back() = text;
    }
    for (auto& w : wrapped)
        out.push_back({std::move(w), role});
    return out;
}

void key_bar(Frame& f, const Model& m, const Ui& ui) {
    const int y = f.height() - 1;
    std::vector<std::pair<std::string, std::string>> keys;
    if (ui.help) {
        keys = {{"Esc", "Close help"}, {"q", "Close help"}};
    } else if (ui.gains.open && ui.gains.confirm_force) {
        keys = {{"y", "Apply anyway (force, recorded)"}, {"n", "Back"}, {"Esc", "Back"}};
    } else if (ui.gains.open) {
        keys = {{"Tab", "Next"},
                {"0-9.", "Type"},
                {"Bksp", "Delete"},
                {"Enter", "Send"},
                {"Esc", "Close"}};
    } else if (ui.entry != Entry::none) {
        keys = {{"0-9.", "Type"}, {"Bksp", "Delete"}, {"Enter", "Send"}, {"Esc", "Cancel"}};
    } else {
        keys = {{"?", "Help"}, {"p/r/m/o", "Mode"}, {"s", "Set-point"}, {"t", "Rate"}};
        if (m.mode == "manual")
            keys.push_back({"↑↓", "Jog"});
        else
            keys.push_back({"+-", "Nudge"});
        keys.push_back({"1-9/a/n", "Sections"});
        keys.push_back({"g", "Gains"});
        keys.push_back({"q", "Quit"});
        if (!m.alarms.empty()) keys.push_back({"Space", "Ack"});
        keys.push_back({"v", "Span"});
        keys.push_back({"u", "Units"});
    }
    f.fill(0, y, f.width(), U' ', Role::key_label);
    int x = 0;
    for (const auto& [k, label] : keys) {
        if (x + columns(k) + 1 + columns(label) > f.width()) break;
        x = f.put(x, y, k, Role::key);
        x = f.put(x + 1, y, label, Role::key_label);
        x += 1;
    }
}

void left_column(Frame& f, const Model& m, const Ui& ui, int top, int rows, int width) {
    const Units& u = ui.units;
    const bool live = m.connected() && m.have_status;
    const int end = width - 1;
    auto label = [&](int row, const char* text) { f.put(1, top + row, text, Role::label, end); };
    auto value = [&](int row, const std::string& text, Role role = Role::value) {
        return f.put(1 + kLabel, top + row, text, role, end);
    };

    // The pressure, large, beside its set-point.
    const std::string big =
        live ? format("%.*f", u.pressure_decimals(), u.pressure_from_bar(m.pressure_bar)) : "--";
    draw_big(f, 1, top, big, Role::pressure);
    const int beside = 1 + std::max(big_width(big), 13) + 2;
    f.put(beside, top, u.pressure_unit(), Role::pressure, end);
    f.put(beside, top + 1, "set-point", Role::label, end);
    f.put(beside, top + 2, live ? u.pressure_text(m.setpoint_bar) : "--", Role::setpoint, end);

    label(3, "mode");
    if (live) {
        int x = value(3, mode_word(m.mode), Role::mode_badge);
        const bool automatic = m.mode == "pressure" || m.mode == "rate";
        const std::string state = m.mode == "off"      ? "sections closed"
                                  : m.mode == "manual" ? "you move the valve"
                                  : m.regulating       ? "regulating"
                                                       : "valve holds";
        f.put(x + 1, top + 3, state, automatic && !m.regulating ? Role::warn : Role::good, end);
    } else {
        value(3, "--");
    }

    label(4, "speed");
    if (live) {
        const int x = value(4, u.speed_text(m.speed_kmh));
        f.put(x + 1, top + 4, m.speed_source.empty() ? "" : "(" + m.speed_source + ")",
              m.speed_source == "none" ? Role::warn : Role::dim, end);
    } else {
        value(4, "--");
    }

    label(5, "rate");
    if (live) {
        int x = value(5, u.rate_text(m.target_rate_lha));
        f.put(x + 1, top + 5, "target", Role::dim, end);
        x = value(6, u.rate_text(m.actual_rate_lha));
        f.put(x + 1, top + 6, "actual", Role::dim, end);
    } else {
        value(5, "--");
    }

    label(7, "sections");
    if (live && !m.sections.empty()) {
        const long open = std::count(m.sections.begin(), m.sections.end(), true);
        value(7, format("%ld/%zu open, %d nozzles", open, m.sections.size(), m.nozzles_open));
        int x = 1;
        for (std::size_t i = 0; i < m.sections.size() && x + 3 <= end; ++i) {
            const std::string n = std::to_string(i + 1);
            if (m.sections[i])
                x = f.put(x, top + 8, "[" + n + "]", Role::section_on, end);
            else
                x = f.put(x, top + 8, " " + n + " ", Role::section_off, end);
        }
    } else {
        value(7, "--");
    }

    label(9, "valve");
    label(10, "motor");
    if (live) {
        const int x = value(9, format("%.1f°", m.valve_deg_est));
        f.put(x + 1, top + 9, "estimated", Role::dim, end);
        value(10, format("%+.2f V", m.voltage_v),
              std::fabs(m.voltage_v) > 0.005 ? Role::value : Role::dim);
    } else {
        value(9, "--");
        value(10, "--");
    }

    label(11, "control");
    label(12, "gains");
    label(13, "bound");
    label(14, "RT");
    if (live) {
        value(11, m.controller);
        value(12, format("E %g  a %g  hhat %g", m.gain_E, m.gain_a, m.gain_hhat),
              m.controller == "paper-smc" ? Role::value : Role::dim);
        const double margin = m.gain_E_max - m.gain_E;
        int x = value(13, format("E < %.3g", m.gain_E_max));
        f.put(x + 1, top + 13, format("margin %.2f", margin),
              margin <= 0                   ? Role::alarm
              : margin < 0.1 * m.gain_E_max ? Role::warn
                                            : Role::good,
              end);
        const bool missing = m.now.monotonic_s - m.rt.overruns_grew_s < 10.0;
        const std::string rt =
            fit({format("%lld missed", m.rt.overruns), "p99 " + latency_text(m.rt.latency_p99_us),
                 "max " + latency_text(m.rt.latency_max_us)},
                end - 1 - kLabel);
        value(14, rt, missing || m.rt.latency_p99_us > 500.0 ? Role::warn : Role::value);
    } else {
        for (int r = 11; r <= 14; ++r)
            value(r, "--");
    }

    // With room to spare: what the farm office and the technician want besides.
    int row = kLeftRows;
    if (live && row < rows) {
        label(row, "sprayed");
        value(row++, format("%.2f ha, %.0f L", m.area_ha, m.volume_l));
    }
    if (live && row < rows) {
        label(row, "latency");
        value(row++, fit({"p50 " + latency_text(m.rt.latency_p50_us),
                          "p99.9 " + latency_text(m.rt.latency_p999_us)},
                         end - 1 - kLabel));
    }
    if (live && m.valve_deg_sim && row < rows) {
        label(row, "sim");
        value(row++, format("valve at %.1f° (the simulator's true angle)", *m.valve_deg_sim));
    }
}

void plot_box(Frame& f, const Model& m, const Ui& ui, int x, int y, int w, int h) {
    const Units& u = ui.units;
    f.box(x, y, w, h, "", Role::border);
    int tx = f.put(x + 2, y, " pressure ", Role::label);
    tx = f.put(tx, y, "⣿", Role::pressure);
    tx = f.put(tx, y, " set-point ", Role::label);
    tx = f.put(tx, y, "⠉⠉", Role::setpoint);
    f.put(tx, y, std::string(" ") + u.pressure_unit() + " ", Role::label);
    f.put_right(x + w - 2, y, std::string(" ") + span_label(ui.span) + " (v) ", Role::label);

    const int rows = h - 2, cols = w - 2 - kScaleWidth;
    const int px = x + 1 + kScaleWidth, py = y + 1;
    if (rows <= 0 || cols <= 0) return;
    const double span = span_seconds(ui.span);
    const double t1 = m.now.monotonic_s, t0 = t1 - span;
    const auto points = plot_points(m, t0);
    const PlotScale scale = choose_scale(points, u, rows);

    // The scale: a label at each tick's row.
    for (int r = 0; r < rows; ++r)
        f.set(px - 1, py + r, U'│', Role::border);
    const int height = rows * 4;
    for (double v = 0.0; v <= scale.top + 1e-9; v += scale.step) {
        const int dot = static_cast<int>(std::lround((1.0 - v / scale.top) * (height - 1)));
        const int r = std::clamp(dot / 4, 0, rows - 1);
        f.put_right(px - 1, py + r, format("%g", v), Role::label);
        f.set(px - 1, py + r, U'┤', Role::border);
    }
    draw_plot(f, px, py, cols, rows, points, t0, t1, scale, u, m.history_every_s);

    // The time axis, in the bottom border.
    const int by = y + h - 1;
    auto ago = [&](double s) {
        return s >= 120.0 ? format("-%g min", s / 60.0) : format("-%g s", s);
    };
    f.put(px, by, ago(span), Role::label);
    f.put(px + cols / 2 - 2, by, ago(span / 2), Role::label);
    f.put_right(px + cols, by, "now", Role::label);

    // The longest span needs the daemon's history.
    if (ui.span == Span::ten_minutes && m.history_state != HistoryState::available) {
        const double seen = m.live.empty() ? 0.0 : t1 - m.live.front().time_s;
        const std::string why = m.history_code == "unknown_command"
                                    ? std::string("this sprayd keeps none")
                                    : m.history_note;
        const std::string note =
            m.history_state == HistoryState::unknown
                ? std::string("asking sprayd for its history...")
                : "10 min needs the history database (" + why +
                      format("); showing what spraytop saw: %.0f s", std::min(seen, 600.0));
        int r = 0;
        for (const auto& line : wrap(note, cols))
            if (r < rows) f.put(px, py + r++, line, Role::warn);
    }
}

void events_box(Frame& f, const Model& m, const Ui& ui, int y, int rows) {
    if (rows <= 0) return;
    const int w = f.width();
    f.fill(0, y, w, U'─', Role::border);
    const bool own = m.history_state != HistoryState::available;
    f.put(2, y,
          own ? " recent events (as spraytop saw them; sprayd's own record needs its history) "
              : " recent events ",
          Role::label, w - 2);
    int r = 1;
    if (m.events.empty() && r < rows) f.put(2, y + r, "none yet", Role::dim);
    for (const auto& e : m.events) {
        if (r >= rows) break;
        int x = f.put(1, y + r, e.clock, Role::dim);
        const Role role = e.kind == "alarm" ? Role::warn
                          : e.kind == "link" && e.text.find("lost") != std::string::npos
                              ? Role::alarm
                          : e.kind == "link" ? Role::good
                                             : Role::value;
        x = f.put(x + 2, y + r, event_text(e, ui.units), role, w - 1);
        if (!e.actor.empty()) f.put(x + 2, y + r, "by " + e.actor, Role::dim, w - 1);
        ++r;
    }
}

void gains_editor(Frame& f, const Model& m, const Ui& ui, int x, int y, int w, int h) {
    const auto& g = ui.gains;
    for (int r = y; r < y + h; ++r)
        f.fill(x, r, w, U' ', Role::normal);
    f.box(x, y, w, h, " gains of the paper's controller, paper-smc ", Role::border);
    const int inner = w - 4, left = x + 2, last = y + h - 2;
    int row = y + 1;
    auto line = [&](const std::string& text, Role role) {
        for (const auto& l : wrap(text, inner)) {
            if (row > last) return;
            f.put(left, row++, l, role, x + w - 2);
        }
    };
    static const char* names[3] = {"E", "a", "hhat"};
    static const char* units[3] = {"1/s", "1/s", "s"};
    static const char* meaning[3] = {"observer gain (21)", "attraction (28)", "delay estimate"};
    const auto typed = typed_gains(g);
    for (int i = 0; i < 3 && row <= last; ++i) {
        const bool focus = g.field == i;
        const auto& t = g.text[static_cast<std::size_t>(i)];
        int cx = f.put(left, row, focus ? "> " : "  ", Role::entry);
        cx = f.put(cx, row, names[i], Role::label);
        const std::string field = t + (focus ? "_" : "");
        f.put(left + 8, row,
              "[" + field +
                  std::string(static_cast<std::size_t>(std::max(0, 10 - columns(field))), ' ') +
                  "]",
              focus ? Role::entry : Role::value);
        f.put(left + 21, row, units[i], Role::label);
        f.put(left + 26, row, meaning[i], Role::dim, x + w - 2);
        ++row;
    }
    if (row <= last) ++row;
    if (g.confirm_force) {
        // The daemon's refusal names the bound and the theorem; then the question.
        line("sprayd refused: " + g.refusal, Role::error);
        line("Apply anyway, beyond the bound? The override is recorded.", Role::alarm);
        line("y: yes, force it    n: no, back to editing", Role::alarm);
        return;
    }
    // The bound, live as E is typed.
    const auto& E = typed.values[0];
    line(format("E must stay below %.4f 1/s: ", m.gain_E_max) + m.gain_bound_why, Role::label);
    if (E) {
        const double margin = m.gain_E_max - *E;
        if (margin <= 0)
            line(format("E = %g is BEYOND the bound by %.2f: the loop may oscillate", *E, -margin),
                 Role::alarm);
        else
            line(format("margin %.2f 1/s (E is %.0f %% of the bound)", margin,
                        100.0 * *E / m.gain_E_max),
                 margin < 0.1 * m.gain_E_max ? Role::warn : Role::good);
    }
    if (m.controller != "paper-smc")
        line("running now: " + m.controller + "; these gains take effect when paper-smc runs",
             Role::dim);
    if (!g.problem.empty()) line(g.problem, Role::error);
    if (g.waiting) line("sent; waiting for sprayd...", Role::dim);
    if (row <= last) f.put(left, last, "Tab next  Enter send  Esc close", Role::dim, x + w - 2);
}

void help_screen(Frame& f, int top, int bottom_row) {
    const int w = f.width(), h = bottom_row - top;
    for (int r = top; r < bottom_row; ++r)
        f.fill(0, r, w, U' ', Role::normal);
    f.box(0, top, w, h, " spraytop help ", Role::border);
    // One line each at 80 columns: the help must fit the smallest screen whole.
    static const std::pair<const char*, const char*> keys[] = {
        {"p r m o", "mode: pressure, rate (follows the speed), manual, off"},
        {"s  t", "type the pressure set-point, the target rate; Enter sends"},
        {"+ -", "nudge the set-point (pressure mode) or rate (rate mode)"},
        {"↑ ↓", "manual mode: jog the valve closed (more pressure) or open"},
        {"1-9  a  n", "open or close that section; a: all open, n: all closed"},
        {"g", "gains editor with the stability bound; asks before forcing"},
        {"v Tab  u", "plot span 10 s, 60 s, 10 min; units metric or imperial"},
        {"Space", "acknowledge the alarms; they stay listed until they clear"},
        {"Esc", "cancels typing, closes the gains editor and this help"},
        {"? F1  q F10", "this help; quit spraytop (sprayd keeps running)"},
        {"", ""},
        {"pressure", "at the nozzles (mean of 50 ms); set-point: what sprayd aims at"},
        {"plot", "pressure ⣿ solid, set-point ⠉ dotted; scale in bar or psi"},
        {"bound", "gain E must stay below E_max (Theorem 2) or the loop may hunt"},
        {"RT", "the 1 kHz control loop: periods missed, wake-up latency"},
        {"alarms", "red until acknowledged, yellow after, gone when they clear"},
        {"READ-ONLY", "this user may watch; root and group sprayd may change things"},
    };
    int row = top + 1;
    const int desc = 15;
    for (const auto& [k, text] : keys) {
        if (row >= bottom_row - 1) break;
        f.put(2, row, k, Role::key_label);
        for (const auto& l : wrap(text, w - desc - 2)) {
            if (row >= bottom_row - 1) break;
            f.put(desc, row++, l, Role::normal, w - 1);
        }
        if (*text == '\0') ++row;
    }
}

void too_small(Frame& f) {
    const int w = f.width(), h = f.height();
    const std::vector<std::string> text = {
        "terminal too small",
        format("%dx%d; spraytop needs at least %dx%d", w, h, kMinWidth, kMinHeight),
        "enlarge the window, or press q to quit"};
    int y = std::max(0, h / 2 - 1);
    Role role = Role::alarm;
    for (const auto& t : text) {
        for (const auto& line : wrap(t, w))
            f.put(std::max(0, (w - columns(line)) / 2), y++, line, role);
        role = Role::normal;
    }
}

}  // namespace

int plot_points_across(int width) {
    const int w = std::max(width, kMinWidth);
    return (w - left_width(w) - 2 - kScaleWidth) * 2;
}

Frame render(const Model& m, const Ui& ui, int width, int height) {
    Frame f(width, height);
    if (width < kMinWidth || height < kMinHeight) {
        too_small(f);
        return f;
    }
    header(f, m, ui);
    const auto top_lines = banner(m, width);
    int y = 1;
    for (const auto& l : top_lines) {
        const Role role = l.role == Role::alarm  ? Role::alarm_bar
                          : l.role == Role::warn ? Role::warn_bar
                                                 : l.role;
        f.fill(0, y, width, U' ', role);
        f.put(1, y++, l.text, role);
    }
    const int message_rows = height >= 30 ? 3 : 2;
    const int body_top = y, body_bottom = height - 1 - message_rows;
    const auto messages = bottom(m, ui, width, message_rows);
    for (int i = 0; i < static_cast<int>(messages.size()) && i < message_rows; ++i)
        f.put(1, body_bottom + i, messages[static_cast<std::size_t>(i)].text,
              messages[static_cast<std::size_t>(i)].role);
    key_bar(f, m, ui);

    const int body = body_bottom - body_top;
    const int events = body >= 30 ? std::min(12, body / 4) : std::max(body - kLeftRows, 0);
    const int top_rows = body - events;
    const int left = left_width(width);
    left_column(f, m, ui, body_top, top_rows, left);
    plot_box(f, m, ui, left, body_top, width - left, top_rows);
    events_box(f, m, ui, body_top + top_rows, events);
    if (ui.gains.open) gains_editor(f, m, ui, left, body_top, width - left, top_rows);
    if (ui.help) help_screen(f, 1, height - 1);
    return f;
}

}  // namespace sprayd::spraytop
