// A job in a real history file for the export tests (test_shapefile, test_report): written as
// the daemon writes it (history::Writer), its totals from the coverage fed as the daemon feeds
// it. Three rows of 100 m at 10 km/h and 5 Hz on a heading of 30 degrees, 22 m apart with the
// 24 m boom (2 m of overlap between rows), the turns unsprayed; row 1 at 180, row 2 at 200 and
// row 3 at 220 L/ha against a target of 200; the fix lost for 2 s in row 2. Alarms and events
// before, during and after it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "history/writer.hpp"
#include "record/coverage.hpp"
#include "record/field_track.hpp"

namespace sprayd::testing {

struct FixtureJob {
    std::int64_t t0_ms = 1796000000000;  // 2026-11-30T00:53:20Z
    std::int64_t end_ms = 0;
    double area_ha = 0.0, overlap_ha = 0.0, gaps_ha = 0.0, volume_l = 0.0;
    double swept_m2 = 0.0;  // every strip's area added up
    double row_rate_lha[3] = {180.0, 200.0, 220.0};
};

inline FixtureJob write_fixture_job(const std::string& db_path) {
    using namespace sprayd;
    FixtureJob f;
    record::FieldTrack track;
    track.start = {48.1, 11.5};
    track.heading_deg = 30.0;
    track.row_length_m = 100.0;
    track.rows = 3;
    track.row_spacing_m = 22.0;
    const record::LocalProjection proj(track.start);
    const record::BoomGeometry boom;
    record::Coverage cov(boom);
    const double hz = 5.0, speed_kmh = 10.0;
    const auto n = static_cast<std::int64_t>(track.length_m() / (speed_kmh / 3.6) * hz) + 1;
    history::Writer w(history::WriterConfig{db_path});
    w.open();
    w.start();
    w.alarm_raised("supply_low", f.t0_ms - 60000, "before the job: must not be in its report");
    w.alarm_cleared("supply_low", f.t0_ms - 30000);
    history::JobRecord rec;
    rec.name = "north <headland> & co";
    rec.field = "Achterveld 3";
    rec.crop = "winter wheat";
    rec.operator_name = "alice";
    rec.water_lha = 200.0;
    rec.note = "wind 2 m/s from the west";
    rec.products = {{"Capalo", 1.2, "l/ha"}, {"Ammonium sulphate", 2.5, "kg/ha"}};
    w.job_start(rec, f.t0_ms);
    std::vector<history::PositionRow> rows;
    auto at = [&](std::int64_t i) {
        return record::track_point(track, static_cast<double>(i) / hz * speed_kmh / 3.6);
    };
    std::uint32_t prev_sections = 0;
    double prev_rate_lha = 0.0;
    for (std::int64_t i = 0; i < n; ++i) {
        const record::TrackPoint p = at(i), next = at(i + 1);
        history::PositionRow r;
        r.t_ms = f.t0_ms + i * 200;
        const bool lost = r.t_ms >= f.t0_ms + 50000 && r.t_ms < f.t0_ms + 52000;  // in row 2
        // Open only on straight steps, so that every sprayed step covers the same ground.
        r.sections = !p.in_turn && !next.in_turn && !p.finished && !next.finished ? 0x3Fu : 0u;
        r.target_rate_lha = 200.0;
        r.actual_rate_lha = r.sections ? f.row_rate_lha[p.row] : 0.0;
        if (lost) {
            r.fix = 0;
            cov.lift();
        } else {
            const record::LatLon g = proj.to_geo(p.pose.at);
            r.fix = 3;
            r.lat_deg = g.lat_deg;
            r.lon_deg = g.lon_deg;
            r.track_deg = p.pose.heading_deg;
            r.speed_kmh = speed_kmh;
            r.hdop = 0.9;
            r.satellites = 11;
            const double before_m2 = cov.swept_m2();
            cov.move_to({proj.to_local(g), p.pose.heading_deg}, prev_sections);
            f.volume_l += (cov.swept_m2() - before_m2) / 1e4 * prev_rate_lha;
        }
        prev_sections = lost ? 0u : r.sections;
        prev_rate_lha = r.actual_rate_lha;
        rows.push_back(r);
        if (i == n / 3) w.add_event({r.t_ms, "mode", "alice", "pressure", "rate", std::nullopt});
        if (i == n / 2) w.alarm_raised("pressure_low", r.t_ms, "pressure 1.2 bar, below 1.5 bar");
        if (i == 2 * n / 3) w.alarm_cleared("pressure_low", r.t_ms);
    }
    f.end_ms = rows.back().t_ms;
    f.area_ha = cov.sprayed_m2() / 1e4;
    f.overlap_ha = cov.overlap_m2() / 1e4;
    f.swept_m2 = cov.swept_m2();
    f.gaps_ha = cov.gaps_m2() / 1e4;
    w.add_positions(rows);
    w.job_coverage({f.area_ha, f.overlap_ha, f.gaps_ha, f.volume_l}, f.end_ms);
    w.job_stop(f.end_ms);
    w.add_event({f.end_ms + 5000, "setpoint", "alice", "3", "4", std::string("after the job")});
    w.stop();
    return f;
}

}  // namespace sprayd::testing
