#include "record/coverage.hpp"

// Boost 1.74's rescaling policy leaves a member GCC cannot prove set once inlined here.
#pragma GCC diagnostic push
#if !defined(__clang__)  // clang has no such warning (and warns of an unknown one)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/multi_point.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop
#include <clipper.hpp>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

namespace sprayd::record {

namespace bg = boost::geometry;
namespace cl = ClipperLib;
using Point = bg::model::d2::point_xy<double>;
using Polygon = bg::model::polygon<Point>;

namespace {
// Pieces smaller than this are rounding, not ground (a pose repeated, a sliver at a seam).
constexpr double kNegligible_m2 = 1e-9;

// The layers are kept in whole units of 0.1 mm (Clipper's integer coordinates): every set
// operation decides which side of an edge a corner lies on exactly, so that corners a rounding
// error off a shared edge (the norm where strips at an oblique heading meet) cannot make it
// drop or invent ground, as Boost.Geometry 1.74's floating-point overlay did. A crossing of two
// edges is rounded to the nearest unit: each moves an edge by at most 0.07 mm.
constexpr double kPerUnit_m = 1e-4;
constexpr double kUnitsPerM = 1e4;  // 1 / kPerUnit_m; 50 m tiles are exactly 500 000 units
constexpr double kM2PerUnit2 = kPerUnit_m * kPerUnit_m;

cl::cInt to_units(double v_m) {
    return static_cast<cl::cInt>(std::llround(v_m * kUnitsPerM));
}

// The ring in units, counter-clockwise (the orientation of outer rings in the layers: with
// non-zero filling a clockwise piece would cancel the ground under it).
cl::Path to_path(const Ring& r) {
    cl::Path p;
    p.reserve(r.size());
    for (const auto& c : r)
        p.push_back({to_units(c.x_m), to_units(c.y_m)});
    if (!cl::Orientation(p)) cl::ReversePath(p);
    return p;
}

// The area of a layer (outer rings counter-clockwise, holes clockwise), m^2.
double area_m2(const cl::Paths& layer) {
    double units2 = 0.0;
    for (const auto& p : layer)
        units2 += cl::Area(p);
    return units2 * kM2PerUnit2;
}

double perimeter_m(const cl::Path& p) {
    double units = 0.0;
    for (std::size_t i = 0, n = p.size(); i < n; ++i) {
        const cl::IntPoint& a = p[i];
        const cl::IntPoint& b = p[(i + 1) % n];
        units += std::hypot(static_cast<double>(b.X - a.X), static_cast<double>(b.Y - a.Y));
    }
    return units * kPerUnit_m;
}

cl::Paths combine(cl::ClipType op, const cl::Paths& subject, const cl::Paths& clip) {
    cl::Clipper c;
    // Rings that touch only at a corner come out as two: otherwise a union now and then left
    // out ground in its area (though not in its rings), found on a field run at 133 degrees.
    c.StrictlySimple(true);
    c.AddPaths(subject, cl::ptSubject, true);
    c.AddPaths(clip, cl::ptClip, true);
    cl::Paths out;
    c.Execute(op, out, cl::pftNonZero, cl::pftNonZero);
    return out;
}

// Where the segments a0-a1 and b0-b1 cross strictly inside both, if they do.
bool crossing(Xy a0, Xy a1, Xy b0, Xy b1, Xy& at) {
    const double dax = a1.x_m - a0.x_m, day = a1.y_m - a0.y_m;
    const double dbx = b1.x_m - b0.x_m, dby = b1.y_m - b0.y_m;
    const double den = dax * dby - day * dbx;
    if (std::abs(den) < 1e-12) return false;
    const double ex = b0.x_m - a0.x_m, ey = b0.y_m - a0.y_m;
    const double s = (ex * dby - ey * dbx) / den;
    const double u = (ex * day - ey * dax) / den;
    constexpr double kInside = 1e-9;
    if (s <= kInside || s >= 1.0 - kInside || u <= kInside || u >= 1.0 - kInside) return false;
    at = {a0.x_m + s * dax, a0.y_m + s * day};
    return true;
}
}  // namespace

double ring_area_m2(const Ring& r) {
    double twice = 0.0;  // the shoelace formula
    for (std::size_t i = 0, n = r.size(); i < n; ++i) {
        const Xy& a = r[i];
        const Xy& b = r[(i + 1) % n];
        twice += a.x_m * b.y_m - b.x_m * a.y_m;
    }
    return std::abs(0.5 * twice);
}

double heading_at(const Xy& at, const std::optional<double>& track_deg,
                  const std::optional<Pose>& last, double heading_deg) {
    constexpr double kMinMove_m = 0.05;
    if (track_deg) return *track_deg;
    if (last && std::hypot(at.x_m - last->at.x_m, at.y_m - last->at.y_m) > kMinMove_m)
        return std::atan2(at.x_m - last->at.x_m, at.y_m - last->at.y_m) * 180.0 / std::numbers::pi;
    return heading_deg;
}

std::vector<Ring> sweep(const BoomGeometry& g, const Pose& a, const Pose& b, double from_m,
                        double to_m) {
    const BoomLine la = boom_line(g, a.at, a.heading_deg, from_m, to_m);
    const BoomLine lb = boom_line(g, b.at, b.heading_deg, from_m, to_m);
    std::vector<Ring> out;
    Xy pivot;
    if (crossing(la.left, la.right, lb.left, lb.right, pivot)) {
        out.push_back({la.left, lb.left, pivot});
        out.push_back({la.right, lb.right, pivot});
    } else {
        out.push_back({la.left, lb.left, lb.right, la.right});
    }
    std::erase_if(out, [](const Ring& r) { return ring_area_m2(r) < kNegligible_m2; });
    return out;
}

std::vector<Ring> sweep_section(const BoomGeometry& g, const Pose& a, const Pose& b, int section) {
    return sweep(g, a, b, g.left_edge_m(section), g.left_edge_m(section + 1));
}

struct Coverage::Tiles {
    struct Tile {
        cl::Paths once, twice;  // sprayed at least once, at least twice
        double once_m2 = 0.0, twice_m2 = 0.0;
    };
    double size_m;
    std::uint64_t faults = 0;
    std::map<std::pair<long, long>, Tile> tiles;

