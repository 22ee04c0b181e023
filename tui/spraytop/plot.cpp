#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace sprayd::spraytop {

namespace {

// Dot (dx, dy) of a braille cell, dx 0..1, dy 0..3 from the top (Unicode's dot numbering).
constexpr unsigned kDotBits[2][4] = {{0x01, 0x02, 0x04, 0x40}, {0x08, 0x10, 0x20, 0x80}};

class Dots {
  public:
    Dots(int cols, int rows)
        : cols_(cols), rows_(rows), bits_(static_cast<std::size_t>(cols * rows), 0u) {}
    void set(int x, int y) {
        if (x < 0 || y < 0 || x >= cols_ * 2 || y >= rows_ * 4) return;
        bits_[static_cast<std::size_t>((y / 4) * cols_ + x / 2)] |= kDotBits[x % 2][y % 4];
    }
    void column(int x, int y0, int y1, int every = 1) {
        if (y0 > y1) std::swap(y0, y1);
        for (int y = y0; y <= y1; ++y)
            if ((y - y0) % every == 0) set(x, y);
    }
    unsigned at(int col, int row) const {
        return bits_[static_cast<std::size_t>(row * cols_ + col)];
    }

  private:
    int cols_, rows_;
    std::vector<unsigned> bits_;
};

struct Bin {
    bool any = false;
    double low = 0, high = 0, last = 0, first = 0;  // pressure
    double setpoint = 0;
    double first_time = 0, last_time = 0;
};

}  // namespace

PlotScale choose_scale(const std::vector<PlotPoint>& points, const Units& units, int rows) {
    double highest = 0.0;
    for (const auto& p : points)
        highest = std::max({highest, p.pressure_bar, p.setpoint_bar});
    highest = units.pressure_from_bar(highest);
    const bool metric = units.system() == UnitSystem::metric;
    PlotScale scale;
    scale.step = metric ? 1.0 : 10.0;
    const double least = metric ? 2.0 : 30.0;
    scale.top = std::max(least, std::ceil(highest * 1.1 / scale.step) * scale.step);
    // At most one tick every second row, so the labels do not touch.
    while (scale.top / scale.step > std::max(rows / 2, 1)) {
        scale.step *= 2.0;
        scale.top = std::ceil(scale.top / scale.step) * scale.step;
    }
    return scale;
}

void draw_plot(Frame& frame, int x, int y, int cols, int rows, const std::vector<PlotPoint>& points,
               double t0, double t1, const PlotScale& scale, const Units& units, double spacing_s) {
    if (cols <= 0 || rows <= 0 || t1 <= t0) return;
    const int width = cols * 2, height = rows * 4;
    const double dt = (t1 - t0) / width;
    std::vector<Bin> bins(static_cast<std::size_t>(width));
    for (const auto& p : points) {
        const int i = static_cast<int>(std::floor((p.time_s - t0) / dt));
        if (i < 0 || i >= width) continue;
        auto& b = bins[static_cast<std::size_t>(i)];
        if (!b.any) {
            b = {true,           p.pressure_bar, p.pressure_bar, p.pressure_bar,
                 p.pressure_bar, p.setpoint_bar, p.time_s,       p.time_s};
        } else {
            b.low = std::min(b.low, p.pressure_bar);
            b.high = std::max(b.high, p.pressure_bar);
            b.last = p.pressure_bar;
            b.setpoint = p.setpoint_bar;
            b.last_time = p.time_s;
        }
    }
    // Bridge columns that fell between two samples; a longer silence (the daemon was away)
    // stays a gap.
    const double bridge_s = std::max({2.5, 3.0 * dt, 1.5 * spacing_s});
    std::optional<std::size_t> previous;
    for (std::size_t i = 0; i < bins.size(); ++i) {
        if (!bins[i].any) continue;
        if (previous && i - *previous > 1) {
            const Bin& a = bins[*previous];
            const Bin& b = bins[i];
            if (b.first_time - a.last_time <= bridge_s) {
                for (std::size_t k = *previous + 1; k < i; ++k) {
                    const double f =
                        static_cast<double>(k - *previous) / static_cast<double>(i - *previous);
                    const double v = a.last + (b.first - a.last) * f;
                    bins[k] = {true,        v,          v, v, v, f < 0.5 ? a.setpoint : b.setpoint,
                               a.last_time, a.last_time};
                }
            }
        }
        previous = i;
    }

    auto dot_y = [&](double bar) {
        const double v = units.pressure_from_bar(bar);
        const double f = 1.0 - v / scale.top;
        return std::clamp(static_cast<int>(std::lround(f * (height - 1))), 0, height - 1);
    };
    Dots pressure(cols, rows), setpoint(cols, rows);
    constexpr int kNone = -1;  // no point in the column before
    int last_pressure_y = kNone, last_setpoint_y = kNone;
    for (int i = 0; i < width; ++i) {
        const Bin& b = bins[static_cast<std::size_t>(i)];
        if (!b.any) {
            last_pressure_y = kNone;
            last_setpoint_y = kNone;
            continue;
        }
        int top = dot_y(b.high), bottom = dot_y(b.low);
        if (last_pressure_y != kNone) {
            top = std::min(top, last_pressure_y);
            bottom = std::max(bottom, last_pressure_y);
        }
        pressure.column(i, top, bottom);
        last_pressure_y = dot_y(b.last);

        const int s = dot_y(b.setpoint);
        if (last_setpoint_y != kNone && last_setpoint_y != s)
            setpoint.column(i, last_setpoint_y, s, 2);  // a step, dotted like the line
        else if (i % 2 == 0)
            setpoint.set(i, s);
        last_setpoint_y = s;
    }
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const unsigned p = pressure.at(c, r), s = setpoint.at(c, r);
            if ((p | s) == 0) continue;
            frame.set(x + c, y + r, static_cast<char32_t>(0x2800u + (p | s)),
                      p != 0 ? Role::pressure : Role::setpoint);
        }
}

}  // namespace sprayd::spraytop
