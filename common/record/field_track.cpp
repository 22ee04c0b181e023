#include "record/field_track.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sprayd::record {

namespace {
double heading_of(double east, double north) {
    const double deg = std::atan2(east, north) * 180.0 / std::numbers::pi;
    return deg < 0.0 ? deg + 360.0 : deg;
}
}  // namespace

double FieldTrack::turn_length_m() const {
    return std::numbers::pi * turn_radius_m();
}

double FieldTrack::length_m() const {
    return rows * row_length_m + std::max(0, rows - 1) * turn_length_m();
}

TrackPoint track_point(const FieldTrack& t, double distance_m) {
    TrackPoint out;
    const double L = t.row_length_m, s = t.row_spacing_m, r = t.turn_radius_m();
    const double leg = L + t.turn_length_m();  // a row and the turn after it
    double d = std::clamp(distance_m, 0.0, t.length_m());
    out.finished = distance_m >= t.length_m();
    int k = static_cast<int>(std::floor(d / leg));
    if (k >= t.rows) k = t.rows - 1;  // the end of the last row
    double along = d - k * leg;
    out.row = k;
    const bool forward = k % 2 == 0;
    // (u, v): u along the first row, v towards the side the rows go on to.
    double u = 0, v = 0, du = 0, dv = 0;
    if (along <= L || k == t.rows - 1) {
        along = std::min(along, L);
        u = forward ? along : L - along;
        v = k * s;
        du = forward ? 1.0 : -1.0;
    } else {
        out.in_turn = true;
        const double phi = (along - L) / r;
        const double cv = (k + 0.5) * s;
        if (forward) {
            u = L + r * std::sin(phi);
            du = std::cos(phi);
        } else {
            u = -r * std::sin(phi);
            du = -std::cos(phi);
        }
        v = cv - r * std::cos(phi);
        dv = std::sin(phi);
    }
    const Xy ahead = heading_unit(t.heading_deg);
    const double side = t.first_turn_right ? 1.0 : -1.0;
    const Xy over{side * ahead.y_m, -side * ahead.x_m};
    out.pose.at = {u * ahead.x_m + v * over.x_m, u * ahead.y_m + v * over.y_m};
    out.pose.heading_deg =
        heading_of(du * ahead.x_m + dv * over.x_m, du * ahead.y_m + dv * over.y_m);
    return out;
}

}  // namespace sprayd::record
