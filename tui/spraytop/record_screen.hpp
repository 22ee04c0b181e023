// spraytop's field view (key f): the running job's panel (name, field, crop, operator,
// products and doses, area, overlap, gaps, volume, the fix) and a braille map of its coverage
// so far, north up, scaled to the window, with the sprayer's position and heading and a scale
// bar. Pure: drawn into a Frame from the record's view alone.
#pragma once

#include "frame.hpp"
#include "record_model.hpp"

namespace sprayd::spraytop {

/// Draws the view in rows `top` to `bottom` (exclusive) across the whole frame.
void field_view(Frame& f, const RecordView& view, bool ascii, int top, int bottom);

/// The map alone into the cells (x, y) .. (x + cols, y + rows): sprayed ground as braille dots
/// (`*` with `ascii`), the position as an arrow; returns the ground size of a dot, m (0 when
/// there is nothing to draw).
double draw_coverage(Frame& f, const JobMapView& map, bool ascii, int x, int y, int cols,
                     int rows);

}  // namespace sprayd::spraytop
