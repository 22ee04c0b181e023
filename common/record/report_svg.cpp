#include "record/report_svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

namespace sprayd::record {

namespace {
// printf into `out`.
__attribute__((format(printf, 2, 3))) void put(std::string& out, const char* fmt, ...) {
    va_list ap, again;
    va_start(ap, fmt);
    va_copy(again, ap);
    char buf[512];
    const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n > 0 && static_cast<std::size_t>(n) < sizeof buf) {
        out.append(buf, static_cast<std::size_t>(n));
    } else if (n > 0) {
        const std::size_t at = out.size();
        out.resize(at + static_cast<std::size_t>(n) + 1);
        std::vsnprintf(out.data() + at, static_cast<std::size_t>(n) + 1, fmt, again);
        out.resize(at + static_cast<std::size_t>(n));
    }
    va_end(again);
}

struct Box {
    double x0 = std::numeric_limits<double>::max(), y0 = x0;
    double x1 = std::numeric_limits<double>::lowest(), y1 = x1;
    void add(const Xy& p) {
        x0 = std::min(x0, p.x_m);
        y0 = std::min(y0, p.y_m);
        x1 = std::max(x1, p.x_m);
        y1 = std::max(y1, p.y_m);
    }
};

// The rings of each class as one path (y negated: SVG's y grows downwards, north is up).
void class_paths(std::string& out, const AsApplied& map, const std::vector<RateClass>& classes,
                 double stroke_m, int decimals) {
    std::vector<std::string> d(classes.size());
    for (const auto& s : map.strips) {
        std::string& p = d[class_of(classes, s.applied_rate_lha)];
        for (const Ring& r : s.rings) {
            for (std::size_t i = 0; i < r.size(); ++i)
                put(p, "%c%.*f %.*f", i == 0 ? 'M' : 'L', decimals, r[i].x_m, decimals,
                    -r[i].y_m);
            p += 'Z';
        }
    }
    for (std::size_t c = 0; c < classes.size(); ++c) {
        if (d[c].empty()) continue;
        put(out, "<path fill=\"%s\" stroke=\"%s\" stroke-width=\"%.3g\" d=\"", classes[c].colour.c_str(),
            classes[c].colour.c_str(), stroke_m);
        out += d[c];
        out += "\"/>\n";
    }
}

// The scale bar (four black and white parts) from (x, y), `len_m` long, and a north arrow
// at (nx, y).
void scale_and_north(std::string& out, double x, double y, double len_m, double nx, double h) {
    const double part = len_m / 4.0, t = h * 0.18, font = h * 0.3;
    for (int i = 0; i < 4; ++i)
        put(out,
            "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\" "
            "stroke=\"#000\" stroke-width=\"%.3g\"/>\n",
            x + part * i, y, part, t, i % 2 == 0 ? "#000" : "#fff", t * 0.08);
    put(out,
        "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.3g\" text-anchor=\"start\">0</text>\n"
        "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.3g\" text-anchor=\"middle\">%g m</text>\n",
        x, y + t + font * 1.1, font, x + len_m, y + t + font * 1.1, font, len_m);
    // North: an arrow pointing up, N above it.
    const double ah = h * 0.55, aw = ah * 0.45;
    put(out,
        "<polygon points=\"%.2f,%.2f %.2f,%.2f %.2f,%.2f %.2f,%.2f\" fill=\"#000\"/>\n"
        "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.3g\" text-anchor=\"middle\" "
        "font-weight=\"bold\">N</text>\n",
        nx, y - ah * 0.55, nx + aw / 2, y + ah * 0.45, nx, y + ah * 0.25, nx - aw / 2,
        y + ah * 0.45, nx, y - ah * 0.6, font);
}
}  // namespace

double scale_bar_m(double extent_m) {
    const double want = std::max(extent_m / 5.0, 1e-3);
    const double base = std::pow(10.0, std::floor(std::log10(want)));
    double len = base;
    for (const double m : {1.0, 2.0, 5.0})
        if (base * m <= want) len = base * m;
    return len;
}

std::string coverage_map_svg(const AsApplied& map, const std::vector<RateClass>& classes) {
    Box b;
    for (const auto& s : map.strips)
        for (const Ring& r : s.rings)
            for (const Xy& p : r)
                b.add(p);
    if (map.strips.empty() || classes.empty() || b.x1 < b.x0) return "";
    const double h = b.y1 - b.y0, e = std::max({b.x1 - b.x0, h, 1.0});
    const double pad = 0.03 * e, band = 0.08 * e;
    // At least 3 wide for 4 high, the strips in the middle: room for the scale bar.
    const double view_w = std::max(b.x1 - b.x0 + 2 * pad, 0.75 * (h + 2 * pad));
    const double left = (b.x0 + b.x1) / 2 - view_w / 2;
    std::string out;
    out.reserve(map.strips.size() * 120);
    put(out,
        "<svg class=\"map\" viewBox=\"%.2f %.2f %.2f %.2f\" "
        "preserveAspectRatio=\"xMidYMid meet\" role=\"img\" font-family=\"sans-serif\">\n"
        "<title>Coverage map, north up, coloured by applied rate</title>\n",
        left, -(b.y1 + pad), view_w, h + 2 * pad + band);
    class_paths(out, map, classes, e / 1500.0, e < 300.0 ? 2 : 1);
    scale_and_north(out, left + pad, -b.y0 + pad + band * 0.3, scale_bar_m(view_w - 2 * pad),
                    left + view_w - pad - band * 0.2, band);
    out += "</svg>\n";
    return out;
}

