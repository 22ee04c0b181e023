// The simulated field track ([track] in a scenario): where the sprayer is along it, and the
// coverage of a field run on it against the geometry's areas.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "config/toml_reader.hpp"
#include "record/coverage.hpp"
#include "record/field_track.hpp"
#include "sim/scenario.hpp"

using namespace sprayd;
using namespace sprayd::record;

namespace {
FieldTrack track(double heading_deg, bool right) {
    FieldTrack t;
    t.heading_deg = heading_deg;
    t.first_turn_right = right;
    t.row_length_m = 150.0;
    t.rows = 5;
    t.row_spacing_m = 24.0;
    return t;
}

// Drives the whole track in `step_m` steps with every section open.
Coverage drive(const FieldTrack& t, double step_m, bool spray_turns) {
    Coverage c(BoomGeometry{});
    for (double d = 0.0;; d += step_m) {
        const TrackPoint p = track_point(t, d);
        c.move_to(p.pose, spray_turns || !p.in_turn ? 0x3Fu : 0u);
        if (p.finished) break;
    }
    return c;
}
}  // namespace

TEST(FieldTrack, RowsAndTurnsWhereTheGeometryPutsThem) {
    const FieldTrack t = track(0.0, true);
    const TrackPoint a = track_point(t, 0.0);
    EXPECT_NEAR(a.pose.at.x_m, 0.0, 1e-9);
    EXPECT_NEAR(a.pose.heading_deg, 0.0, 1e-9);
    const TrackPoint end0 = track_point(t, 150.0);
    EXPECT_NEAR(end0.pose.at.y_m, 150.0, 1e-9);
    EXPECT_FALSE(end0.in_turn);
    // Half way round the first turn: 12 m beyond the row's end, heading east (right).
    const TrackPoint mid = track_point(t, 150.0 + t.turn_length_m() / 2);
    EXPECT_TRUE(mid.in_turn);
    EXPECT_NEAR(mid.pose.at.x_m, 12.0, 1e-9);
    EXPECT_NEAR(mid.pose.at.y_m, 162.0, 1e-9);
    EXPECT_NEAR(mid.pose.heading_deg, 90.0, 1e-9);
    // The second row comes back south, 24 m east.
    const TrackPoint row1 = track_point(t, 150.0 + t.turn_length_m() + 50.0);
    EXPECT_EQ(row1.row, 1);
    EXPECT_NEAR(row1.pose.at.x_m, 24.0, 1e-9);
    EXPECT_NEAR(row1.pose.at.y_m, 100.0, 1e-9);
    EXPECT_NEAR(row1.pose.heading_deg, 180.0, 1e-9);
    // Past the end it stays at the end of the last row (the fifth goes north again).
    const TrackPoint last = track_point(t, t.length_m() + 100.0);
    EXPECT_TRUE(last.finished);
    EXPECT_NEAR(last.pose.at.x_m, 96.0, 1e-9);
    EXPECT_NEAR(last.pose.at.y_m, 150.0, 1e-9);
    // Turning left first, the rows go west.
    EXPECT_NEAR(track_point(track(0.0, false), 150.0 + t.turn_length_m()).pose.at.x_m, -24.0, 1e-9);
}

TEST(FieldTrack, FieldRunCoversTheRowsAndTurnsOfTheGeometry) {
    // Rows one boom apart: no overlap on the rows; each turn of radius w/2 pivots the boom about
    // its inner end and sweeps a half disc of radius w beyond the headland.
    for (const auto& [heading, right] : {std::pair{0.0, true}, std::pair{37.0, false}}) {
        const FieldTrack t = track(heading, right);
        const double rows_m2 = 5 * 150.0 * 24.0;
        const double turns_m2 = 4 * std::numbers::pi / 2 * 24.0 * 24.0;
        const Coverage sprayed = drive(t, 0.5, true);
        EXPECT_NEAR(sprayed.sprayed_m2(), rows_m2 + turns_m2, (rows_m2 + turns_m2) * 1e-3);
        EXPECT_LT(sprayed.overlap_m2(), 1.0);
        EXPECT_EQ(sprayed.geometry_faults(), 0u);
        const Coverage rows_only = drive(t, 0.5, false);
        EXPECT_NEAR(rows_only.sprayed_m2(), rows_m2, rows_m2 * 1e-3);
        // The sections open and close at the first pose on or off a row: each row's ends are
        // ragged by up to one 0.5 m step of the boom's 24 m.
        EXPECT_LT(rows_only.gaps_m2(), 5 * 2 * 0.5 * 24.0);
    }
}

