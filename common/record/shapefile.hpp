// The as-applied map of a job as an ESRI shapefile (docs/RECORD.md): the same strips as the
// GeoJSON, one polygon record per strip, with their attributes in 10-character DBF names and
// the WGS 84 coordinate system in a .prj. Written with shapelib.
#pragma once

#include <filesystem>

#include "record/as_applied.hpp"
#include "record/job_data.hpp"

namespace sprayd::record {

/// The four files of one shapefile.
struct ShapefilePaths {
    std::filesystem::path shp, shx, dbf, prj;
};

/// Where the files of job `job_id` go for `-o out`: `out` itself when it ends in .shp (the
/// others beside it, same stem), else `out` is a directory and the files are `job<ID>.*`.
ShapefilePaths shapefile_paths(const std::filesystem::path& out, std::int64_t job_id);

/// Writes `map` of `job` to the files shapefile_paths(out, job.id) names (creating a missing
/// directory), replacing files of the same name. One polygon per strip (its rings clockwise,
/// as the format wants outer rings) in longitude/latitude, with the DBF fields Job, Section
/// (from 1), AppliedLha and TargetLha (L/ha), Speed_kmh, Time and TimeEnd (ISO 8601 UTC) and
/// Area_m2. Throws std::runtime_error naming the file that could not be written.
ShapefilePaths write_shapefile(const JobData& job, const AsApplied& map,
                               const std::filesystem::path& out);

/// The .prj text: WGS 84 longitude/latitude in degrees (ESRI WKT, as GDAL writes it).
extern const char* const kWgs84Prj;

}  // namespace sprayd::record
