// The figures of a job's report (docs/RECORD.md) from its as-applied strips: the applied rate
// against the target, weighted by the area each strip covers; the rate error's histogram;
// and the classes of applied rate the map is coloured by.
#pragma once

#include <string>
#include <vector>

#include "record/as_applied.hpp"

namespace sprayd::record {

struct RateStats {
    double area_m2 = 0.0;          // of the strips with a target (each strip counted once)
    double applied_mean_lha = 0.0, applied_sd_lha = 0.0;
    double target_mean_lha = 0.0;
    double error_mean_pct = 0.0, error_sd_pct = 0.0;  // (applied - target) / target
    double within_5pct_share = 0.0;                    // of the area, 0..1
};

/// Area-weighted over the strips whose target is above 0; zeros when there are none.
RateStats rate_stats(const AsApplied& map);

struct Histogram {
    double from_pct = 0.0, bin_pct = 1.0;  // bin i covers [from + i bin, from + (i + 1) bin)
    std::vector<double> share;             // of the area, 0..1; the end bins hold what is beyond
};

/// The rate error's distribution by area, in at most 24 bins of 0.5, 1, 2, 5 or 10 %,
/// symmetric about 0 and wide enough for 99 % of the area.
Histogram error_histogram(const AsApplied& map);

struct RateClass {
    double from_lha = 0.0, to_lha = 0.0;  // [from, to); the last class includes its end
    std::string colour;                   // "#rrggbb"
    bool open_below = false, open_above = false;  // an end class that holds the rates beyond it
};

/// At most 7 classes of applied rate of a round width covering the rates of 90 % of the area
/// (the 5th to the 95th percentile by area), each with its colour (a perceptually even ramp, dark
/// blue to yellow); the end classes hold the rest, so that a start-up strip at ten times the
/// rate does not squeeze the field into one colour.
std::vector<RateClass> rate_classes(const AsApplied& map);
/// The class of `rate_lha` (the first or last beyond them).
std::size_t class_of(const std::vector<RateClass>& classes, double rate_lha);

}  // namespace sprayd::record
