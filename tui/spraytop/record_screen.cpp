#include "record_screen.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "model.hpp"
#include "units.hpp"

namespace sprayd::spraytop {

namespace {
constexpr int kPanelWidth = 30;

// The braille bit of dot (dx, dy) in a cell of 2 x 4 dots.
constexpr std::array<std::array<int, 4>, 2> kDotBit = {{{0x01, 0x02, 0x04, 0x40},
                                                        {0x08, 0x10, 0x20, 0x80}}};

// The ground the view shows: the sprayed cells and the position, m, in the job's plane.
struct Extent {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool any = false;
    void add(double x, double y) {
        if (!any) {
            x0 = x1 = x;
            y0 = y1 = y;
            any = true;
            return;
        }
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
    }
};

Extent extent(const JobMapView& m) {
    Extent e;
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c)
            if (m.at(c, r)) {
                const double x = m.west_m + c * m.cell_m;
                const double y = m.south_m + (m.rows - 1 - r) * m.cell_m;
                e.add(x, y);
                e.add(x + m.cell_m, y + m.cell_m);
            }
    if (m.has_position) e.add(m.x_m, m.y_m);
    return e;
}

// 1, 2 or 5 times a power of ten, at most `most`.
double nice_length(double most) {
    if (most <= 0) return 0;
    const double p = std::pow(10.0, std::floor(std::log10(most)));
    for (const double k : {5.0, 2.0, 1.0})
        if (k * p <= most) return k * p;
    return p;
}

char32_t arrow(double heading_deg, bool ascii) {
    static constexpr char32_t kArrows[8] = {U'↑', U'↗', U'→', U'↘', U'↓', U'↙', U'←', U'↖'};
    static constexpr char32_t kAscii[8] = {U'^', U'/', U'>', U'\\', U'v', U'/', U'<', U'\\'};
    const double h = std::fmod(std::fmod(heading_deg, 360.0) + 360.0, 360.0);
    const int i = static_cast<int>(std::lround(h / 45.0)) % 8;
    return ascii ? kAscii[i] : kArrows[i];
}

std::string ha_text(double ha) {
    return format("%.4f ha", ha);
}

void panel_line(Frame& f, int& y, int bottom, const char* label, const std::string& value,
                Role role = Role::value) {
    if (y >= bottom) return;
    f.put(1, y, label, Role::label);
    f.put(11, y, value, role, kPanelWidth);
    ++y;
}

void job_panel(Frame& f, const RecordView& v, int top, int bottom) {
    int y = top;
    if (!v.job) {
        panel_line(f, y, bottom, "job", "none (j starts one)", Role::dim);
    } else {
        const JobDetail& j = *v.job;
        panel_line(f, y, bottom, "job", j.name);
        if (!j.field.empty()) panel_line(f, y, bottom, "field", j.field);
        if (!j.crop.empty()) panel_line(f, y, bottom, "crop", j.crop);
        if (!j.operator_name.empty()) panel_line(f, y, bottom, "operator", j.operator_name);
        for (std::size_t i = 0; i < j.products.size(); ++i)
            panel_line(f, y, bottom, i == 0 ? "product" : "", j.products[i]);
        if (j.water_lha) panel_line(f, y, bottom, "water", format("%g L/ha", *j.water_lha));
        panel_line(f, y, bottom, "area", ha_text(j.area_ha));
        if (j.overlap_ha) panel_line(f, y, bottom, "overlap", ha_text(*j.overlap_ha));
        if (j.gaps_ha) panel_line(f, y, bottom, "gaps", ha_text(*j.gaps_ha));
        panel_line(f, y, bottom, "volume", format("%.2f L", j.volume_l));
        if (j.area_from == "speed x width")
            panel_line(f, y, bottom, "", "from speed x width", Role::dim);  // no fix
        if (const auto t = parse_iso_time(j.started))
            panel_line(f, y, bottom, "started", clock_text(*t));
    }
    if (y < bottom) ++y;
    const PositionView& p = v.position;
    if (!p.known) {
        panel_line(f, y, bottom, "position", "no source", Role::dim);
    } else if (p.fix == "none" || p.fix.empty()) {
        panel_line(f, y, bottom, "position", "no fix", Role::warn);
    } else {
        panel_line(f, y, bottom, "position",
                   format("%.6f %c", std::abs(p.lat_deg), p.lat_deg < 0 ? 'S' : 'N'));
        panel_line(f, y, bottom, "",
                   format("%.6f %c", std::abs(p.lon_deg), p.lon_deg < 0 ? 'W' : 'E'));
        std::string fix = p.fix;
        if (p.hdop) fix += format(" HDOP %.1f", *p.hdop);
        if (p.satellites) fix += format(" %d sat", *p.satellites);
        panel_line(f, y, bottom, "fix", fix);
    }
}
}  // namespace