std::string legend_svg(const std::vector<RateClass>& classes) {
    std::string out;
    const double row = 22.0;
    put(out,
        "<svg class=\"legend\" viewBox=\"0 0 190 %.0f\" "
        "width=\"190\" height=\"%.0f\" font-family=\"sans-serif\" font-size=\"13\">\n",
        row * static_cast<double>(classes.size()) + 4, row * static_cast<double>(classes.size()) + 4);
    for (std::size_t i = 0; i < classes.size(); ++i) {
        const auto& c = classes[classes.size() - 1 - i];  // the highest rate on top
        const double y = row * static_cast<double>(i) + 2;
        put(out,
            "<rect x=\"2\" y=\"%.0f\" width=\"30\" height=\"16\" fill=\"%s\" stroke=\"#333\" "
            "stroke-width=\"0.5\"/>",
            y, c.colour.c_str());
        if (c.open_above && c.open_below)
            put(out, "<text x=\"40\" y=\"%.0f\">%g &#8211; %g L/ha and beyond</text>\n", y + 13,
                c.from_lha, c.to_lha);
        else if (c.open_above)  // the rates beyond the classes are in the end ones
            put(out, "<text x=\"40\" y=\"%.0f\">%g L/ha and more</text>\n", y + 13, c.from_lha);
        else if (c.open_below)
            put(out, "<text x=\"40\" y=\"%.0f\">below %g L/ha</text>\n", y + 13, c.to_lha);
        else
            put(out, "<text x=\"40\" y=\"%.0f\">%g &#8211; %g L/ha</text>\n", y + 13, c.from_lha,
                c.to_lha);
    }
    out += "</svg>\n";
    return out;
}

std::string histogram_svg(const Histogram& h) {
    const double x0 = 56, x1 = 616, y0 = 16, y1 = 196;
    const std::size_t n = h.share.size();
    double top = 0.0;
    for (const double s : h.share)
        top = std::max(top, s * 100.0);
    const double tick = top <= 10 ? 2 : top <= 25 ? 5 : top <= 50 ? 10 : 20;
    top = std::max(tick, std::ceil(top / tick) * tick);
    std::string out;
    put(out,
        "<svg class=\"histogram\" viewBox=\"0 0 640 250\" "
        "font-family=\"sans-serif\" font-size=\"12\" role=\"img\">\n"
        "<title>Rate error: share of the area by (applied - target) / target</title>\n");
    for (double v = 0; v <= top + 1e-9; v += tick) {
        const double y = y1 - (y1 - y0) * v / top;
        put(out,
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
            x0, y, x1, y, x0 - 6, y + 4, v);
    }
    const double bw = n == 0 ? 0.0 : (x1 - x0) / static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double bh = (y1 - y0) * h.share[i] * 100.0 / top;
        put(out,
            "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"#6b7b8c\" "
            "stroke=\"#fff\" stroke-width=\"1\"/>\n",
            x0 + bw * static_cast<double>(i), y1 - bh, bw, bh);
    }
    // Labels at round errors: every bin, or every 2nd, 5th or 10th, at most 9 of them.
    std::size_t every = 1;
    for (const std::size_t k : {1UL, 2UL, 5UL, 10UL})
        if ((every = k) * 8 >= n) break;
    for (std::size_t i = 0; i <= n; ++i) {
        const double edge = h.from_pct + h.bin_pct * static_cast<double>(i);
        const double in_labels = std::remainder(edge, h.bin_pct * static_cast<double>(every));
        if (std::abs(in_labels) > 1e-6 * h.bin_pct) continue;
        const double x = x0 + bw * static_cast<double>(i);
        char label[32];
        std::snprintf(label, sizeof label, std::abs(edge) < 1e-9 ? "0" : "%+g", edge);
        put(out,
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#333\"/>"
            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
            x, y1, x, y1 + 5, x, y1 + 18, label);
    }
    if (n > 0) {
        const double zx = x0 + (0.0 - h.from_pct) / h.bin_pct * bw;
        put(out,
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#c0392b\" "
            "stroke-width=\"1.5\" stroke-dasharray=\"4 3\"/>\n",
            zx, y0, zx, y1);
    }
    put(out,
        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#333\"/>\n"
        "<text x=\"%.1f\" y=\"240\" text-anchor=\"middle\">rate error, %% of target (end bins: "
        "beyond)</text>\n"
        "<text x=\"14\" y=\"%.1f\" text-anchor=\"middle\" transform=\"rotate(-90 14 %.1f)\">"
        "share of area, %%</text>\n",
        x0, y1, x1, y1, (x0 + x1) / 2, (y0 + y1) / 2, (y0 + y1) / 2);
    out += "</svg>\n";
    return out;
}

}  // namespace sprayd::record
