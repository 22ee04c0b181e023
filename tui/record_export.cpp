#include "record_export.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "client.hpp"
#include "history/schema.hpp"
#include "record/as_applied.hpp"
#include "record/isoxml.hpp"
#include "record/job_data.hpp"
#include "record/report.hpp"
#include "record/report_log.hpp"
#include "record/shapefile.hpp"
#include "record_fetch.hpp"
#include "usage_error.hpp"

namespace sprayd::tui {

namespace {
// The stream to write to: the file, or standard output for "" and "-".
class Output {
  public:
    explicit Output(const std::string& path) : path_(path == "-" ? "" : path) {
        if (!path_.empty()) {
            file_.open(path_, std::ios::binary | std::ios::trunc);
            if (!file_) throw std::runtime_error("cannot write " + path_);
        }
    }
    std::ostream& stream() { return path_.empty() ? std::cout : file_; }
    void finish() {
        stream().flush();
        if (!stream()) throw std::runtime_error("writing " + where() + " failed (disk full?)");
    }
    std::string where() const { return path_.empty() ? "standard output" : path_; }

  private:
    std::string path_;
    std::ofstream file_;
};

void write_geojson_file(const record::JobData& job, const std::string& output) {
    const record::AsApplied map = record::as_applied(job);
    Output out(output);
    record::write_geojson(job, map, out.stream());
    out.stream() << '\n';
    out.finish();
    std::fprintf(stderr, "sprayctl export: job %lld, %zu strips from %zu positions to %s",
                 static_cast<long long>(job.id), map.strips.size(), job.positions.size(),
                 out.where().c_str());
}
void write_isoxml_file(const record::JobData& job, const std::string& output) {
    const record::AsApplied map = record::as_applied(job);
    record::write_isoxml(job, map, output);
    std::fprintf(stderr, "sprayctl export: job %lld, ISO 11783-10 task data of %zu positions to %s",
                 static_cast<long long>(job.id), job.positions.size(), output.c_str());
}
void write_shapefile_files(const record::JobData& job, const std::string& output) {
    const record::AsApplied map = record::as_applied(job);
    const record::ShapefilePaths p = record::write_shapefile(job, map, output);
    std::fprintf(stderr, "sprayctl export: job %lld, %zu strips from %zu positions to %s",
                 static_cast<long long>(job.id), map.strips.size(), job.positions.size(),
                 p.shp.c_str());
}
void write_report_file(const record::JobData& job, const std::string& output) {
    const record::AsApplied map = record::as_applied(job);
    const auto now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    Output out(output);
    out.stream() << record::job_report_html(job, map, record::job_log(job), now_ms) << '\n';
    out.finish();
    std::fprintf(stderr, "sprayctl export: job %lld, the report of %zu positions to %s",
                 static_cast<long long>(job.id), job.positions.size(), out.where().c_str());
}
// The format dispatch: one writer per format, each given the job as the history holds it.
struct JobFormat {
    const char* name;
    void (*write)(const record::JobData& job, const std::string& output);
    const char* needs_file;  // why it cannot go to standard output, or nullptr
};
constexpr JobFormat kJobFormats[] = {
    {"geojson", write_geojson_file, nullptr},
    {"isoxml", write_isoxml_file, "--format isoxml writes a zip file: give it with -o FILE.zip"},
    {"shapefile", write_shapefile_files,
     "--format shapefile needs -o PATH: a .shp file (its .shx, .dbf and .prj go beside it) or a "
     "directory"},
    {"report", write_report_file, nullptr},
};

const JobFormat& job_format(const std::string& name) {
    std::string names;
    for (const auto& f : kJobFormats) {
        if (name == f.name) return f;
        names += (names.empty() ? "" : ", ") + std::string(f.name);
    }
    throw Usage("--format: \"" + name + "\" is not a job format; a job is written as one of " +
                names + " (--format geojson)");
}
}  // namespace

void add_job_export_option(CLI::App* export_cmd, CLI::Option* table, JobExportOptions& opt) {
    export_cmd
        ->add_option("--job", opt.job,
                     "A job's record, through sprayd or from --db: --format geojson, its as-applied "
                     "map; isoxml, ISO 11783-10 task data zipped (needs -o FILE.zip); shapefile, the "
                     "same map (needs -o); report, one printable HTML page")
        ->excludes(table);
}

void write_job(const record::JobData& job, const std::string& format, const std::string& output) {
    job_format(format).write(job, output);
}

int run_job_export(const JobExportOptions& opt, const std::string& format, const std::string& db,
                   const std::string& output, const std::string& socket, bool progress) {
    const JobFormat& writer = job_format(format);  // before anything is read
    if (writer.needs_file != nullptr && (output.empty() || output == "-")) throw Usage(writer.needs_file);
    const auto t0 = std::chrono::steady_clock::now();
    try {
        record::JobData job;
        if (db.empty()) {
            job = fetch_job(socket, *opt.job, progress || ::isatty(2) != 0);
        } else {
            history::Db d = history::open_read_only(db);
            job = record::load_job(d, *opt.job);
        }
        writer.write(job, output);
        std::fprintf(stderr, " in %.2f s\n",
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        return 0;
    } catch (const Usage&) {
        throw;
    } catch (const ConnectError&) {
        throw;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sprayctl export: %s\n", e.what());
        return 1;
    }
}

}  // namespace sprayd::tui
