// The pressure and set-point trace in braille cells, the way htop and btop draw: each cell holds
// 2 x 4 dots, so a 40-column plot has 80 points across. Pressure is a solid line, the set-point
// a dotted one, so they stay apart without colour.
#pragma once

#include <vector>

#include "frame.hpp"
#include "model.hpp"
#include "units.hpp"

namespace sprayd::spraytop {

/// The vertical scale in the units shown: from 0 to `top`, a tick every `step`.
struct PlotScale {
    double top = 4.0;
    double step = 1.0;
};

/// A scale from 0 that holds every point with some headroom, in whole steps so that it does
/// not jump with every ripple.
PlotScale choose_scale(const std::vector<PlotPoint>& points, const Units& units, int rows);

/// Draws the points between times t0 and t1 into the cells (x, y) .. (x + cols, y + rows).
/// Points up to `spacing_s` apart are joined; a longer silence is a gap.
void draw_plot(Frame& frame, int x, int y, int cols, int rows, const std::vector<PlotPoint>& points,
               double t0, double t1, const PlotScale& scale, const Units& units,
               double spacing_s = 0.0);

}  // namespace sprayd::spraytop
