#include "record/report.hpp"

#include <cstdarg>
#include <cstdio>
#include <ctime>

#include "record/report_stats.hpp"
#include "record/report_svg.hpp"

namespace sprayd::record {

namespace {
// Screen: a centred column; print: A4, colours kept, no section split across pages.
constexpr const char* kCss = R"css(
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; color: #1a1a1a; margin: 0;
       background: #fff; font-size: 14px; line-height: 1.35;
       -webkit-print-color-adjust: exact; print-color-adjust: exact; }
main { max-width: 960px; margin: 0 auto; padding: 24px 28px; }
h1 { font-size: 24px; margin: 0 0 2px; }
h2 { font-size: 16px; margin: 22px 0 8px; padding-bottom: 3px; border-bottom: 2px solid #2c3e50; }
.sub { color: #555; margin: 0 0 12px; }
.cols { display: flex; gap: 28px; flex-wrap: wrap; }
.cols > div { flex: 1 1 400px; }
table { border-collapse: collapse; width: 100%; }
th, td { text-align: left; padding: 3px 8px 3px 0; vertical-align: top; border-bottom: 1px solid #e4e4e4; }
th { font-weight: 600; color: #444; white-space: nowrap; width: 1%; }
table.log th { width: auto; border-bottom: 1px solid #999; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.mapbox { display: flex; gap: 16px; align-items: flex-start; }
svg.map { flex: 1 1 auto; width: 100%; max-height: 620px; border: 1px solid #ccc; background: #fafafa; }
svg.legend { flex: 0 0 190px; }
svg.histogram { width: 100%; max-width: 640px; }
.none { color: #666; font-style: italic; }
footer { margin-top: 24px; color: #777; font-size: 11px; }
@media print {
  @page { size: A4; margin: 12mm; }
  body { font-size: 10pt; }
  main { max-width: none; padding: 0; }
  section { break-inside: avoid; }
  svg.map { max-height: 150mm; }
  table.log { font-size: 8.5pt; }
}
)css";

__attribute__((format(printf, 1, 2))) std::string fmt(const char* f, ...) {
    char buf[256];
    va_list ap;
    va_start(ap, f);
    std::vsnprintf(buf, sizeof buf, f, ap);
    va_end(ap);
    return buf;
}

std::string row(const std::string& name, const std::string& html_value) {
    return "<tr><th>" + name + "</th><td>" + html_value + "</td></tr>\n";
}
std::string opt_row(const std::string& name, const std::optional<std::string>& v) {
    return row(name, v ? html_escape(*v) : "<span class=\"none\">not given</span>");
}

std::string duration_text(std::int64_t ms) {
    const std::int64_t s = ms / 1000;
    return fmt("%lld h %02lld min %02lld s", static_cast<long long>(s / 3600),
               static_cast<long long>(s / 60 % 60), static_cast<long long>(s % 60));
}

std::string record_table(const JobData& job) {
    const auto& r = job.record;
    std::string out = "<table>\n";
    out += row("Job", fmt("%lld", static_cast<long long>(job.id)) + " &#8212; " + html_escape(r.name));
    out += opt_row("Field", r.field);
    out += opt_row("Crop", r.crop);
    std::string products;
    for (const auto& p : r.products)
        products += (products.empty() ? "" : "<br>") + html_escape(p.name) + ": " +
                    fmt("%g ", p.dose) + html_escape(p.unit);
    out += row("Products", products.empty() ? "<span class=\"none\">none given</span>" : products);
    out += opt_row("Operator", r.operator_name);
    out += row("Water", r.water_lha ? fmt("%g L/ha", *r.water_lha)
                                    : std::string("<span class=\"none\">not given</span>"));
    out += opt_row("Note", r.note);
    out += row("Started", local_time_with_zone(job.started_ms));
    out += row("Stopped", job.stopped_ms ? local_time_with_zone(*job.stopped_ms)
                                         : std::string("<span class=\"none\">still running</span>"));
    out += row("Duration", duration_text(job_end_ms(job) - job.started_ms));
    out += row("Boom", fmt("%d sections, %g m", job.boom.sections(), job.boom.width_m()));
    return out + "</table>\n";
}

std::string totals_table(const JobData& job, const AsApplied& map) {
    const RateStats s = rate_stats(map);
    std::size_t lost = 0;
    for (const auto& p : job.positions)
        if (p.fix < 2 || !p.lat_deg || !p.lon_deg) ++lost;
    std::string out = "<table>\n";
    out += row("Area sprayed", "<span id=\"area\">" + fmt("%.3f ha", job.area_ha) + "</span>");
    if (job.overlap_ha)
        out += row("Overlap", "<span id=\"overlap\">" + fmt("%.3f ha", *job.overlap_ha) + "</span>" +
                                  (job.area_ha > 0 ? fmt(" (%.1f %% of the area)",
                                                         *job.overlap_ha / job.area_ha * 100.0)
                                                   : std::string()));
    if (job.gaps_ha)
        out += row("Gaps inside the field", "<span id=\"gaps\">" + fmt("%.3f ha", *job.gaps_ha) + "</span>");
    out += row("Volume", "<span id=\"volume\">" + fmt("%.1f L", job.volume_l) + "</span>" +
                             (job.area_ha > 0 ? fmt(" (%.1f L/ha)", job.volume_l / job.area_ha)
                                              : std::string()));
    if (s.area_m2 > 0) {
        out += row("Applied rate", fmt("mean %.1f L/ha, spread (s.d.) %.1f L/ha", s.applied_mean_lha,
                                       s.applied_sd_lha));
        out += row("Target rate", fmt("mean %.1f L/ha", s.target_mean_lha));
        out += row("Rate error", fmt("mean %+.2f %%, spread (s.d.) %.2f %%; within &#177;5 %% on "
                                     "%.1f %% of the area",
                                     s.error_mean_pct, s.error_sd_pct, s.within_5pct_share * 100.0));
    }
    out += row("Positions", fmt("%zu (%zu without a fix)", job.positions.size(), lost));
    out += row("Strips", fmt("%zu", map.strips.size()));
    return out + "</table>\n";
}
}  // namespace

namespace {
std::string map_section(const AsApplied& map) {
    const auto classes = rate_classes(map);
    const std::string svg = coverage_map_svg(map, classes);
    if (svg.empty())
        return "<p class=\"none\">No strip was sprayed with a fix: there is no map.</p>\n";
    return "<div class=\"mapbox\">\n" + svg + "<div><b>Applied rate</b><br>" +
           legend_svg(classes) + "</div>\n</div>\n";
}

std::string histogram_section(const AsApplied& map) {
    const Histogram h = error_histogram(map);
    double any = 0.0;
    for (const double s : h.share)
        any += s;
    if (any <= 0.0) return "<p class=\"none\">No strip had a target rate.</p>\n";
    return histogram_svg(h);
}

std::string alarms_table(const JobLog& log) {
    if (log.alarms.empty()) return "<p class=\"none\">No alarm during the job.</p>\n";
    std::string out =
        "<table class=\"log\"><tr><th>Raised</th><th>Cleared</th><th>Alarm</th><th>Message</th></tr>\n";
    for (const auto& a : log.alarms) {
        std::string cleared = a.cleared_ms ? local_time_with_zone(*a.cleared_ms) : "still up";
        if (a.cleared_by) cleared += " by " + html_escape(*a.cleared_by);
        out += "<tr><td>" + local_time_with_zone(a.raised_ms) + "</td><td>" + cleared + "</td><td>" +
               html_escape(a.code) + "</td><td>" + html_escape(a.message) + "</td></tr>\n";
    }
    return out + "</table>\n";
}

std::string events_table(const JobLog& log) {
    if (log.events.empty()) return "<p class=\"none\">No event during the job.</p>\n";
    std::string out = "<table class=\"log\"><tr><th>Time</th><th>Event</th><th>By</th><th>From</th>"
                      "<th>To</th><th>Note</th></tr>\n";
    auto cell = [](const std::optional<std::string>& v) {
        return "<td>" + (v ? html_escape(*v) : std::string()) + "</td>";
    };
    for (const auto& e : log.events)
        out += "<tr><td>" + local_time_with_zone(e.t_ms) + "</td><td>" + html_escape(e.kind) +
               "</td><td>" + html_escape(e.actor) + "</td>" + cell(e.old_value) + cell(e.new_value) +
               cell(e.note) + "</tr>\n";
    out += "</table>\n";
    if (log.events_left_off > 0)
        out += fmt("<p class=\"none\">and %zu more events (sprayctl export --table events lists "
                   "them all).</p>\n",
                   log.events_left_off);
    return out;
}
}  // namespace

std::string local_time_with_zone(std::int64_t t_ms) {
    const auto t = static_cast<std::time_t>(t_ms / 1000);
    std::tm tm{};
    if (localtime_r(&t, &tm) == nullptr) return fmt("%lld ms since 1970 UTC", static_cast<long long>(t_ms));
    char text[40];
    std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &tm);
    const long off_min = tm.tm_gmtoff / 60, a = off_min < 0 ? -off_min : off_min;
    return fmt("%s %s (%c%02ld:%02ld)", text, tm.tm_zone ? tm.tm_zone : "", off_min < 0 ? '-' : '+',
               a / 60, a % 60);
}

std::string html_escape(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&#39;"; break;
            default: out += c;
        }
    }
    return out;
}

std::string job_report_html(const JobData& job, const AsApplied& map, const JobLog& log,
                            std::int64_t written_ms) {
    const std::string title = "Spray record: job " + std::to_string(job.id) + ", " + html_escape(job.record.name);
    std::string sub;
    if (job.record.field) sub += html_escape(*job.record.field);
    if (job.record.crop) sub += (sub.empty() ? "" : " &#183; ") + html_escape(*job.record.crop);
    sub += (sub.empty() ? "" : " &#183; ") + local_time_with_zone(job.started_ms);
    std::string out;
    out.reserve(4096 + map.strips.size() * 130);
    out += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
           "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
           title + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n<main>\n";
    out += "<h1>" + title + "</h1>\n<p class=\"sub\">" + sub + "</p>\n";
    out += "<div class=\"cols\">\n<div><section><h2>Record</h2>\n" + record_table(job) +
           "</section></div>\n<div><section><h2>Totals</h2>\n" + totals_table(job, map) +
           "</section></div>\n</div>\n";
    out += "<section><h2>Coverage map</h2>\n" + map_section(map) + "</section>\n";
    out += "<section><h2>Rate error</h2>\n" + histogram_section(map) + "</section>\n";
    out += "<section><h2>Alarms</h2>\n" + alarms_table(log) + "</section>\n";
    out += "<section><h2>Events</h2>\n" + events_table(log) + "</section>\n";
    out += "<footer>Written by sprayd on " + local_time_with_zone(written_ms) +
           ". Areas and volume as the history holds them; the map and the rates from the "
           "stored positions, weighted by area.</footer>\n</main>\n</body>\n</html>\n";
    return out;
}

}  // namespace sprayd::record
