// What a job's record holds beside its name and times (docs/RECORD.md): the field, crop and
// operator, the products and their doses, the water rate and a note, and the boom it was
// sprayed with; and the rows of positions kept while it runs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sprayd::history {

struct Product {
    std::string name;
    double dose = 0.0;
    std::string unit = "l/ha";
};

struct JobRecord {
    std::string name;
    std::optional<std::string> field, crop, operator_name, note;
    std::optional<double> water_lha;
    std::vector<Product> products;
    std::optional<std::string> boom;  // the boom's geometry as JSON (section widths, antenna)
};

/// A job's totals from its coverage: they replace the speed x width estimate once given.
struct CoverageTotals {
    double area_ha = 0.0, overlap_ha = 0.0, gaps_ha = 0.0, volume_l = 0.0;
};

/// One position while a job runs: with a fix (fix 2 or 3, as gpsd's mode), or fix 0 and no
/// coordinates where the fix was lost (the gap is marked, nothing is invented).
struct PositionRow {
    std::int64_t t_ms = 0;
    int fix = 0;
    std::optional<double> lat_deg, lon_deg, alt_m, track_deg, speed_kmh, hdop;
    std::optional<int> satellites;
    std::uint32_t sections = 0;
    double target_rate_lha = 0.0, actual_rate_lha = 0.0;
};

}  // namespace sprayd::history
