#include "record_bridge.hpp"

#include <cmath>
#include <numbers>

#include "history/schema.hpp"
#include "log.hpp"
#include "record_config.hpp"
#include "units/round.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using units::round_to;

namespace {
constexpr double kM2PerHa = 10000.0;
// The unsprayed area inside the field needs the hull of the whole coverage: every 50 fixes.
constexpr std::uint64_t kGapsEvery = 50;
// Moved less than this, the heading from the motion is noise: keep the last one.
constexpr double kMinMove_m = 0.05;

void mark_raster(record::CoverageRaster& raster, const record::BoomGeometry& boom,
                 const record::Pose& a, const record::Pose& b, std::uint32_t sections) {
    for (int s = 0; s < boom.sections(); ++s)
        if ((sections >> s & 1u) != 0)
            for (const auto& ring : record::sweep_section(boom, a, b, s))
                raster.add(ring);
}

// A picture's row as hex digits, four cells a digit, the west-most cell the digit's top bit.
std::string hex_row(const record::CoverageRaster& r, int row) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    for (int c = 0; c < r.cols(); c += 4) {
        int v = 0;
        for (int k = 0; k < 4; ++k)
            v |= (r.at(c + k, row) ? 1 : 0) << (3 - k);
        out += kHex[v];
    }
    return out;
}
}  // namespace

RecordBridge::RecordBridge(const DaemonConfig& cfg, history::Writer* hist, const TimeBase& clock)
    : cfg_(cfg),
      hist_(hist),
      clock_(clock),
      boom_(boom_geometry(cfg)),
      every_s_(1.0 / cfg.history.position_hz),
      coverage_(boom_) {}

RecordBridge::~RecordBridge() {
    if (src_) src_->stop();
}

void RecordBridge::set_source(std::unique_ptr<PositionSource> src) {
    if (src_) src_->stop();
    src_ = std::move(src);
    if (src_) {
        log::info("position: " + src_->describe());
        src_->start();
    }
}

void RecordBridge::sample(const RtSample& s, bool job_running) {
    if (!src_) return;
    if (s.t_s + 1e-9 < next_t_s_) return;
    next_t_s_ = (std::floor(s.t_s / every_s_ + 1e-9) + 1.0) * every_s_;
    const PositionFix f = src_->at(s);
    latest_ = f;
    if (job_running) take(f, s, clock_.ms(s.t_s));
}

void RecordBridge::take(const PositionFix& f, const RtSample& s, std::int64_t t_ms) {
    history::PositionRow r;
    r.t_ms = t_ms;
    r.sections = s.sections_applied;
    r.target_rate_lha = s.rate_lha;
    r.actual_rate_lha = s.actual_rate_lha;
    if (f.has_fix()) {
        r.fix = f.mode;
        r.lat_deg = f.lat_deg;
        r.lon_deg = f.lon_deg;
        r.alt_m = f.alt_m;
        r.track_deg = f.track_deg;
        r.speed_kmh = f.speed_kmh;
        r.hdop = f.hdop;
        r.satellites = f.satellites;
    }
    rows_.push_back(r);
    last_row_ms_ = t_ms;
    advance(f, r.sections, r.actual_rate_lha);
}

void RecordBridge::advance(const PositionFix& f, std::uint32_t sections, double actual_rate_lha) {
    if (!f.has_fix()) {
        // Nothing is swept across a gap in the fixes: the ground there is not known.
        coverage_.lift();
        have_last_ = false;
        return;
    }
    if (!proj_) {
        proj_.emplace(record::LatLon{f.lat_deg, f.lon_deg});
        have_origin_ = true;
    }
    const record::Xy at = proj_->to_local({f.lat_deg, f.lon_deg});
    double heading = f.track_deg.value_or(last_heading_deg_);
    if (!f.track_deg && have_last_ &&
        std::hypot(at.x_m - last_xy_.x_m, at.y_m - last_xy_.y_m) > kMinMove_m)
        heading =
            std::atan2(at.x_m - last_xy_.x_m, at.y_m - last_xy_.y_m) * 180.0 / std::numbers::pi;
    // The strip to this fix was sprayed with the sections and rate of the last one.
    const double swept_before = coverage_.swept_m2();
    coverage_.move_to({at, heading}, have_last_ ? last_sections_ : 0u);
    if (have_last_) mark_raster(raster_, boom_, {last_xy_, last_heading_deg_}, {at, heading},
                                last_sections_);
    volume_l_ += last_rate_lha_ * (coverage_.swept_m2() - swept_before) / kM2PerHa;
    if (++steps_ % kGapsEvery == 0) gaps_m2_ = coverage_.gaps_m2();
    last_xy_ = at;
    last_heading_deg_ = heading;
    last_sections_ = sections;
    last_rate_lha_ = actual_rate_lha;
    have_last_ = true;
}