    long index(cl::cInt v) const {
        return static_cast<long>(std::floor(static_cast<double>(v) * kPerUnit_m / size_m));
    }
    cl::Path box(long i, long j) const {
        const auto at = [&](long k) { return to_units(static_cast<double>(k) * size_m); };
        return {{at(i), at(j)}, {at(i + 1), at(j)}, {at(i + 1), at(j + 1)}, {at(i), at(j + 1)}};
    }

    // Adds `piece` (`piece_m2`, and wholly inside the tile when `inside`) to the tile (i, j);
    // returns the growth of (once, twice), m^2.
    std::pair<double, double> add(const cl::Path& piece, double piece_m2, bool inside, long i,
                                  long j) {
        cl::Paths part{piece};
        if (!inside) part = combine(cl::ctIntersection, part, {box(i, j)});
        const double part_m2 = inside ? piece_m2 : area_m2(part);
        if (part_m2 < kNegligible_m2) return {0.0, 0.0};
        Tile& t = tiles[{i, j}];
        const cl::Paths again = combine(cl::ctIntersection, part, t.once);
        const double again_m2 = area_m2(again);
        t.once = combine(cl::ctUnion, t.once, part);
        const double once_m2 = area_m2(t.once);
        // |A u B| = |A| + |B| - |A n B|, or it went wrong (counted, to be seen; none in the
        // tests), to within the rounding of the crossings: each moves a corner by at most half
        // a unit's diagonal, at the end of edges no longer than the piece's or the tile's.
        if (std::abs(once_m2 - (t.once_m2 + part_m2 - again_m2)) >
            1e-9 * once_m2 + kPerUnit_m * (perimeter_m(piece) + 2.0 * std::sqrt(2.0) * size_m))
            ++faults;
        double twice_grew = 0.0;
        if (again_m2 > kNegligible_m2) {
            t.twice = combine(cl::ctUnion, t.twice, again);
            const double twice_m2 = area_m2(t.twice);
            twice_grew = twice_m2 - t.twice_m2;
            t.twice_m2 = twice_m2;
        }
        const double once_grew = once_m2 - t.once_m2;
        t.once_m2 = once_m2;
        return {once_grew, twice_grew};
    }
};

Coverage::Coverage(BoomGeometry g, double tile_m)
    : g_(std::move(g)), tiles_(std::make_unique<Tiles>()) {
    tiles_->size_m = tile_m;
}
Coverage::~Coverage() = default;
Coverage::Coverage(Coverage&&) noexcept = default;
Coverage& Coverage::operator=(Coverage&&) noexcept = default;

void Coverage::lift() {
    have_pose_ = false;
}

void Coverage::move_to(const Pose& p, std::uint32_t sections) {
    if (have_pose_) {
        // Each run of neighbouring open sections sweeps one piece: its inner seams would only
        // split it.
        const int n = g_.sections();
        for (int i = 0; i < n;) {
            if ((sections >> i & 1u) == 0) {
                ++i;
                continue;
            }
            int j = i;
            while (j < n && (sections >> j & 1u) != 0)
                ++j;
            for (const Ring& r : sweep(g_, last_, p, g_.left_edge_m(i), g_.left_edge_m(j)))
                add(r);
            i = j;
        }
    }
    last_ = p;
    have_pose_ = true;
}

void Coverage::add(const Ring& piece) {
    const cl::Path path = to_path(piece);
    const double piece_m2 = cl::Area(path) * kM2PerUnit2;
    if (piece_m2 < kNegligible_m2) return;
    swept_m2_ += piece_m2;
    const cl::IntRect env = [&] {
        cl::IntRect r{path[0].X, path[0].Y, path[0].X, path[0].Y};
        for (const auto& c : path) {
            r.left = std::min(r.left, c.X);
            r.right = std::max(r.right, c.X);
            r.bottom = std::min(r.bottom, c.Y);
            r.top = std::max(r.top, c.Y);
        }
        return r;
    }();
    const long i0 = tiles_->index(env.left), i1 = tiles_->index(env.right);
    const long j0 = tiles_->index(env.bottom), j1 = tiles_->index(env.top);
    const bool inside = i0 == i1 && j0 == j1;
    for (long i = i0; i <= i1; ++i)
        for (long j = j0; j <= j1; ++j) {
            const auto [once, twice] = tiles_->add(path, piece_m2, inside, i, j);
            sprayed_m2_ += once;
            overlap_m2_ += twice;
        }
}

std::uint64_t Coverage::geometry_faults() const {
    return tiles_->faults;
}

double Coverage::gaps_m2() const {
    bg::model::multi_point<Point> corners;
    for (const auto& [key, t] : tiles_->tiles)
        for (const auto& ring : t.once)
            if (cl::Orientation(ring))  // an outer ring: a hole's corners lie inside it
                for (const auto& c : ring)
                    corners.push_back(Point(static_cast<double>(c.X) * kPerUnit_m,
                                            static_cast<double>(c.Y) * kPerUnit_m));
    if (corners.size() < 3) return 0.0;
    Polygon hull;
    bg::convex_hull(corners, hull);
    return std::max(0.0, bg::area(hull) - sprayed_m2_);
}

}  // namespace sprayd::record