double draw_coverage(Frame& f, const JobMapView& m, bool ascii, int x, int y, int cols,
                     int rows) {
    const Extent e = extent(m);
    if (!e.any || cols <= 0 || rows <= 0) return 0.0;
    const int w = cols * 2, h = rows * 4;  // dots
    const double span_x = std::max(e.x1 - e.x0, m.cell_m), span_y = std::max(e.y1 - e.y0, m.cell_m);
    const double dot_m = std::max({span_x * 1.05 / w, span_y * 1.05 / h, 0.1});
    // Centred: the west edge and the north edge of the dots, m.
    const double west = (e.x0 + e.x1) / 2 - dot_m * w / 2, north = (e.y0 + e.y1) / 2 + dot_m * h / 2;
    std::vector<std::uint8_t> dots(static_cast<std::size_t>(w * h));
    auto mark = [&](double gx, double gy) {
        const int dx = static_cast<int>(std::floor((gx - west) / dot_m));
        const int dy = static_cast<int>(std::floor((north - gy) / dot_m));
        if (dx >= 0 && dy >= 0 && dx < w && dy < h) dots[static_cast<std::size_t>(dy * w + dx)] = 1;
    };
    // Each sprayed cell marks the dot under its centre (dots larger than cells)...
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c)
            if (m.at(c, r))
                mark(m.west_m + (c + 0.5) * m.cell_m, m.south_m + (m.rows - r - 0.5) * m.cell_m);
    // ...and each dot whose centre is on a sprayed cell is marked (dots smaller than cells).
    for (int dy = 0; dy < h; ++dy)
        for (int dx = 0; dx < w; ++dx) {
            const double gx = west + (dx + 0.5) * dot_m, gy = north - (dy + 0.5) * dot_m;
            const int c = static_cast<int>(std::floor((gx - m.west_m) / m.cell_m));
            const int r = m.rows - 1 - static_cast<int>(std::floor((gy - m.south_m) / m.cell_m));
            if (m.at(c, r)) dots[static_cast<std::size_t>(dy * w + dx)] = 1;
        }
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            int bits = 0;
            for (int dx = 0; dx < 2; ++dx)
                for (int dy = 0; dy < 4; ++dy)
                    if (dots[static_cast<std::size_t>((r * 4 + dy) * w + c * 2 + dx)] != 0)
                        bits |= kDotBit[static_cast<std::size_t>(dx)][static_cast<std::size_t>(dy)];
            if (bits != 0)
                f.set(x + c, y + r, ascii ? U'*' : static_cast<char32_t>(0x2800 + bits),
                      Role::section_on);
        }
    if (m.has_position) {
        const int c = static_cast<int>(std::floor((m.x_m - west) / dot_m / 2));
        const int r = static_cast<int>(std::floor((north - m.y_m) / dot_m / 4));
        if (c >= 0 && r >= 0 && c < cols && r < rows)
            f.set(x + c, y + r, arrow(m.heading_deg, ascii), Role::pressure);
    }
    return dot_m;
}

void field_view(Frame& f, const RecordView& v, bool ascii, int top, int bottom) {
    const int width = f.width();
    for (int r = top; r < bottom; ++r)
        f.fill(0, r, width, U' ', Role::normal);
    job_panel(f, v, top, bottom);
    const int bx = kPanelWidth + 1, bw = width - bx, bh = bottom - top;
    if (bw < 10 || bh < 4) return;
    f.box(bx, top, bw, bh, " coverage, north up (f closes) ", Role::border);
    f.put_right(bx + bw - 2, top, ascii ? " N ^ " : " N ↑ ", Role::label);
    const int cols = bw - 2, rows = bh - 2;
    const JobMapView& m = v.map;
    if (!m.received) {
        f.put(bx + 2, top + 1, "asking sprayd for the job's map...", Role::dim, bx + bw - 1);
        return;
    }
    const double dot_m = draw_coverage(f, m, ascii, bx + 1, top + 1, cols, rows);
    if (dot_m <= 0.0) {
        f.put(bx + 2, top + 1,
              m.job_running ? "nothing sprayed yet" : "no job running (j starts one)", Role::dim,
              bx + bw - 1);
        return;
    }
    if (!m.job_running) f.put(bx + 2, top + 1, "last job; none running", Role::dim, bx + bw - 1);
    // The scale bar in the bottom border: a round length about a quarter of the width.
    const double cell_m = 2.0 * dot_m;  // a character is two dots across
    const double length_m = nice_length(cols / 4.0 * cell_m);
    const int chars = std::max(1, static_cast<int>(std::lround(length_m / cell_m)));
    const int sy = top + bh - 1;
    int sx = f.put(bx + 2, sy, " ", Role::label);
    f.set(sx, sy, U'├', Role::label);
    for (int i = 1; i < chars; ++i)
        f.set(sx + i, sy, U'─', Role::label);
    f.set(sx + chars, sy, U'┤', Role::label);
    f.put(sx + chars + 1, sy, length_m >= 1000 ? format(" %g km ", length_m / 1000)
                                                : format(" %g m ", length_m),
          Role::label);
}

}  // namespace sprayd::spraytop
