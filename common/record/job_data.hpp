// A job as the history holds it, read back for its exports (docs/RECORD.md): the record
// fields, the products and the positions in time order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "history/job_record.hpp"
#include "history/sqlite.hpp"
#include "record/boom_geometry.hpp"

namespace sprayd::record {

struct JobData {
    std::int64_t id = 0;
    history::JobRecord record;
    std::int64_t started_ms = 0;
    std::optional<std::int64_t> stopped_ms;
    double area_ha = 0.0, volume_l = 0.0;
    std::optional<double> overlap_ha, gaps_ha;
    BoomGeometry boom;  // as the job was sprayed (the stored record), else the default
    std::vector<history::PositionRow> positions;
};

/// Reads job `id`; throws std::runtime_error naming the job when there is no such job.
JobData load_job(history::Db& db, std::int64_t id);

}  // namespace sprayd::record
