#include "record/shapefile.hpp"

#include <shapefil.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "history/schema.hpp"
#include "record/shapefile_io.hpp"
#include "units/round.hpp"

namespace sprayd::record {

namespace fs = std::filesystem;

const char* const kWgs84Prj =
    "GEOGCS[\"GCS_WGS_1984\",DATUM[\"D_WGS_1984\",SPHEROID[\"WGS_1984\",6378137.0,"
    "298.257223563]],PRIMEM[\"Greenwich\",0.0],UNIT[\"Degree\",0.0174532925199433]]";

namespace {
struct ShpClose {
    void operator()(SHPInfo* h) const { SHPClose(h); }
};
struct DbfClose {
    void operator()(DBFInfo* h) const { DBFClose(h); }
};
struct ObjDestroy {
    void operator()(SHPObject* o) const { SHPDestroyObject(o); }
};

[[noreturn]] void cannot_write(const fs::path& p, const std::string& why) {
    throw std::runtime_error("cannot write " + p.string() + " (" + why +
                             "); give -o a writable directory or a .shp file in one");
}

// The DBF's fields, in this order (names of at most 10 characters, as the format allows).
enum Field { kJob, kSection, kApplied, kTarget, kSpeed, kTime, kTimeEnd, kArea, kFields };

void add_fields(DBFHandle h, const fs::path& p) {
    struct Def {
        const char* name;
        DBFFieldType type;
        int width, decimals;
    };
    static constexpr Def defs[kFields] = {
        {"Job", FTInteger, 9, 0},        {"Section", FTInteger, 4, 0},
        {"AppliedLha", FTDouble, 10, 1}, {"TargetLha", FTDouble, 10, 1},
        {"Speed_kmh", FTDouble, 8, 2},   {"Time", FTString, 24, 0},
        {"TimeEnd", FTString, 24, 0},    {"Area_m2", FTDouble, 14, 2}};
    for (int i = 0; i < kFields; ++i)
        if (DBFAddField(h, defs[i].name, defs[i].type, defs[i].width, defs[i].decimals) != i)
            cannot_write(p, std::string("adding the field ") + defs[i].name + " failed");
}

// The strip's rings in longitude/latitude, each clockwise (an outer ring in a shapefile) and
// closed, as one polygon record.
std::unique_ptr<SHPObject, ObjDestroy> polygon(const AppliedStrip& s, const LocalProjection& proj,
                                               int id) {
    std::vector<int> starts;
    std::vector<double> x, y;
    for (const Ring& r : s.rings) {
        double twice = 0.0;
        for (std::size_t i = 0; i < r.size(); ++i) {
            const Xy& a = r[i];
            const Xy& b = r[(i + 1) % r.size()];
            twice += a.x_m * b.y_m - b.x_m * a.y_m;
        }
        Ring cw = r;
        if (twice > 0.0) std::reverse(cw.begin(), cw.end());
        starts.push_back(static_cast<int>(x.size()));
        for (std::size_t i = 0; i <= cw.size(); ++i) {
            const LatLon g = proj.to_geo(cw[i % cw.size()]);
            x.push_back(g.lon_deg);
            y.push_back(g.lat_deg);
        }
    }
    return std::unique_ptr<SHPObject, ObjDestroy>(
        SHPCreateObject(SHPT_POLYGON, id, static_cast<int>(starts.size()), starts.data(), nullptr,
                        static_cast<int>(x.size()), x.data(), y.data(), nullptr, nullptr));
}

void write_attributes(DBFHandle h, int rec, std::int64_t job_id, const AppliedStrip& s,
                      const fs::path& p) {
    using units::round_to;
    const std::string start = history::iso_ms(s.start_ms), end = history::iso_ms(s.end_ms);
    const bool ok =
        DBFWriteIntegerAttribute(h, rec, kJob, static_cast<int>(job_id)) &&
        DBFWriteIntegerAttribute(h, rec, kSection, s.section + 1) &&
        DBFWriteDoubleAttribute(h, rec, kApplied, round_to(s.applied_rate_lha, 0.1)) &&
        DBFWriteDoubleAttribute(h, rec, kTarget, round_to(s.target_rate_lha, 0.1)) &&
        DBFWriteDoubleAttribute(h, rec, kSpeed, round_to(s.speed_kmh, 0.01)) &&
        DBFWriteStringAttribute(h, rec, kTime, start.c_str()) &&
        DBFWriteStringAttribute(h, rec, kTimeEnd, end.c_str()) &&
        DBFWriteDoubleAttribute(h, rec, kArea, round_to(s.area_m2, 0.01));
    if (!ok) cannot_write(p, "record " + std::to_string(rec) + " does not fit its fields");
}
}  // namespace

ShapefilePaths shapefile_paths(const fs::path& out, std::int64_t job_id) {
    fs::path shp = out;
    if (out.extension() != ".shp") shp = out / ("job" + std::to_string(job_id) + ".shp");
    ShapefilePaths p;
    p.shp = shp;
    p.shx = fs::path(shp).replace_extension(".shx");
    p.dbf = fs::path(shp).replace_extension(".dbf");
    p.prj = fs::path(shp).replace_extension(".prj");
    return p;
}

ShapefilePaths write_shapefile(const JobData& job, const AsApplied& map, const fs::path& out) {
    const ShapefilePaths p = shapefile_paths(out, job.id);
    std::error_code ec;
    if (p.shp.has_parent_path()) fs::create_directories(p.shp.parent_path(), ec);
    if (ec) cannot_write(p.shp.parent_path(), ec.message());
    SAHooks hooks = memory_file_hooks();
    std::unique_ptr<SHPInfo, ShpClose> shp(SHPCreateLL(p.shp.c_str(), SHPT_POLYGON, &hooks));
    if (!shp) cannot_write(p.shp, "shapelib could not create it");
    std::unique_ptr<DBFInfo, DbfClose> dbf(DBFCreateLL(p.dbf.c_str(), "LDID/87", &hooks));
    if (!dbf) cannot_write(p.dbf, "shapelib could not create it");
    add_fields(dbf.get(), p.dbf);
    int rec = 0;
    for (const AppliedStrip& s : map.strips) {
        if (s.rings.empty()) continue;
        auto obj = polygon(s, map.projection, rec);
        if (!obj || SHPWriteObject(shp.get(), -1, obj.get()) != rec)
            cannot_write(p.shp, "writing polygon " + std::to_string(rec) + " failed");
        write_attributes(dbf.get(), rec, job.id, s, p.dbf);
        ++rec;
    }
    // The header and the index are written on close, which says nothing of a failed write:
    // the files' sizes do.
    const auto shp_bytes = static_cast<std::uintmax_t>(shp->nFileSize);
    const auto dbf_bytes = static_cast<std::uintmax_t>(dbf->nHeaderLength) +
                           static_cast<std::uintmax_t>(dbf->nRecordLength) *
                               static_cast<std::uintmax_t>(dbf->nRecords);
    shp.reset();
    dbf.reset();
    if (fs::file_size(p.shp, ec) != shp_bytes || ec) cannot_write(p.shp, "the file came out short");
    if (fs::file_size(p.dbf, ec) < dbf_bytes || ec) cannot_write(p.dbf, "the file came out short");
    std::ofstream prj(p.prj, std::ios::binary | std::ios::trunc);
    prj << kWgs84Prj;
    if (!prj) cannot_write(p.prj, "the write failed");
    return p;
}

}  // namespace sprayd::record
