// The simulated sprayer's way over a field ([track] in a scenario, docs/SCENARIOS.md): parallel
// rows of one length, joined at the headlands by half-circle turns of half the row spacing, so
// that the next row lies one spacing over. Where the sprayer is after a distance driven is a
// pure function of it; the speed profile says how the distance grows.
#pragma once

#include "record/coverage.hpp"
#include "record/geo.hpp"

namespace sprayd::record {

struct FieldTrack {
    LatLon start{52.0, 5.0};   // where the first row begins
    double heading_deg = 0.0;  // of the first row, clockwise from north
    double row_length_m = 200.0;
    int rows = 6;
    double row_spacing_m = 24.0;  // between neighbouring rows: the boom's width for no overlap
    bool first_turn_right = true;

    /// The turns' radius (half the spacing) and length.
    double turn_radius_m() const { return 0.5 * row_spacing_m; }
    double turn_length_m() const;
    /// The whole way: every row and the turns between them.
    double length_m() const;
};

struct TrackPoint {
    Pose pose;              // in the plane whose origin is `start`
    bool in_turn = false;   // on a headland turn
    int row = 0;            // the row (from 0) being driven or just left
    bool finished = false;  // past the end of the last row: it stays there
};

/// Where the antenna is after `distance_m` along the track.
TrackPoint track_point(const FieldTrack& t, double distance_m);

}  // namespace sprayd::record
