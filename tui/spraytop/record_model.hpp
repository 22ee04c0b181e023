// What spraytop's field view knows of the job (docs/RECORD.md): the running job's record and
// totals and the position from `status`, and the coverage picture from `job_map`. Pure.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sprayd::spraytop {

struct JobDetail {
    std::string name, started, field, crop, operator_name, area_from;
    double area_ha = 0.0, volume_l = 0.0;
    std::optional<double> overlap_ha, gaps_ha, water_lha;
    std::vector<std::string> products;  // "Capalo 1.2 l/ha"
};

struct PositionView {
    bool known = false;       // status has a position (a source is configured)
    std::string fix = "none";  // "none", "2d", "3d"
    double lat_deg = 0.0, lon_deg = 0.0;
    std::optional<double> hdop;
    std::optional<int> satellites;
};

/// The coverage picture as job_map gives it: cells of `cell_m`, row 0 the northern.
struct JobMapView {
    bool received = false;
    int cols = 0, rows = 0;
    double cell_m = 1.0, west_m = 0.0, south_m = 0.0;
    std::vector<std::string> cells;  // hex, four cells a digit
    bool has_position = false;
    double x_m = 0.0, y_m = 0.0, heading_deg = 0.0;
    bool job_running = false;
    /// Whether the cell at column `col` (from the west) and row `row` (from the north) is sprayed.
    bool at(int col, int row) const;
};

struct RecordView {
    std::optional<JobDetail> job;
    PositionView position;
    JobMapView map;
};

void apply_record_status(RecordView& view, const nlohmann::json& status);
void apply_job_map(RecordView& view, const nlohmann::json& reply);

}  // namespace sprayd::spraytop