void RecordBridge::flush() {
    if (hist_ == nullptr) {
        rows_.clear();
        return;
    }
    if (!rows_.empty()) {
        hist_->add_positions(rows_);
        rows_.clear();
        if (have_origin_) hist_->job_coverage(totals(), last_row_ms_);
    }
}

void RecordBridge::job_started() {
    flush();
    coverage_ = record::Coverage(boom_);
    raster_.clear();
    proj_.reset();
    have_origin_ = have_last_ = false;
    volume_l_ = gaps_m2_ = 0.0;
    steps_ = 0;
}

void RecordBridge::job_stopped() {
    gaps_m2_ = coverage_.gaps_m2();
    if (hist_ != nullptr && have_origin_) {
        if (!rows_.empty()) hist_->add_positions(rows_);
        rows_.clear();
        hist_->job_coverage(totals(), last_row_ms_);
    }
}

void RecordBridge::job_restored(std::int64_t job_id) {
    job_started();
    if (hist_ == nullptr) return;
    try {
        history::Db db = history::open_read_only(cfg_.database);
        history::Stmt st(db,
                         "SELECT fix, lat_deg, lon_deg, track_deg, sections, actual_rate_lha FROM "
                         "positions WHERE job_id = ?1 ORDER BY t_ms");
        st.bind(1, job_id);
        std::uint64_t n = 0;
        while (st.step()) {
            PositionFix f;
            if (st.int64(0) >= 2 && st.type(1) != SQLITE_NULL) {
                f.mode = static_cast<int>(st.int64(0));
                f.lat_deg = st.real(1);
                f.lon_deg = st.real(2);
                if (st.type(3) != SQLITE_NULL) f.track_deg = st.real(3);
            }
            advance(f, static_cast<std::uint32_t>(st.int64(4)), st.real(5));
            ++n;
        }
        // The restart itself is a gap: nothing is swept from the last stored fix to the next.
        coverage_.lift();
        have_last_ = false;
        gaps_m2_ = coverage_.gaps_m2();
        log::info("job restored with its coverage from " + std::to_string(n) + " positions");
    } catch (const std::exception& e) {
        log::warning(std::string("job restored without its coverage: ") + e.what());
    }
}

history::CoverageTotals RecordBridge::totals() const {
    return {coverage_.sprayed_m2() / kM2PerHa, coverage_.overlap_m2() / kM2PerHa,
            gaps_m2_ / kM2PerHa, volume_l_};
}

json RecordBridge::position_json() const {
    if (!src_) return nullptr;
    return fix_json(latest_.value_or(PositionFix{}));
}

json RecordBridge::map_json() const {
    json j = {{"cols", raster_.cols()}, {"rows", raster_.rows()}, {"cell_m", raster_.cell_m()}};
    const record::Xy o = raster_.origin();
    j["west_m"] = o.x_m;
    j["south_m"] = o.y_m;
    json rows = json::array();
    for (int r = raster_.rows() - 1; r >= 0; --r)  // north first, as it is drawn
        rows.push_back(hex_row(raster_, r));
    j["cells"] = std::move(rows);
    j["sprayed_m2"] = round_to(coverage_.sprayed_m2(), 0.1);
    if (proj_ && latest_ && latest_->has_fix()) {
        const record::Xy at = proj_->to_local({latest_->lat_deg, latest_->lon_deg});
        j["position"] = {{"x_m", round_to(at.x_m, 0.01)},
                         {"y_m", round_to(at.y_m, 0.01)},
                         {"heading_deg", round_to(latest_->track_deg.value_or(last_heading_deg_), 0.1)}};
    }
    return j;
}

}  // namespace sprayd::daemon
