#include "record/as_applied.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "history/schema.hpp"
#include "units/round.hpp"

namespace sprayd::record {

namespace {
constexpr double kRateStep = 0.02;  // a new strip where the rate moves this much

struct Open {
    AppliedStrip strip;
    // The strip's two edges as the boom went (a simple polygon: left forward, right back), or
    // the pieces of a step that pivoted about a point inside the section.
    std::vector<Xy> left, right;
    std::vector<Ring> pieces;
    double first_rate = 0.0, rate_m2 = 0.0, target_m2 = 0.0, speed_m2 = 0.0;
};

// Adds `c` to an edge, dropping the last corner when it lies within 1 mm of the line from the
// one before it to `c` (a straight row needs its two ends only).
void extend(std::vector<Xy>& edge, const Xy& c) {
    if (edge.size() >= 2) {
        const Xy& a = edge[edge.size() - 2];
        const Xy& b = edge.back();
        const double dx = c.x_m - a.x_m, dy = c.y_m - a.y_m;
        const double len = std::hypot(dx, dy);
        if (len > 1e-9 && std::abs((b.x_m - a.x_m) * dy - (b.y_m - a.y_m) * dx) / len < 1e-3 &&
            (b.x_m - a.x_m) * dx + (b.y_m - a.y_m) * dy > 0.0)
            edge.pop_back();
    }
    edge.push_back(c);
}

bool same(const Xy& a, const Xy& b) {
    return std::abs(a.x_m - b.x_m) < 1e-9 && std::abs(a.y_m - b.y_m) < 1e-9;
}

void close(Open& o, std::vector<AppliedStrip>& out) {
    if (o.strip.area_m2 <= 0.0) return;
    o.strip.applied_rate_lha = o.rate_m2 / o.strip.area_m2;
    o.strip.target_rate_lha = o.target_m2 / o.strip.area_m2;
    o.strip.speed_kmh = o.speed_m2 / o.strip.area_m2;
    Ring r;
    auto add = [&](const Xy& c) {
        if (r.empty() || !same(r.back(), c)) r.push_back(c);
    };
    for (const auto& c : o.left)
        add(c);
    for (auto it = o.right.rbegin(); it != o.right.rend(); ++it)
        add(*it);
    while (r.size() > 1 && same(r.front(), r.back()))
        r.pop_back();
    if (r.size() >= 3) o.strip.rings.push_back(std::move(r));
    for (auto& piece : o.pieces)
        o.strip.rings.push_back(std::move(piece));
    out.push_back(std::move(o.strip));
}
}  // namespace

AsApplied as_applied(const JobData& job, double max_strip_s) {
    AsApplied out;
    const auto& ps = job.positions;
    const history::PositionRow* first = nullptr;
    for (const auto& p : ps)
        if (p.fix >= 2 && p.lat_deg && p.lon_deg) {
            first = &p;
            break;
        }
    if (first == nullptr) return out;
    out.projection = LocalProjection({*first->lat_deg, *first->lon_deg});
    const int n = job.boom.sections();
    std::vector<std::optional<Open>> open(static_cast<std::size_t>(n));
    auto close_all = [&] {
        for (auto& o : open)
            if (o) {
                close(*o, out.strips);
                o.reset();
            }
    };
    std::optional<Pose> last;
    double heading = 0.0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
        const auto& p = ps[i];
        if (p.fix < 2 || !p.lat_deg || !p.lon_deg) {  // a gap: nothing is drawn across it
            close_all();
            last.reset();
            continue;
        }
        const Xy at = out.projection.to_local({*p.lat_deg, *p.lon_deg});
        heading = heading_at(at, p.track_deg, last, heading);
        const Pose pose{at, heading};
        if (last) {
            const auto& a = ps[i - 1];  // the strip to here has the last position's sections
            for (int s = 0; s < n; ++s) {
                auto& o = open[static_cast<std::size_t>(s)];
                const bool on = (a.sections >> s & 1u) != 0;
                if (o && (!on ||
                          static_cast<double>(p.t_ms - o->strip.start_ms) > max_strip_s * 1000.0 ||
                          std::abs(a.actual_rate_lha - o->first_rate) >
                              kRateStep * std::max(1.0, o->first_rate))) {
                    close(*o, out.strips);
                    o.reset();
                }
                if (!on) continue;
                if (!o) {
                    o.emplace();
                    o->strip.section = s;
                    o->strip.start_ms = a.t_ms;
                    o->first_rate = a.actual_rate_lha;
                }
                const std::vector<Ring> rings = sweep_section(job.boom, *last, pose, s);
                if (rings.size() == 1 &&
                    rings[0].size() == 4) {  // {a.left, b.left, b.right, a.right}
                    if (o->left.empty()) {
                        o->left.push_back(rings[0][0]);
                        o->right.push_back(rings[0][3]);
                    }
                    extend(o->left, rings[0][1]);
                    extend(o->right, rings[0][2]);
                } else {
                    for (const Ring& r : rings)
                        o->pieces.push_back(r);
                }
                for (const Ring& r : rings) {
                    const double m2 = ring_area_m2(r);
                    o->strip.area_m2 += m2;
                    o->rate_m2 += a.actual_rate_lha * m2;
                    o->target_m2 += a.target_rate_lha * m2;
                    o->speed_m2 += a.speed_kmh.value_or(0.0) * m2;
                }
                o->strip.end_ms = p.t_ms;
                if (rings.size() != 1) {  // a pivot: its pieces stand alone
                    close(*o, out.strips);
                    o.reset();
                }
            }
        }
        last = pose;
    }
    close_all();
    return out;
}

