#include "record/coverage.hpp"

// Boost 1.74's rescaling policy leaves a member GCC cannot prove set once inlined here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/multi_polygon.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop
#include <cmath>
#include <map>
#include <utility>

namespace sprayd::record {

namespace bg = boost::geometry;
using Point = bg::model::d2::point_xy<double>;
using Polygon = bg::model::polygon<Point>;
using Multi = bg::model::multi_polygon<Polygon>;
using Box = bg::model::box<Point>;

namespace {
// Pieces smaller than this are rounding, not ground (a pose repeated, a sliver at a seam).
constexpr double kNegligible_m2 = 1e-9;

// Corners on a 0.1 mm grid: a corner a rounding error off a tile's edge (1e-15 m) is one
// Boost.Geometry 1.74 clips wrongly (the whole tile for a sliver); on the grid it is on the edge.
constexpr double kPerGrid = 1e4;  // 1 / 0.1 mm; dividing by it keeps 50 m exactly 50 m
double snap(double v) {
    return std::round(v * kPerGrid) / kPerGrid;
}

Polygon to_polygon(const Ring& r) {
    Polygon p;
    for (const auto& c : r)
        bg::append(p.outer(), Point(snap(c.x_m), snap(c.y_m)));
    // A corner twice (a boom end that stays put, as the inner end in a turn of half the boom's
    // width) makes Boost.Geometry's union lose ground: one of each.
    bg::unique(p);
    bg::correct(p);  // orientation and closing point as Boost.Geometry wants them
    return p;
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
        Multi once, twice;  // sprayed at least once, at least twice
        double once_m2 = 0.0, twice_m2 = 0.0;
    };
    double size_m;
    std::uint64_t faults = 0;
    std::map<std::pair<long, long>, Tile> tiles;

    long index(double v) const { return static_cast<long>(std::floor(v / size_m)); }
    Box box(long i, long j) const {
        return Box(Point(static_cast<double>(i) * size_m, static_cast<double>(j) * size_m),
                   Point(static_cast<double>(i + 1) * size_m, static_cast<double>(j + 1) * size_m));
    }

    // Adds `piece` to the tile (i, j); returns the growth of (once, twice), m^2.
    std::pair<double, double> add(const Polygon& piece, const Box& envelope, long i, long j) {
        const Box b = box(i, j);
        Multi part;
        if (bg::within(envelope, b)) {
            part.push_back(piece);
        } else {
            bg::intersection(piece, b, part);
            const double part_m2 = bg::area(part);
            if (part_m2 < kNegligible_m2) return {0.0, 0.0};
            // More than the piece itself cannot be right: leave it out and count it.
            if (part_m2 > bg::area(piece) + 1e-6) {
                ++faults;
                return {0.0, 0.0};
            }
        }
        Tile& t = tiles[{i, j}];
        Multi again, once;
        bg::intersection(part, t.once, again);
        bg::union_(t.once, part, once);
        t.once = std::move(once);
        const double once_m2 = bg::area(t.once);
        const double again_m2 = bg::area(again);
        // |A u B| = |A| + |B| - |A n B|, or the union went wrong (counted, to be seen).
        if (std::abs(once_m2 - (t.once_m2 + bg::area(part) - again_m2)) > 1e-6 * (1.0 + once_m2))
            ++faults;
        double twice_grew = 0.0;
        if (again_m2 > kNegligible_m2) {
            Multi twice;
            bg::union_(t.twice, again, twice);
            t.twice = std::move(twice);
            const double twice_m2 = bg::area(t.twice);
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
    const Polygon poly = to_polygon(piece);
    swept_m2_ += bg::area(poly);
    const Box env = bg::return_envelope<Box>(poly);
    const long i0 = tiles_->index(env.min_corner().x()), i1 = tiles_->index(env.max_corner().x());
    const long j0 = tiles_->index(env.min_corner().y()), j1 = tiles_->index(env.max_corner().y());
    for (long i = i0; i <= i1; ++i)
        for (long j = j0; j <= j1; ++j) {
            const auto [once, twice] = tiles_->add(poly, env, i, j);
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
        for (const auto& poly : t.once)
            for (const auto& c : poly.outer())
                corners.push_back(c);
    if (corners.size() < 3) return 0.0;
    Polygon hull;
    bg::convex_hull(corners, hull);
    return std::max(0.0, bg::area(hull) - sprayed_m2_);
}

}  // namespace sprayd::record
