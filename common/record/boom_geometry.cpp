#include "record/boom_geometry.hpp"

#include <numeric>

namespace sprayd::record {

double BoomGeometry::width_m() const {
    return std::accumulate(section_widths_m.begin(), section_widths_m.end(), 0.0);
}

double BoomGeometry::left_edge_m(int i) const {
    double x = -0.5 * width_m();
    for (int k = 0; k < i && k < sections(); ++k)
        x += section_widths_m[static_cast<std::size_t>(k)];
    return x;
}

BoomLine boom_line(const BoomGeometry& g, Xy antenna, double heading_deg, double from_m,
                   double to_m) {
    const Xy ahead = heading_unit(heading_deg);
    const Xy right{ahead.y_m, -ahead.x_m};
    // The boom's centre: back from the antenna by its forward offset, left by its sideways one.
    const Xy centre{antenna.x_m - g.antenna_forward_m * ahead.x_m - g.antenna_right_m * right.x_m,
                    antenna.y_m - g.antenna_forward_m * ahead.y_m - g.antenna_right_m * right.y_m};
    return {{centre.x_m + from_m * right.x_m, centre.y_m + from_m * right.y_m},
            {centre.x_m + to_m * right.x_m, centre.y_m + to_m * right.y_m}};
}

}  // namespace sprayd::record