namespace {
// One strip as an RFC 7946 Feature: exterior rings counter-clockwise, closed, [lon, lat].
nlohmann::json feature(const AsApplied& map, const AppliedStrip& s) {
    using nlohmann::json;
    using units::round_to;
    json polys = json::array();
    for (const auto& r : s.rings) {
        json ring = json::array();
        double twice = 0.0;
        for (std::size_t i = 0; i < r.size(); ++i) {
            const Xy& a = r[i];
            const Xy& b = r[(i + 1) % r.size()];
            twice += a.x_m * b.y_m - b.x_m * a.y_m;
        }
        const bool reverse = twice < 0.0;
        for (std::size_t k = 0; k <= r.size(); ++k) {
            const std::size_t i = k % r.size();
            const LatLon g = map.projection.to_geo(r[reverse ? r.size() - 1 - i : i]);
            ring.push_back({round_to(g.lon_deg, 1e-8), round_to(g.lat_deg, 1e-8)});
        }
        polys.push_back(json::array({std::move(ring)}));
    }
    json geometry = polys.size() == 1
                        ? json{{"type", "Polygon"}, {"coordinates", std::move(polys[0])}}
                        : json{{"type", "MultiPolygon"}, {"coordinates", std::move(polys)}};
    return {{"type", "Feature"},
            {"geometry", std::move(geometry)},
            {"properties",
             {{"section", s.section + 1},
              {"applied_rate_lha", round_to(s.applied_rate_lha, 0.1)},
              {"target_rate_lha", round_to(s.target_rate_lha, 0.1)},
              {"speed_kmh", round_to(s.speed_kmh, 0.01)},
              {"start", history::iso_ms(s.start_ms)},
              {"end", history::iso_ms(s.end_ms)},
              {"area_m2", round_to(s.area_m2, 0.01)}}}};
}

nlohmann::json job_member(const JobData& job) {
    using nlohmann::json;
    json rec = {{"id", job.id},
                {"name", job.record.name},
                {"started", history::iso_ms(job.started_ms)},
                {"area_ha", job.area_ha},
                {"volume_l", job.volume_l}};
    if (job.stopped_ms) rec["stopped"] = history::iso_ms(*job.stopped_ms);
    if (job.record.field) rec["field"] = *job.record.field;
    if (job.record.crop) rec["crop"] = *job.record.crop;
    if (job.record.operator_name) rec["operator"] = *job.record.operator_name;
    if (job.overlap_ha) rec["overlap_ha"] = *job.overlap_ha;
    json products = json::array();
    for (const auto& p : job.record.products)
        products.push_back({{"name", p.name}, {"dose", p.dose}, {"unit", p.unit}});
    rec["products"] = std::move(products);
    return rec;
}
}  // namespace

nlohmann::json geojson(const JobData& job, const AsApplied& map) {
    nlohmann::json features = nlohmann::json::array();
    for (const auto& s : map.strips)
        features.push_back(feature(map, s));
    return {{"type", "FeatureCollection"}, {"job", job_member(job)}, {"features", std::move(features)}};
}

void write_geojson(const JobData& job, const AsApplied& map, std::ostream& out) {
    // The members in the order nlohmann::json keeps them (by name): features, job, type.
    out << "{\"features\":[";
    std::string text;
    for (std::size_t i = 0; i < map.strips.size(); ++i) {
        text = feature(map, map.strips[i]).dump();
        if (i > 0) out << ',';
        out << text;
    }
    out << "],\"job\":" << job_member(job).dump() << ",\"type\":\"FeatureCollection\"}";
}

}  // namespace sprayd::record
