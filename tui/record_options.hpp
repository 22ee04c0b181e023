// `sprayctl job start NAME`'s record options (docs/RECORD.md): --field, --crop,
// --product NAME:DOSE[:UNIT] (repeatable), --operator, --water-lha, --note.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sprayd::tui {

struct JobRecordOptions {
    std::string field, crop, operator_name, note;
    std::vector<std::string> products;
    std::optional<double> water_lha;
};

void add_job_record_options(CLI::App* job, JobRecordOptions& opt);

/// The product of one --product: {"name", "dose", "unit"}; throws Usage when it is not
/// NAME:DOSE[:UNIT] with a dose above 0.
nlohmann::json parse_product(const std::string& arg);

/// Puts the options given into a `job start` request.
void put_job_record(const JobRecordOptions& opt, nlohmann::json& req);

}  // namespace sprayd::tui
