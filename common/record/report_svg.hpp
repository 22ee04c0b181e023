// The drawings of a job's report (docs/RECORD.md), as inline SVG: the coverage map coloured by
// applied rate, north up, with a scale bar in metres; its legend; and the rate error's
// histogram.
#pragma once

#include <string>
#include <vector>

#include "record/as_applied.hpp"
#include "record/report_stats.hpp"

namespace sprayd::record {

/// The strips in the job's metric plane (1 unit = 1 m, north up), one path per rate class,
/// a scale bar and a north arrow below them. "" when there are no strips.
std::string coverage_map_svg(const AsApplied& map, const std::vector<RateClass>& classes);

/// A swatch and the range of each class, L/ha.
std::string legend_svg(const std::vector<RateClass>& classes);

/// Bars of the share of the area in each bin of the rate error, %.
std::string histogram_svg(const Histogram& h);

/// The length of the scale bar for a map `extent_m` wide: 1, 2 or 5 x 10^n m, about a fifth.
double scale_bar_m(double extent_m);

}  // namespace sprayd::record
