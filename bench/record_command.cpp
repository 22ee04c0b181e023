#include "record_command.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "history/schema.hpp"
#include "history/writer.hpp"
#include "record/as_applied.hpp"
#include "record/coverage.hpp"
#include "record/field_track.hpp"
#include "record/isoxml.hpp"
#include "record/job_data.hpp"
#include "record/report.hpp"
#include "record/report_log.hpp"
#include "record/shapefile.hpp"

namespace sprayd::bench {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {
double seconds_since(clock_type::time_point t0) {
    return std::chrono::duration<double>(clock_type::now() - t0).count();
}

struct ExportFigures {
    double wall_s = 0.0, cpu_s = 0.0;
    std::uintmax_t bytes = 0;
};

// The shapefile export as sprayctl does it (read back, strips, files).
ExportFigures time_shapefile(const std::string& db_path, const std::string& dir) {
    const auto t0 = clock_type::now();
    const std::clock_t cpu0 = std::clock();
    history::Db db = history::open_read_only(db_path);
    const record::JobData job = record::load_job(db, 1);
    const record::ShapefilePaths p = record::write_shapefile(job, record::as_applied(job), dir);
    return {seconds_since(t0), static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC,
            fs::file_size(p.shp) + fs::file_size(p.shx) + fs::file_size(p.dbf) +
                fs::file_size(p.prj)};
}

// The report as sprayctl writes it.
ExportFigures time_report(const std::string& db_path, const std::string& dir) {
    const auto t0 = clock_type::now();
    const std::clock_t cpu0 = std::clock();
    history::Db db = history::open_read_only(db_path);
    const record::JobData job = record::load_job(db, 1);
    const std::string html = record::job_report_html(job, record::as_applied(job),
                                                     record::job_log(job),
                                                     std::chrono::duration_cast<std::chrono::milliseconds>(
                                                         std::chrono::system_clock::now().time_since_epoch())
                                                         .count());
    const std::string out = dir + "/job1.html";
    std::ofstream(out, std::ios::binary) << html;
    return {seconds_since(t0), static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC,
            fs::file_size(out)};
}
}  // namespace

void add_record_command(CLI::App& app, RecordOptions& opt) {
    auto* c = app.add_subcommand("record", "The spray record: a long job's coverage and export");
    c->add_option("--hours", opt.hours, "Length of the job, h (default 10)")
        ->check(CLI::Range(0.001, 100.0));
    c->add_option("--seed", opt.seed, "Seed of the applied rate's wander (default 1)");
    c->add_option("--dir", opt.dir, "Directory for the files (default: a temporary one)");
    c->add_flag("--json", opt.json, "One JSON object instead of text");
}

int run_record(const RecordOptions& opt) {
    std::string dir = opt.dir;
    bool own_dir = false;
    if (dir.empty()) {
        std::string tmpl = (fs::temp_directory_path() / "spraybench-record-XXXXXX").string();
        dir = ::mkdtemp(tmpl.data());
        own_dir = true;
    }
    const std::string db_path = dir + "/history.db";
    const double hz = 5.0, speed_kmh = 10.0;
    const auto n = static_cast<std::int64_t>(opt.hours * 3600.0 * hz);
    record::FieldTrack track;
    track.row_length_m = 500.0;
    track.row_spacing_m = 24.0;
    track.rows =
        static_cast<int>(std::ceil(static_cast<double>(n) / hz * speed_kmh / 3.6 / 500.0)) + 1;
    const record::LocalProjection proj(track.start);
    const record::BoomGeometry boom;
    std::mt19937 rng(opt.seed);
    std::normal_distribution<double> wander(0.0, 0.01);

    // The job, written as the daemon writes it; the coverage fed as the daemon feeds it.
    record::Coverage cov(boom);
    double coverage_s = 0.0;
    {
        history::Writer w(history::WriterConfig{db_path});
        w.open();
        w.start();
        history::JobRecord rec;
        rec.name = "benchmark";
        rec.products = {{"Capalo", 1.2, "l/ha"}};
        const std::int64_t t0_ms = 1796000000000;
        w.job_start(rec, t0_ms);
        std::vector<history::PositionRow> rows;
        double rate = 200.0;
        std::uint32_t prev_sections = 0;  // the strip to a position has the last one's sections
        double prev_rate_lha = 0.0, volume_l = 0.0;
        for (std::int64_t i = 0; i < n; ++i) {
            const double d = static_cast<double>(i) / hz * speed_kmh / 3.6;
            const record::TrackPoint p = record::track_point(track, d);
            const record::LatLon g = proj.to_geo(p.pose.at);
            rate = std::clamp(rate * (1.0 + wander(rng)), 180.0, 220.0);
            history::PositionRow r;
            r.t_ms = t0_ms +
                     static_cast<std::int64_t>(std::llround(static_cast<double>(i) * 1000.0 / hz));
            r.fix = 3;
            r.lat_deg = g.lat_deg;
            r.lon_deg = g.lon_deg;
            r.track_deg = p.pose.heading_deg;
            r.speed_kmh = speed_kmh;
            r.sections = p.in_turn ? 0u : 0x3Fu;
            r.target_rate_lha = 200.0;
            r.actual_rate_lha = rate;
            rows.push_back(r);
            const auto c0 = clock_type::now();
            const double swept_before_m2 = cov.swept_m2();
            cov.move_to({proj.to_local(g), p.pose.heading_deg}, prev_sections);
            coverage_s += seconds_since(c0);
            volume_l += (cov.swept_m2() - swept_before_m2) / 1e4 * prev_rate_lha;
            prev_sections = r.sections;
            prev_rate_lha = rate;
            if (rows.size() >= 2500) {
                w.add_positions(rows);
                w.flush(60.0);
                rows.clear();
            }
        }
        w.add_positions(rows);
        const std::int64_t end_ms = t0_ms + static_cast<std::int64_t>(opt.hours * 3600e3);
        w.job_coverage({cov.sprayed_m2() / 1e4, cov.overlap_m2() / 1e4, cov.gaps_m2() / 1e4, volume_l},
                       end_ms);
        w.job_stop(t0_ms + static_cast<std::int64_t>(opt.hours * 3600e3));
        w.stop();
    }
    // The export: read back, strips, GeoJSON to a file.
    const std::string out = dir + "/job.geojson";
    const auto e0 = clock_type::now();
    const std::clock_t cpu0 = std::clock();
    history::Db db = history::open_read_only(db_path);
    const record::JobData job = record::load_job(db, 1);
    const record::AsApplied map = record::as_applied(job);
    {
        std::ofstream file(out, std::ios::binary);
        record::write_geojson(job, map, file);  // a Feature at a time, as sprayctl writes it
        file << '\n';
    }
    const double export_s = seconds_since(e0);
    const double export_cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const auto geojson_bytes = fs::file_size(out);
    // The ISOXML export as sprayctl makes it: read back, strips, task data zipped.
    const std::string zip = dir + "/job.zip";
    const auto x0 = clock_type::now();
    const std::clock_t xcpu0 = std::clock();
    {
        history::Db xdb = history::open_read_only(db_path);
        const record::JobData xjob = record::load_job(xdb, 1);
        record::write_isoxml(xjob, record::as_applied(xjob), zip);
    }
    const double isoxml_s = seconds_since(x0);
    const double isoxml_cpu_s = static_cast<double>(std::clock() - xcpu0) / CLOCKS_PER_SEC;
    const auto isoxml_bytes = fs::file_size(zip);
    const ExportFigures shp = time_shapefile(db_path, dir), report = time_report(db_path, dir);
    const auto db_bytes = fs::file_size(db_path);
    nlohmann::json j = {{"hours", opt.hours},
                        {"positions", job.positions.size()},
                        {"coverage_us_per_position", coverage_s / static_cast<double>(n) * 1e6},
                        {"sprayed_ha", cov.sprayed_m2() / 1e4},
                        {"geometry_faults", cov.geometry_faults()},
                        {"db_bytes", db_bytes},
                        {"geojson_s", export_s},
                        {"geojson_cpu_s", export_cpu_s},
                        {"geojson_bytes", geojson_bytes},
                        {"geojson_features", map.strips.size()},
                        {"isoxml_s", isoxml_s},
                        {"isoxml_cpu_s", isoxml_cpu_s},
                        {"isoxml_bytes", isoxml_bytes},
                        {"shapefile_s", shp.wall_s},
                        {"shapefile_cpu_s", shp.cpu_s},
                        {"shapefile_bytes", shp.bytes},
                        {"report_s", report.wall_s},
                        {"report_cpu_s", report.cpu_s},
                        {"report_bytes", report.bytes}};
    if (opt.json) {
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::printf("job of %.1f h at 5 Hz: %zu positions, %.1f ha sprayed, database %.1f MB\n",
                    opt.hours, job.positions.size(), cov.sprayed_m2() / 1e4,
                    static_cast<double>(db_bytes) / 1e6);
        std::printf("coverage: %.1f us per position (%.2f s for the job), %llu geometry faults\n",
                    coverage_s / static_cast<double>(n) * 1e6, coverage_s,
                    static_cast<unsigned long long>(cov.geometry_faults()));
        std::printf("export geojson: %.2f s (%.2f s of CPU), %.1f MB, %zu features\n", export_s,
                    export_cpu_s, static_cast<double>(geojson_bytes) / 1e6, map.strips.size());
        std::printf("export isoxml: %.2f s (%.2f s of CPU), %.1f MB zipped\n", isoxml_s,
                    isoxml_cpu_s, static_cast<double>(isoxml_bytes) / 1e6);
        std::printf("export shapefile: %.2f s (%.2f s of CPU), %.1f MB (.shp .shx .dbf .prj)\n",
                    shp.wall_s, shp.cpu_s, static_cast<double>(shp.bytes) / 1e6);
        std::printf("export report: %.2f s (%.2f s of CPU), %.1f MB of HTML\n", report.wall_s,
                    report.cpu_s, static_cast<double>(report.bytes) / 1e6);
    }
    if (own_dir) fs::remove_all(dir);
    return 0;
}

}  // namespace sprayd::bench
