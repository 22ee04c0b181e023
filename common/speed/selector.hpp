// Which speed the set-point follows: the configured sources in priority order, each with its
// own staleness timeout, a plausibility bound on acceleration, and a fallback (and recovery)
// that is always reported (README.md, "Where the speed comes from"). Pure logic, stepped by the 1
// kHz loop.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

namespace sprayd::speed {

enum class Source : std::uint8_t { can, gpsd, replay, sim, fixed, count };
inline constexpr std::size_t kSourceCount = static_cast<std::size_t>(Source::count);
std::string_view source_name(Source s);
std::optional<Source> parse_source(std::string_view s);

/// A source's newest reading, in loop time.
struct Reading {
    double t_s = -std::numeric_limits<double>::infinity();
    double kmh = 0.0;
    bool valid = false;  // false: the source said "not available", "error" or reverse
};
using Readings = std::array<Reading, kSourceCount>;

struct SourceSetting {
    Source source = Source::sim;
    double stale_s = 0.3;
    // The acceleration bound is multiplied by this for the source: a log replayed F times
    // faster than it was recorded shows F^2 times the acceleration (infinity: no bound).
    double accel_scale = 1.0;
};

struct SelectorParams {
    std::vector<SourceSetting> order{
        {Source::can, 0.3}, {Source::gpsd, 1.5}, {Source::sim, 0.5}, {Source::fixed, 1e9}};
    double max_accel_mps2 = 5.0;  // a tractor with a sprayer does not accelerate harder
};

struct Selection {
    bool has_speed = false;
    double kmh = 0.0;
    std::optional<Source> active;  // none: no usable source at all
    bool changed = false;          // the active source changed this period
    bool fallback = false;         // the active source is not the first configured one
};

class Selector {
  public:
    explicit Selector(const SelectorParams& p);
    /// One period: the newest reading of every source (indexed by Source).
    Selection step(double now_s, const Readings& latest);
    const SelectorParams& params() const { return p_; }

  private:
    bool usable(const SourceSetting& s, double now_s, const Reading& r);

    SelectorParams p_;
    struct Track {
        double t_s = -std::numeric_limits<double>::infinity();  // last accepted reading
        double kmh = 0.0;
        double seen_t_s = -std::numeric_limits<double>::infinity();
        bool ok = false;
        bool ever = false;
        int cand_n = 0;  // readings in a row that agree on a new track
        double cand_t_s = 0.0;
        double cand_kmh = 0.0;
    };
    std::array<Track, kSourceCount> track_{};
    std::optional<Source> active_;
    bool started_ = false;
};

}  // namespace sprayd::speed
