// The coverage geometry (common/record): the projection against the ellipsoid's figures, and
// areas sprayed, sprayed twice and skipped on passes whose areas the geometry gives.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "record/coverage.hpp"
#include "record/geo.hpp"

using namespace sprayd::record;

namespace {
constexpr std::uint32_t kAll = 0x3F;  // six sections

// Drives the antenna from (x, y0) to (x, y1) in 0.5 m steps, heading north or south.
void pass(Coverage& c, double x, double y0, double y1, std::uint32_t sections = kAll) {
    const double heading = y1 > y0 ? 0.0 : 180.0;
    const int steps = static_cast<int>(std::lround(std::abs(y1 - y0) / 0.5));
    c.lift();
    for (int k = 0; k <= steps; ++k)
        c.move_to({{x, y0 + (y1 - y0) * k / steps}, heading}, sections);
}

// A half circle of radius r about (cx, 0), clockwise from (cx, r) heading east, in 1 deg steps.
void half_turn(Coverage& c, double cx, double r) {
    for (int k = 0; k <= 180; ++k) {
        const double a = k * std::numbers::pi / 180.0;  // from north, clockwise
        c.move_to({{cx + r * std::sin(a), r * std::cos(a)}, 90.0 + k}, kAll);
    }
}
}  // namespace

TEST(Projection, MatchesTheEllipsoidsDegreeLengthsAt45Degrees) {
    // WGS84 at 45 deg: 1 deg of latitude is 111 132 m, 1 deg of longitude 78 847 m.
    const LocalProjection p({45.0, 7.0});
    const Xy north = p.to_local({45.01, 7.0});
    const Xy east = p.to_local({45.0, 7.01});
    EXPECT_NEAR(north.y_m, 1111.32, 1111.32 * 1e-3);
    EXPECT_NEAR(east.x_m, 788.47, 788.47 * 1e-3);
    const LatLon back = p.to_geo(p.to_local({45.003, 7.004}));
    EXPECT_NEAR(back.lat_deg, 45.003, 1e-12);
    EXPECT_NEAR(back.lon_deg, 7.004, 1e-12);
}

TEST(BoomLine, AntennaAheadAndRightOfTheBoom) {
    BoomGeometry g;  // 6 x 4 m
    g.antenna_forward_m = 3.0;
    g.antenna_right_m = 1.0;
    const BoomLine north = boom_line(g, {0, 0}, 0.0, -12.0, 12.0);
    EXPECT_NEAR(north.left.x_m, -13.0, 1e-9);
    EXPECT_NEAR(north.left.y_m, -3.0, 1e-9);
    EXPECT_NEAR(north.right.x_m, 11.0, 1e-9);
    const BoomLine east = boom_line(g, {0, 0}, 90.0, -12.0, 12.0);
    EXPECT_NEAR(east.left.x_m, -3.0, 1e-9);
    EXPECT_NEAR(east.left.y_m, 13.0, 1e-9);  // heading east, left is north
    EXPECT_NEAR(g.left_edge_m(2), -4.0, 1e-12);
    EXPECT_NEAR(g.width_m(), 24.0, 1e-12);
}

TEST(Coverage, StraightPassIsWidthTimesLength) {
    Coverage c(BoomGeometry{});
    pass(c, 0, 0, 100);
    EXPECT_NEAR(c.sprayed_m2(), 2400.0, 1e-6);
    EXPECT_NEAR(c.overlap_m2(), 0.0, 1e-6);
    EXPECT_NEAR(c.gaps_m2(), 0.0, 1e-6);
}

TEST(Coverage, ClosedSectionsSprayNothing) {
    Coverage c(BoomGeometry{});
    pass(c, 0, 0, 100, 0b000111);   // the left half
    pass(c, 50, 0, 100, 0b100001);  // the two outer sections
    EXPECT_NEAR(c.sprayed_m2(), 1200.0 + 800.0, 1e-6);
    // The field reaches from the first pass's left edge (-12 m) to the second's right (62 m):
    // 7400 m^2, of which 2000 are sprayed.
    EXPECT_NEAR(c.gaps_m2(), 5400.0, 1e-3);
}

TEST(Coverage, AdjacentPassesThereAndBackDoNotOverlap) {
    Coverage c(BoomGeometry{});
    pass(c, 0, 0, 100);
    pass(c, 24, 100, 0);
    pass(c, 48, 0, 100);
    EXPECT_NEAR(c.sprayed_m2(), 7200.0, 1e-6);
    EXPECT_NEAR(c.overlap_m2(), 0.0, 1e-3);
    EXPECT_NEAR(c.gaps_m2(), 0.0, 1e-3);
}

