// The as-applied map of a job (docs/RECORD.md): for each section, the strips it sprayed, each
// a few seconds long (a new one where the rate changes), with the applied and target rate, the
// speed and the time; and the map as GeoJSON (RFC 7946). Rebuilt from the stored positions.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <ostream>
#include <vector>

#include "record/coverage.hpp"
#include "record/geo.hpp"
#include "record/job_data.hpp"

namespace sprayd::record {

struct AppliedStrip {
    int section = 0;  // from 0
    std::int64_t start_ms = 0, end_ms = 0;
    double applied_rate_lha = 0.0, target_rate_lha = 0.0, speed_kmh = 0.0;  // means over it
    std::vector<Ring> rings;  // the ground, in the job's plane (one polygon, or a few)
    double area_m2 = 0.0;
};

struct AsApplied {
    LocalProjection projection{LatLon{}};  // the plane around the job's first fix
    std::vector<AppliedStrip> strips;
};

/// The strips of `job`: a strip ends after `max_strip_s`, where the applied rate moves more
/// than 2 % from the strip's first, where the section closes, and at a position without fix.
AsApplied as_applied(const JobData& job, double max_strip_s = 5.0);

/// RFC 7946 FeatureCollection: one Feature per strip, a (Multi)Polygon in lon/lat with the
/// properties section (from 1), applied_rate_lha, target_rate_lha, speed_kmh, start, end (ISO
/// 8601 UTC), area_m2; the job's record in the collection's "job" member.
nlohmann::json geojson(const JobData& job, const AsApplied& map);

/// The same document written to `out` a Feature at a time (the bytes of geojson().dump()),
/// so that a long job's map is never held whole in memory.
void write_geojson(const JobData& job, const AsApplied& map, std::ostream& out);

}  // namespace sprayd::record
