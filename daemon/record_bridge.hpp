// The running job's record beside the history (docs/RECORD.md): positions at
// [history] position_hz with the open sections and the rates, the coverage they sweep, and the
// job's area, overlap, gaps and volume from it. Runs on the io thread, fed the loop's periods
// by the history bridge; a job restored at start-up gets its coverage back from its stored
// positions.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "daemon_config.hpp"
#include "history/job_record.hpp"
#include "history/writer.hpp"
#include "position_source.hpp"
#include "record/coverage.hpp"
#include "record/coverage_raster.hpp"
#include "record/geo.hpp"
#include "rt_loop.hpp"
#include "time_base.hpp"

namespace sprayd::daemon {

class RecordBridge {
  public:
    /// `hist` may be null (no history): the coverage is kept all the same.
    RecordBridge(const DaemonConfig& cfg, history::Writer* hist, const TimeBase& clock);
    ~RecordBridge();
    RecordBridge(const RecordBridge&) = delete;
    RecordBridge& operator=(const RecordBridge&) = delete;

    /// Where positions come from (null: none); started here, stopped with the bridge.
    void set_source(std::unique_ptr<PositionSource> src);
    bool has_source() const { return src_ != nullptr; }

    /// Each loop period; takes a fix every 1 / position_hz.
    void sample(const RtSample& s, bool job_running);
    /// Hands the positions and the job's totals to the writer.
    void flush();

    void job_started();
    void job_stopped();
    /// The job restored at start-up: its coverage rebuilt from the positions stored so far.
    void job_restored(std::int64_t job_id);

    /// Whether the job has a coverage (a fix while it ran): then its totals are these.
    bool has_coverage() const { return have_origin_; }
    history::CoverageTotals totals() const;
    /// `status`'s position: the newest fix, or null without a source.
    nlohmann::json position_json() const;
    /// The `job_map` reply's fields: the running job's coverage as a coarse picture (at most
    /// 256 x 256 cells) and the newest fix in the job's plane.
    nlohmann::json map_json() const;

  private:
    void take(const PositionFix& f, const RtSample& s, std::int64_t t_ms);
    void advance(const PositionFix& f, std::uint32_t sections, double actual_rate_lha);

    const DaemonConfig& cfg_;
    history::Writer* hist_;
    const TimeBase& clock_;
    std::unique_ptr<PositionSource> src_;
    record::BoomGeometry boom_;
    double every_s_;
    double next_t_s_ = 0.0;
    std::optional<PositionFix> latest_;

    // The job's coverage, in the plane around its first fix.
    record::Coverage coverage_;
    record::CoverageRaster raster_;  // for spraytop's field view
    std::optional<record::LocalProjection> proj_;
    bool have_origin_ = false, have_last_ = false;
    record::Xy last_xy_{};
    double last_heading_deg_ = 0.0;
    std::uint32_t last_sections_ = 0;
    double last_rate_lha_ = 0.0;
    double volume_l_ = 0.0;
    double gaps_m2_ = 0.0;
    std::uint64_t steps_ = 0;
    std::vector<history::PositionRow> rows_;
    std::int64_t last_row_ms_ = 0;
};

}  // namespace sprayd::daemon