TEST(Coverage, PassesCloserThanTheBoomOverlap) {
    Coverage c(BoomGeometry{});
    pass(c, 0, 0, 100);
    pass(c, 20, 100, 0);  // 4 m overlap
    EXPECT_NEAR(c.sprayed_m2(), 4400.0, 1e-6);
    EXPECT_NEAR(c.overlap_m2(), 400.0, 1e-6);
    EXPECT_NEAR(c.swept_m2(), 4800.0, 1e-6);
    EXPECT_NEAR(c.gaps_m2(), 0.0, 1e-3);
}

TEST(Coverage, ThreeTimesOverOneLineIsSprayedOnceAndOverlappedOnce) {
    Coverage c(BoomGeometry{});
    for (int k = 0; k < 3; ++k)
        pass(c, 0, 0, 100);
    EXPECT_NEAR(c.sprayed_m2(), 2400.0, 1e-6);
    EXPECT_NEAR(c.overlap_m2(), 2400.0, 1e-6);
    EXPECT_NEAR(c.swept_m2(), 7200.0, 1e-6);
}

TEST(Coverage, PassesFartherApartThanTheBoomLeaveAGap) {
    Coverage c(BoomGeometry{});
    pass(c, 0, 0, 100);
    pass(c, 28, 100, 0);  // 4 m skipped
    EXPECT_NEAR(c.sprayed_m2(), 4800.0, 1e-6);
    EXPECT_NEAR(c.overlap_m2(), 0.0, 1e-6);
    EXPECT_NEAR(c.gaps_m2(), 400.0, 1e-3);
}

TEST(Coverage, AntennaOffsetSidewaysMovesTheStripWithTheHeading) {
    // The antenna 1 m right of the boom's centre: going north the boom is 1 m west of it,
    // coming back south 1 m east. Antenna lines 24 m apart leave 2 m unsprayed.
    BoomGeometry g;
    g.antenna_right_m = 1.0;
    Coverage c(g);
    pass(c, 0, 0, 100);
    pass(c, 24, 100, 0);
    EXPECT_NEAR(c.sprayed_m2(), 4800.0, 1e-6);
    EXPECT_NEAR(c.gaps_m2(), 200.0, 1e-3);
}

TEST(Coverage, HalfTurnIsHalfAnAnnulus) {
    // Radius 20 m, boom 24 m: the ground between 8 and 32 m from the centre, a half annulus,
    // pi/2 (32^2 - 8^2) = pi r w. Chords of 1 deg lose 1 - cos(0.5 deg), 4e-5.
    Coverage c(BoomGeometry{});
    half_turn(c, 0.0, 20.0);
    const double expected = std::numbers::pi * 20.0 * 24.0;
    EXPECT_NEAR(c.sprayed_m2(), expected, expected * 1e-4);
    EXPECT_NEAR(c.overlap_m2(), 0.0, 1e-3);
}

TEST(Coverage, PivotTurnSweepsTwoHalfDiscs) {
    // Radius 4 m, boom 24 m: the inner end, 8 m on the far side of the centre, goes backwards.
    // Each point is covered once: a half disc of 16 m and one of 8 m.
    Coverage c(BoomGeometry{});
    half_turn(c, 0.0, 4.0);
    const double expected = std::numbers::pi / 2.0 * (16.0 * 16.0 + 8.0 * 8.0);
    EXPECT_NEAR(c.sprayed_m2(), expected, expected * 1e-3);
    EXPECT_LT(c.overlap_m2(), expected * 1e-3);
    EXPECT_EQ(c.geometry_faults(), 0u);
}

TEST(Coverage, NothingIsSweptAcrossALift) {
    Coverage c(BoomGeometry{});
    c.move_to({{0, 0}, 0.0}, kAll);
    c.move_to({{0, 10}, 0.0}, kAll);
    c.lift();  // the fix lost from 10 m to 50 m
    c.move_to({{0, 50}, 0.0}, kAll);
    c.move_to({{0, 60}, 0.0}, kAll);
    EXPECT_NEAR(c.sprayed_m2(), 480.0, 1e-6);
    EXPECT_NEAR(c.gaps_m2(), 960.0, 1e-3);  // the 40 m between is inside the field
}

TEST(Coverage, SweptSectionsTileTheBoom) {
    const BoomGeometry g;
    const Pose a{{0, 0}, 0.0}, b{{3, 10}, 10.0};
    double sections_m2 = 0.0;
    for (int s = 0; s < g.sections(); ++s)
        for (const Ring& r : sweep_section(g, a, b, s))
            sections_m2 += ring_area_m2(r);
    double boom_m2 = 0.0;
    for (const Ring& r : sweep(g, a, b, -12.0, 12.0))
        boom_m2 += ring_area_m2(r);
    EXPECT_GT(boom_m2, 200.0);
    EXPECT_NEAR(sections_m2, boom_m2, 1e-6);
}

