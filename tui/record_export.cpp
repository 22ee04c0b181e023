#include "record_export.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "history/schema.hpp"
#include "record/as_applied.hpp"
#include "record/isoxml.hpp"
#include "record/job_data.hpp"
#include "usage_error.hpp"

namespace sprayd::tui {

void add_job_export_option(CLI::App* export_cmd, CLI::Option* table, JobExportOptions& opt) {
    export_cmd
        ->add_option(
            "--job", opt.job,
            "A job's record from the history file (--db): --format geojson, its as-applied "
            "map; --format isoxml, ISO 11783-10 task data zipped (needs -o FILE.zip)")
        ->excludes(table);
}

int run_job_export(const JobExportOptions& opt, const std::string& format, const std::string& db,
                   const std::string& output) {
    if (format != "geojson" && format != "isoxml")
        throw Usage("--format: \"" + format +
                    "\" is not a job format; a job is written as geojson or isoxml");
    if (format == "isoxml" && output.empty())
        throw Usage("--format isoxml writes a zip file: give it with -o FILE.zip");
    if (db.empty())
        throw Usage("--job needs --db FILE: a job's map is read straight from the history file");
    const auto t0 = std::chrono::steady_clock::now();
    try {
        history::Db d = history::open_read_only(db);
        const record::JobData job = record::load_job(d, *opt.job);
        const record::AsApplied map = record::as_applied(job);
        if (format == "isoxml") {
            record::write_isoxml(job, map, output);
        } else if (const std::string text = record::geojson(job, map).dump(); output.empty()) {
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
