#include "screen.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "calibrate_screen.hpp"
#include "plot.hpp"
#include "record_screen.hpp"
#include "wording.hpp"

namespace sprayd::spraytop {

namespace {

constexpr int kLabel = 9;         // the left column's labels: "sections "
constexpr int kLeftRows = 14;     // rows the left column needs at 80x24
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
// Each glyph a bitmap of 3 x 5 pixels, drawn `scale` times larger in half blocks (two pixel
// rows a text row), like a seven-segment display; without UTF-8, in seven-segment ASCII.
struct Bitmap {
    int width;
    std::array<const char*, 5> rows;
};
const Bitmap* bitmap(char c) {
    static const Bitmap digits[10] = {
        {3, {"###", "#.#", "#.#", "#.#", "###"}}, {3, {"##.", ".#.", ".#.", ".#.", "###"}},
        {3, {"###", "..#", "###", "#..", "###"}}, {3, {"###", "..#", ".##", "..#", "###"}},
        {3, {"#.#", "#.#", "###", "..#", "..#"}}, {3, {"###", "#..", "###", "..#", "###"}},
        {3, {"###", "#..", "###", "#.#", "###"}}, {3, {"###", "..#", "..#", "..#", "..#"}},
        {3, {"###", "#.#", "###", "#.#", "###"}}, {3, {"###", "#.#", "###", "..#", "###"}}};
    static const Bitmap point{1, {".", ".", ".", ".", "#"}};
    static const Bitmap minus{3, {"...", "...", "###", "...", "..."}};
    if (c >= '0' && c <= '9') return &digits[c - '0'];
    if (c == '.') return &point;
    if (c == '-') return &minus;
    return nullptr;
}

// Seven-segment ASCII, three rows a glyph: readable on any terminal.
const char* ascii_glyph(char c, int row) {
    static const char* digits[10][3] = {
        {" _ ", "| |", "|_|"}, {"   ", "  |", "  |"}, {" _ ", " _|", "|_ "}, {" _ ", " _|", " _|"},
        {"   ", "|_|", "  |"}, {" _ ", "|_ ", " _|"}, {" _ ", "|_ ", "|_|"}, {" _ ", "  |", "  |"},
        {" _ ", "|_|", "|_|"}, {" _ ", "|_|", " _|"}};
    static const char* point[3] = {" ", " ", "."};
    static const char* minus[3] = {"   ", " _ ", "   "};
    if (c >= '0' && c <= '9') return digits[c - '0'][row];
    if (c == '.') return point[row];
    if (c == '-') return minus[row];
    return nullptr;
}

struct BigDigits {
    int scale = 1;
    bool ascii = false;
    int rows() const { return ascii ? 3 : (5 * scale + 1) / 2; }
    int width(const std::string& text) const {
        int w = 0;
        for (const char c : text) {
            if (ascii) {
                if (const char* g = ascii_glyph(c, 0)) w += columns(g) + 1;
            } else if (const Bitmap* b = bitmap(c)) {
                w += (b->width + 1) * scale;
            }
        }
        return std::max(w - (ascii ? 1 : scale), 0);
    }
};

bool pixel(const Bitmap& b, int px, int py, int scale) {
    const int r = py / scale;
    return r < 5 && b.rows[static_cast<std::size_t>(r)][px / scale] == '#';
}

void draw_big(Frame& f, int x, int y, const std::string& text, const BigDigits& big, Role role) {
    for (const char c : text) {
        if (big.ascii) {
            if (ascii_glyph(c, 0) == nullptr) continue;
            for (int r = 0; r < 3; ++r)
                f.put(x, y + r, ascii_glyph(c, r), role);
            x += columns(ascii_glyph(c, 0)) + 1;
            continue;
        }
        const Bitmap* b = bitmap(c);
        if (b == nullptr) continue;
        const int s = big.scale;
        for (int r = 0; r < big.rows(); ++r)
            for (int px = 0; px < b->width * s; ++px) {
                const bool upper = pixel(*b, px, 2 * r, s), lower = pixel(*b, px, 2 * r + 1, s);
                if (upper || lower)
                    f.set(x + px, y + r, upper && lower ? U'█' : upper ? U'▀' : U'▄', role);
            }
        x += (b->width + 1) * s;
    }
}

// The largest digits that leave `other_rows` rows for the rest of the column and fit `width`.
BigDigits choose_big(const std::string& text, bool ascii, int rows, int other_rows, int width) {
    BigDigits big{1, ascii};
    if (ascii) return big;
    for (int s = 2; s <= 6; ++s) {
        const BigDigits next{s, false};
        // From scale 2 the unit and set-point go on a row under the digits.
        if (next.rows() + 1 + other_rows > rows || next.width(text) > width) break;
        big = next;
    }
    return big;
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
    if (e.kind == "ack") return "alarms acknowledged: " + tui::ack_event_text(e.new_value, e.note);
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
    // Nobody in the cab may take the simulated sprayer for the real one.
    if (m.connected() && m.plant == "sim") x = f.put(x + 1, 0, " SIMULATOR ", Role::warn);
    std::vector<std::string> right;
    if (m.connected()) {
        right.push_back("sprayd " + m.release);
        if (m.plant != "sim")
            right.push_back(m.plant);
        else if (w >= 100)
            right.push_back("simulated sprayer");
        if (!m.user.empty()) right.push_back(m.user);
    }
    if (w >= 100) right.push_back(unit_system_name(ui.units.system()));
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

// The range the daemon accepts, in the operator's units: " (1.00 to 5.00)"; "" until known.
std::string entry_range(const Limits& l, const Units& u, bool setpoint) {
    if (setpoint) {
        if (l.setpoint_max_bar <= 0.0) return "";
        return format(" (%.*f to %.*f)", u.pressure_decimals(),
                      u.pressure_from_bar(l.setpoint_min_bar), u.pressure_decimals(),
                      u.pressure_from_bar(l.setpoint_max_bar));
    }
    return format(" (%.*f to %.*f)", u.rate_decimals(), u.rate_from_lha(l.rate_min_lha),
                  u.rate_decimals(), u.rate_from_lha(l.rate_max_lha));
}

std::vector<Line> bottom(const Model& m, const Ui& ui, int width, int lines) {
    std::vector<Line> out;
    if (ui.entry != Entry::none) {
        const bool setpoint = ui.entry == Entry::setpoint;
        out.push_back({format("%s in %s%s: ", setpoint ? "set-point" : "target rate",
                              setpoint ? ui.units.pressure_unit() : ui.units.rate_unit(),
                              entry_range(m.limits, ui.units, setpoint).c_str()) +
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

// One key of the bar: its label where there is room, a shorter one, or the key alone.
struct BarKey {
    std::string key, label, compact;  // compact empty: the key alone once it must shrink
    int shrink = 0;                   // the order in which keys give up their words (0 first)
};

int bar_width(const std::vector<BarKey>& keys, const std::vector<int>& level) {
    int w = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const std::string& l = level[i] == 0 ? keys[i].label : keys[i].compact;
        w += columns(keys[i].key) + (level[i] < 2 && !l.empty() ? 1 + columns(l) : 0) + 1;
    }
    return w - 1;
}

// The main screen's keys, every one of them; the words go, least needed first, only as far as
// the width needs (at 80 columns: "? Help p/r/m/o Mode s/t ... C Calib f Field ... q Quit").
std::vector<BarKey> main_keys(const Model& m, const Ui& ui) {
    std::vector<BarKey> keys = {{"?", "Help", "Help", 13},
                                {"p/r/m/o", "Mode", "Mode", 5},
                                {"s", "Set", "", 3},
                                {"t", "Rate", "", 2}};
    if (m.mode == "manual")
        keys.push_back({"↑↓", "Jog", "Jog", 6});
    else
        keys.push_back({"+-", "Nudge", "", 4});
    keys.push_back({"1-9/a/n", "Sections", "Sect", 7});
    keys.push_back({"j", m.job ? "Stop job" : "Job", m.job ? "Stop" : "Job", 8});
    keys.push_back({"g", "Gains", "Gains", 9});
    keys.push_back({"C", "Calibrate", "Calib", 10});
    keys.push_back({"f", ui.field ? "Gauges" : "Field", ui.field ? "Gauges" : "Field", 11});
    if (!m.alarms.empty()) keys.push_back({"Space", "Ack", "Ack", 12});
    keys.push_back({"v", "Span", "", 1});
    keys.push_back({"u", "Units", "", 0});
    keys.push_back({"q", "Quit", "Quit", 14});
    return keys;
}

// Each key's level (0 its label, 1 the compact one, 2 the key alone): the fewest changes that fit.
std::vector<int> fit_levels(const std::vector<BarKey>& keys, int width) {
    std::vector<int> level(keys.size(), 0);
    std::vector<std::size_t> order(keys.size());
    for (std::size_t i = 0; i < order.size(); ++i)
        order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return keys[a].shrink < keys[b].shrink; });
    for (int to = 1; to <= 2; ++to)
        for (const std::size_t i : order) {
            if (bar_width(keys, level) <= width) return level;
            level[i] = to;
        }
    return level;
}

void key_bar(Frame& f, const Model& m, const Ui& ui) {
    const int y = f.height() - 1;
    std::vector<std::pair<std::string, std::string>> pairs;
    std::vector<BarKey> keys;
    if (ui.help) {
        pairs = {{"Esc", "Close help"}, {"q", "Close help"}};
    } else if (ui.gains.open && ui.gains.confirm_force) {
        pairs = {{"y", "Apply anyway (force, recorded)"}, {"n", "Back"}, {"Esc", "Back"}};
    } else if (ui.gains.open) {
        pairs = {{"Tab", "Next"},
                 {"0-9.", "Type"},
                 {"Bksp", "Delete"},
                 {"Enter", "Send"},
                 {"Esc", "Close"}};
    } else if (ui.calibrate.open) {
        pairs = calibrate_key_bar(m, ui);
    } else if (ui.entry != Entry::none) {
        pairs = {{"0-9.", "Type"}, {"Bksp", "Delete"}, {"Enter", "Send"}, {"Esc", "Cancel"}};
    } else {
        keys = main_keys(m, ui);
    }
    for (auto& [k, label] : pairs)
        keys.push_back({std::move(k), label, label, 0});
    const std::vector<int> level = fit_levels(keys, f.width());
    f.fill(0, y, f.width(), U' ', Role::key_label);
    int x = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const std::string& label = level[i] == 0 ? keys[i].label : keys[i].compact;
        const bool words = level[i] < 2 && !label.empty();
        if (x + columns(keys[i].key) + (words ? 1 + columns(label) : 0) > f.width()) break;
        x = f.put(x, y, keys[i].key, Role::key);
        if (words) x = f.put(x + 1, y, label, Role::key_label);
        x += 1;
    }
}

// Why requested sections are closed: off closes them, and the boom closes when the sprayer stops.
std::string closed_why(const Model& m) {
    for (std::size_t i = 0; i < m.sections.size() && i < m.sections_open.size(); ++i)
        if (m.sections[i] && !m.sections_open[i]) return m.mode == "off" ? "off" : "stopped";
    return "";
}

void sections_rows(Frame& f, const Model& m, int y, int value_x, int end) {
    long open = 0;
    for (std::size_t i = 0; i < m.sections.size() && i < m.sections_open.size(); ++i)
        open += m.sections[i] && m.sections_open[i] ? 1 : 0;
    const std::string why = closed_why(m);
    f.put(value_x, y,
          why.empty() ? format("%ld/%zu open, %d nozzles", open, m.sections.size(), m.nozzles_open)
                      : format("%ld/%zu open: %s", open, m.sections.size(), why.c_str()),
          why.empty() ? Role::value : Role::warn, end);
    int x = 1;
    for (std::size_t i = 0; i < m.sections.size() && x + 3 <= end; ++i) {
        const std::string n = std::to_string(i + 1);
        // Open when asked for and seen open: a section just asked for shows (n) until the
        // next status says its valve opened.
        const bool is_open = m.sections[i] && i < m.sections_open.size() && m.sections_open[i];
        // [n] open; (n) asked for but closed; n closed.
        if (is_open)
            x = f.put(x, y + 1, "[" + n + "]", Role::section_on, end);
        else if (m.sections[i])
            x = f.put(x, y + 1, "(" + n + ")", Role::warn, end);
        else
            x = f.put(x, y + 1, " " + n + " ", Role::section_off, end);
    }
}

// The control loop's health: missed periods of the last minute, not a count that only grows.
std::string rt_text(const Model& m, int width) {
    const long long recent = m.rt.overruns - m.rt.overruns_minute_ago;
    std::string text = recent == 0 ? std::string("ok") : format("%lld missed in 1 min", recent);
    for (const std::string& more : {"p99 " + latency_text(m.rt.latency_p99_us),
                                    "max " + latency_text(m.rt.latency_max_us)}) {
        if (columns(text + ", " + more) > width) break;
        text += ", " + more;
    }
    return text;
}

constexpr int kRowsBelowDigits = 11;  // mode ... RT: what the left column holds at 80x24

// The left column, row by row: a label, and its value from column kLabel on.
struct Column {
    Frame& f;
    int top, end, row = 0;
    int value_x() const { return 1 + kLabel; }
    int room() const { return end - value_x(); }
    void label(const char* text) const { f.put(1, top + row, text, Role::label, end); }
    int value(const std::string& text, Role role = Role::value) const {
        return f.put(value_x(), top + row, text, role, end);
    }
    void after(int x, const std::string& text, Role role) const {
        f.put(x + 1, top + row, text, role, end);
    }
};

// The pressure, large, with its set-point beside it or, when the digits are larger, under.
void pressure_rows(Column& c, const Model& m, const Ui& ui, bool live, int rows) {
    const Units& u = ui.units;
    const std::string big_text =
        live ? format("%.*f", u.pressure_decimals(), u.pressure_from_bar(m.pressure_bar)) : "--";
    const BigDigits big = choose_big(big_text, ui.ascii, rows, kRowsBelowDigits, c.end - 1);
    draw_big(c.f, 1, c.top, big_text, big, Role::pressure);
    const std::string setpoint = live ? u.pressure_text(m.setpoint_bar) : "--";
    if (big.scale == 1) {
        const int beside = 1 + std::max(big.width(big_text), 13) + 2;
        c.f.put(beside, c.top, u.pressure_unit(), Role::pressure, c.end);
        c.f.put(beside, c.top + 1, "set-point", Role::label, c.end);
        c.f.put(beside, c.top + 2, setpoint, Role::setpoint, c.end);
        c.row = 3;
        return;
    }
    c.row = big.rows();
    int x = c.f.put(1, c.top + c.row, u.pressure_unit(), Role::pressure, c.end);
    x = c.f.put(x + 3, c.top + c.row, "set-point ", Role::label, c.end);
    c.f.put(x, c.top + c.row, setpoint, Role::setpoint, c.end);
    ++c.row;
}

// What the operator reads: mode, speed, rate, sections.
void operator_rows(Column& c, const Model& m, const Units& u, bool live) {
    c.label("mode");
    if (live) {
        const int x = c.value(mode_word(m.mode), Role::mode_badge);
        const bool automatic = m.mode == "pressure" || m.mode == "rate";
        const std::string state = m.mode == "off"      ? "valves closed"
                                  : m.mode == "manual" ? "↑↓ jog"
                                  : m.regulating       ? "regulating"
                                                       : "valve holds";
        c.after(x, state, automatic && !m.regulating ? Role::warn : Role::good);
    } else {
        c.value("--");
    }
    ++c.row;
    c.label("speed");
    if (live) {
        const int x = c.value(u.speed_text(m.speed_kmh));
        c.after(x, m.speed_source.empty() ? "" : "(" + m.speed_source + ")",
                m.speed_source == "none" ? Role::warn : Role::dim);
    } else {
        c.value("--");
    }
    ++c.row;
    c.label("rate");
    if (live) {
        c.after(c.value(u.rate_text(m.target_rate_lha)), "target", Role::dim);
        ++c.row;
        c.after(c.value(u.rate_text(m.actual_rate_lha)), "actual", Role::dim);
        ++c.row;
    } else {
        c.value("--");
        c.row += 2;
    }
    c.label("sections");
    if (live && !m.sections.empty())
        sections_rows(c.f, m, c.top + c.row, c.value_x(), c.end);
    else
        c.value("--");
    c.row += 2;
}

// The job, what was sprayed, the valve, the controller and the loop's health.
void machine_rows(Column& c, const Model& m, const Units& u, bool live) {
    c.label("job");
    if (live)
        c.value(m.job ? m.job->name : std::string("none (j starts one)"),
                m.job ? Role::value : Role::dim);
    else
        c.value("--");
    ++c.row;
    c.label("sprayed");
    if (live) {
        const double ha = m.job ? m.job->area_ha : m.area_ha;
        const double l = m.job ? m.job->volume_l : m.volume_l;
        c.value(fit({u.area_text(ha) + ",", u.volume_text(l), m.job ? "" : "in all"}, c.room()));
    } else {
        c.value("--");
    }
    ++c.row;
    c.label("valve");
    if (live) {
        const std::string valve = format("%.1f°  motor %+.2f V", m.valve_deg_est, m.voltage_v);
        c.value(columns(valve + "  estimated") <= c.room() ? valve + "  estimated" : valve);
    } else {
        c.value("--");
    }
    ++c.row;
    c.label("control");
    if (live) {
        // paper-smc's gain against its bound: while it runs, or when forced beyond it.
        const double margin = m.gain_E_max - m.gain_E;
        const bool paper = m.controller == "paper-smc";
        const Role role = margin <= 0                            ? Role::alarm
                          : paper && margin < 0.1 * m.gain_E_max ? Role::warn
                                                                 : Role::value;
        std::string text = m.controller;
        if (margin <= 0)
            text = fit({m.controller + ",", format("E %g ≥ %.3g", m.gain_E, m.gain_E_max)},
                       c.room());
        else if (paper)
            text = fit({m.controller, format("E %g < %.3g", m.gain_E, m.gain_E_max)}, c.room());
        c.value(text, role);
    } else {
        c.value("--");
    }
    ++c.row;
    c.label("RT");
    const bool missing = m.rt.overruns > m.rt.overruns_minute_ago;
    if (live)
        c.value(rt_text(m, c.room()),
                missing || m.rt.latency_p99_us > 500.0 ? Role::warn : Role::value);
    else
        c.value("--");
    ++c.row;
}

// With room to spare: what the technician wants besides.
void technician_rows(Column& c, const Model& m, int rows) {
    if (c.row < rows) {
        c.label("gains");
        c.value(format("E %g  a %g  hhat %g s", m.gain_E, m.gain_a, m.gain_hhat),
                m.controller == "paper-smc" ? Role::value : Role::dim);
        ++c.row;
    }
    if (c.row < rows) {
        c.label("bound");
        const double margin = m.gain_E_max - m.gain_E;
        const std::string bound = format("E < %.3g", m.gain_E_max);
        std::string after = format("margin %.2f 1/s", margin);
        if (columns(bound) + 1 + columns(after) > c.room()) after.resize(after.size() - 4);
        c.after(c.value(bound), after,
                margin <= 0                   ? Role::alarm
                : margin < 0.1 * m.gain_E_max ? Role::warn
                                              : Role::good);
        ++c.row;
    }
    if (c.row < rows) {
        c.label("latency");
        c.value(fit({"p50 " + latency_text(m.rt.latency_p50_us),
                     "p99.9 " + latency_text(m.rt.latency_p999_us),
                     format("%lld missed in all", m.rt.overruns)},
                    c.room()));
        ++c.row;
    }
    if (m.valve_deg_sim && c.row < rows) {
        c.label("sim");
        c.value(fit({format("valve at %.1f°", *m.valve_deg_sim), "(the simulator's true angle)"},
                    c.room()));
        ++c.row;
    }
}

void left_column(Frame& f, const Model& m, const Ui& ui, int top, int rows, int width) {
    const bool live = m.connected() && m.have_status;
    Column c{f, top, width - 1};
    pressure_rows(c, m, ui, live, rows);
    operator_rows(c, m, ui.units, live);
    machine_rows(c, m, ui.units, live);
    if (live) technician_rows(c, m, rows);
}

// Without UTF-8 braille dots would all read "*": the pressure is "*", the set-point "-".
void ascii_marks(Frame& f, int x, int y, int cols, int rows) {
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const Cell& cell = f.at(x + c, y + r);
            if (cell.glyph <= 0x2800 || cell.glyph > 0x28FF) continue;
            f.set(x + c, y + r, cell.role == Role::pressure ? U'*' : U'-', cell.role);
        }
}

void plot_box(Frame& f, const Model& m, const Ui& ui, int x, int y, int w, int h) {
    const Units& u = ui.units;
    f.box(x, y, w, h, "", Role::border);
    int tx = f.put(x + 2, y, " pressure ", Role::label);
    tx = f.put(tx, y, ui.ascii ? "*" : "⣿", Role::pressure);
    tx = f.put(tx, y, " set-point ", Role::label);
    tx = f.put(tx, y, ui.ascii ? "--" : "⠉⠉", Role::setpoint);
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
    if (ui.ascii) ascii_marks(f, px, py, cols, rows);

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
            line(format("E = %g is BEYOND the bound by %.2f 1/s: the loop may oscillate", *E,
                        -margin),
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
        {"C", "calibrate the valve: start (asks first), watch, keep or discard"},
        {"v Tab  u", "plot span 10 s, 60 s, 10 min; units metric, us, imperial"},
        {"j", "start a job (area and volume); j twice stops the running one"},
        {"f", "field view: the job's record and its coverage map, north up"},
        {"Space", "acknowledge the alarms; they stay listed until they clear"},
        {"Esc", "cancels typing, closes the gains editor and this help"},
        {"sections", "[n] open, (n) asked for but closed (off, or stopped), n closed"},
        {"? F1  q F10", "this help; quit spraytop (sprayd keeps running)"},
        {"", ""},
        {"pressure", "at the nozzles (mean of 50 ms); set-point: what sprayd aims at"},
        {"plot", "pressure solid (* in ASCII), set-point dotted (-); bar or psi"},
        {"gains", "paper-smc's E and a in 1/s, hhat (its delay estimate) in s"},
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
    if (ui.field) field_view(f, m.record, ui.ascii, body_top, body_bottom);
    if (ui.gains.open) gains_editor(f, m, ui, left, body_top, width - left, top_rows);
    if (ui.calibrate.open) calibrate_screen(f, m, ui, 0, body_top, width, height - 1 - body_top);
    if (ui.help) help_screen(f, 1, height - 1);
    return f;
}

}  // namespace sprayd::spraytop
