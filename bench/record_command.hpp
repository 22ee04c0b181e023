// `spraybench record`: the spray record's figures on a real SQLite file: a job of `hours` at
// 5 Hz on a field track (10 km/h, 24 m boom, all sections open, the applied rate wandering a
// few percent), the coverage's cost per position, and the job's export to each format built so
// far (GeoJSON, shapefile, the HTML report): time and size.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace sprayd::bench {

struct RecordOptions {
    double hours = 10.0;
    unsigned seed = 1;
    std::string dir;  // where the files go (default: a temporary directory)
    bool json = false;
};

void add_record_command(CLI::App& app, RecordOptions& opt);
int run_record(const RecordOptions& opt);

}  // namespace sprayd::bench
