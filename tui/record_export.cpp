#include "record_export.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "history/schema.hpp"
#include "record/as_applied.hpp"
#include "record/job_data.hpp"
#include "record/report.hpp"
#include "record/shapefile.hpp"
#include "usage_error.hpp"

namespace sprayd::tui {

namespace {
std::int64_t now_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}
}  // namespace

void add_job_export_option(CLI::App* export_cmd, CLI::Option* table, JobExportOptions& opt) {
    export_cmd
        ->add_option("--job", opt.job, "A job's as-applied map or report (with --format geojson, shapefile or report, and --db)")
        ->excludes(table);
}

int run_job_export(const JobExportOptions& opt, const std::string& format, const std::string& db,
                   const std::string& output) {
    if (format != "geojson" && format != "shapefile" && format != "report")
        throw Usage("--format: \"" + format +
                    "\" is not a job format; a job is written as geojson, shapefile or report");
    if (format == "shapefile" && output.empty())
        throw Usage("--format shapefile needs -o PATH: a .shp file (its .shx, .dbf and .prj go "
                    "beside it) or a directory");
    if (db.empty())
        throw Usage("--job needs --db FILE: a job's map is read straight from the history file");
    const auto t0 = std::chrono::steady_clock::now();
    try {
        history::Db d = history::open_read_only(db);
        const record::JobData job = record::load_job(d, *opt.job);
        const record::AsApplied map = record::as_applied(job);
        const std::string text =
            format == "report"
                ? record::job_report_html(job, map, record::load_job_log(d, job), now_ms())
            : format == "geojson" ? record::geojson(job, map).dump()
                                  : std::string();
        if (format == "shapefile") {
            record::write_shapefile(job, map, output);
        } else if (output.empty()) {
            std::cout << text << '\n';
        } else {
            std::ofstream out(output, std::ios::binary);
            out << text << '\n';
            if (!out) {
                std::fprintf(stderr, "sprayctl export: cannot write %s\n", output.c_str());
                return 1;
            }
        }
        std::fprintf(stderr,
                     "sprayctl export: job %lld, %zu strips from %zu positions%s%s in %.2f s\n",
                     static_cast<long long>(job.id), map.strips.size(), job.positions.size(),
                     output.empty() ? "" : " to ", output.c_str(),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sprayctl export: %s\n", e.what());
        return 1;
    }
}

}  // namespace sprayd::tui