// Passes that run neither north-south nor east-west: Boost.Geometry's corners a rounding error
// off the strips' shared edges once lost up to a third of the ground sprayed twice (docs/RECORD.md,
// "Accuracy"). Every heading from 0 to 180 degrees in 7 degree steps, the passes 22 m apart with
// the 24 m boom: 6800 m^2 sprayed, 400 m^2 (two strips of 2 m x 100 m) twice. Optionally the
// second pass loses its fix for 10 m: its 20 m not covered by the others (10 x 20 m) is a gap
// and each overlap strip is 10 m shorter.
namespace {
struct Areas {
    double sprayed_m2, overlap_m2, gaps_m2;
    std::uint64_t faults;
};

Areas three_passes(double deg, bool gap_in_second) {
    const double th = deg * std::numbers::pi / 180.0;
    const auto turned = [&](double x, double y) {
        return Xy{x * std::cos(th) + y * std::sin(th), -x * std::sin(th) + y * std::cos(th)};
    };
    Coverage c(BoomGeometry{});
    const auto drive = [&](double x, double y0, double y1, bool gap) {
        const double heading = (y1 > y0 ? 0.0 : 180.0) + deg;
        c.lift();
        for (int k = 0; k <= 200; ++k) {
            const double y = y0 + (y1 - y0) * k / 200;
            if (gap && y < 60.0 && y > 50.0) {
                c.lift();  // the fix lost from 60 m to 50 m
                continue;
            }
            c.move_to({turned(x, y), heading}, kAll);
        }
    };
    drive(0, 0, 100, false);
    drive(22, 100, 0, gap_in_second);
    drive(44, 0, 100, false);
    return {c.sprayed_m2(), c.overlap_m2(), c.gaps_m2(), c.geometry_faults()};
}

// A circle of radius `r_m` about the origin driven clockwise from `start_deg` through
// `sweep_deg`, in steps of `step_deg`.
void circle(Coverage& c, double r_m, double start_deg, double sweep_deg, double step_deg) {
    c.lift();
    const int steps = static_cast<int>(std::lround(sweep_deg / step_deg));
    for (int k = 0; k <= steps; ++k) {
        const double a_deg = start_deg + sweep_deg * k / steps;
        const double a = a_deg * std::numbers::pi / 180.0;
        c.move_to({{r_m * std::sin(a), r_m * std::cos(a)}, a_deg + 90.0}, kAll);
    }
}
}  // namespace

TEST(Coverage, ThreeObliquePassesKeepTheirOverlapAtEveryHeading) {
    for (double deg = 0.0; deg <= 180.0; deg += 7.0) {
        const Areas a = three_passes(deg, false);
        EXPECT_NEAR(a.sprayed_m2, 6800.0, 6800.0 * 1e-4) << deg << " deg";
        EXPECT_NEAR(a.overlap_m2, 400.0, 400.0 * 1e-4) << deg << " deg";
        EXPECT_NEAR(a.gaps_m2, 0.0, 0.1) << deg << " deg";
        EXPECT_EQ(a.faults, 0u) << deg << " deg";
    }
}

TEST(Coverage, AGapInAnObliquePassIsAGapAtEveryHeading) {
    for (double deg = 0.0; deg <= 180.0; deg += 7.0) {
        const Areas a = three_passes(deg, true);
        EXPECT_NEAR(a.sprayed_m2, 6600.0, 6600.0 * 1e-4) << deg << " deg";
        EXPECT_NEAR(a.overlap_m2, 360.0, 360.0 * 1e-4) << deg << " deg";
        EXPECT_NEAR(a.gaps_m2, 200.0, 200.0 * 1e-3) << deg << " deg";
        EXPECT_EQ(a.faults, 0u) << deg << " deg";
    }
}

TEST(Coverage, TwoLapsOfACircleOverlapByTheirAnnuli) {
    // A lap at 40 m (the ground 28 to 52 m from the centre), then three quarters of a lap at
    // 50 m (38 to 62 m), each started at another angle and stepped by another angle so that no
    // corner repeats: sprayed pi (52^2 - 28^2) + 3/4 pi (62^2 - 52^2), twice 3/4 pi (52^2 - 38^2).
    // The chords of 1 degree or less lose under 1e-4 of the annuli's areas.
    const double pi = std::numbers::pi;
    const double sprayed_m2 = pi * (52.0 * 52.0 - 28.0 * 28.0) + 0.75 * pi * (62.0 * 62.0 - 52.0 * 52.0);
    const double twice_m2 = 0.75 * pi * (52.0 * 52.0 - 38.0 * 38.0);
    for (double start_deg = 0.0; start_deg < 90.0; start_deg += 7.0) {
        Coverage c(BoomGeometry{});
        circle(c, 40.0, start_deg, 360.0, 0.8);
        circle(c, 50.0, start_deg + 3.3, 270.0, 0.6);
        EXPECT_NEAR(c.sprayed_m2(), sprayed_m2, sprayed_m2 * 2e-4) << start_deg << " deg";
        EXPECT_NEAR(c.overlap_m2(), twice_m2, twice_m2 * 2e-4) << start_deg << " deg";
        EXPECT_EQ(c.geometry_faults(), 0u) << start_deg << " deg";
    }
}
