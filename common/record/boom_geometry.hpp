// The boom as the coverage sees it: the width of each section, left to right, and where the
// GNSS antenna sits relative to the boom's centre ([boom] in sprayd.toml, docs/RECORD.md).
#pragma once

#include <vector>

#include "record/geo.hpp"

namespace sprayd::record {

struct BoomGeometry {
    std::vector<double> section_widths_m{4.0, 4.0, 4.0, 4.0, 4.0, 4.0};  // section 1 leftmost
    double antenna_forward_m = 0.0;  // the antenna this far ahead of the boom (behind: negative)
    double antenna_right_m = 0.0;    // ... and this far right of the boom's centre

    double width_m() const;
    int sections() const { return static_cast<int>(section_widths_m.size()); }
    /// The left edge of section `i` (from 0) from the boom's centre, m, right positive; the
    /// right edge is left_edge_m(i + 1).
    double left_edge_m(int i) const;
};

/// The two ends of the stretch of boom from `from_m` to `to_m` (right of the centre), with the
/// antenna at `antenna` heading `heading_deg` (clockwise from north).
struct BoomLine {
    Xy left, right;
};
BoomLine boom_line(const BoomGeometry& g, Xy antenna, double heading_deg, double from_m,
                   double to_m);

}  // namespace sprayd::record
