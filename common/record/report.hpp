// A job's report (docs/RECORD.md): one self-contained, printable HTML page with the record
// (job, field, crop, products and doses, operator, water, note, start and stop in local
// time), the totals, the coverage map coloured by applied rate, the rate error's histogram
// and the alarms and events during the job. Inline CSS and SVG only: nothing is fetched.
#pragma once

#include <cstdint>
#include <string>

#include "record/as_applied.hpp"
#include "record/job_data.hpp"
#include "record/report_log.hpp"

namespace sprayd::record {

/// The page. Times are local (the TZ environment, as the C library reads it) with their
/// zone; `written_ms` is when the report was made (shown at its foot).
std::string job_report_html(const JobData& job, const AsApplied& map, const JobLog& log,
                            std::int64_t written_ms);

/// Milliseconds since 1970 as local time with the zone's name and offset,
/// "2026-12-13 09:12:45 CET (+01:00)".
std::string local_time_with_zone(std::int64_t t_ms);

/// `text` with & < > " ' as HTML character references.
std::string html_escape(const std::string& text);

}  // namespace sprayd::record