TEST(FieldTrack, RowsCloserThanTheBoomOverlapAtEveryHeading) {
    // Rows 22 m apart with the 24 m boom, every heading from 0 to 180 degrees in 7 degree steps.
    // Each pair of neighbouring rows shares a strip of 2 m x 150 m. Each turn, of radius 11 m,
    // pivots the boom about a point 1 m in from its inner end: a half disc of 23 m beyond the
    // headland, and one of 1 m inside the rows' shared strip. The turns at one headland are 44 m
    // apart: two half discs of 23 m overlap by half a lens, 2 r^2 acos(d / 2r) - d/2 sqrt(4 r^2 - d^2)
    // over 2, and there are two such pairs in 4 turns. The turns' chords of 2.6 degrees lose
    // 3.4e-4 of their area.
    const double r = 23.0, d = 44.0;
    const double half_lens_m2 = (2 * r * r * std::acos(d / (2 * r)) - d / 2 * std::sqrt(4 * r * r - d * d)) / 2;
    const double rows_twice_m2 = 4 * 2.0 * 150.0;
    const double overlap_m2 = rows_twice_m2 + 2 * half_lens_m2;
    const double sprayed_m2 =
        5 * 150.0 * 24.0 - rows_twice_m2 + 4 * std::numbers::pi / 2 * r * r - 2 * half_lens_m2;
    for (double heading = 0.0; heading <= 180.0; heading += 7.0) {
        FieldTrack t = track(heading, true);
        t.row_spacing_m = 22.0;
        const Coverage c = drive(t, 0.5, true);
        EXPECT_NEAR(c.sprayed_m2(), sprayed_m2, sprayed_m2 * 1e-3) << heading << " deg";
        EXPECT_NEAR(c.overlap_m2(), overlap_m2, overlap_m2 * 1e-3) << heading << " deg";
        EXPECT_EQ(c.geometry_faults(), 0u) << heading << " deg";
    }
}

TEST(FieldTrack, ShippedScenarioHasATrackAndAFixLoss) {
    const auto sc = sim::load_scenario(SPRAYD_SOURCE_DIR "/etc/scenarios/field-track.toml",
                                       model::PlantParams{}, 6);
    ASSERT_TRUE(sc.track.has_value());
    EXPECT_EQ(sc.track->rows, 8);
    EXPECT_TRUE(sc.fault_active(sim::FaultKind::gps_lost, 265.0));
    EXPECT_FALSE(sc.fault_active(sim::FaultKind::gps_lost, 275.0));
}

TEST(FieldTrack, ReadFromTheScenario) {
    const auto sc = sim::parse_scenario(R"(
[track]
start_lat_deg = 51.98
start_lon_deg = 5.66
heading_deg = 90
row_length_m = 300
rows = 12
row_spacing_m = 24
first_turn = "left"
)",
                                        model::PlantParams{});
    ASSERT_TRUE(sc.track.has_value());
    EXPECT_EQ(sc.track->rows, 12);
    EXPECT_FALSE(sc.track->first_turn_right);
    EXPECT_NEAR(sc.track->start.lon_deg, 5.66, 1e-12);
    EXPECT_FALSE(sim::parse_scenario("name = \"x\"\n", model::PlantParams{}).track.has_value());
    try {
        (void)sim::parse_scenario("[track]\nrows = 0\nrow_lenght_m = 3\n", model::PlantParams{});
        FAIL() << "a wrong [track] was taken";
    } catch (const config::ConfigError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("track.rows"), std::string::npos) << what;
        EXPECT_NE(what.find("track.row_lenght_m"), std::string::npos) << what;
    }
}
