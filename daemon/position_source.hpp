// Where the sprayer is: the simulated sprayer's field track, or a GNSS receiver through gpsd
// (docs/RECORD.md). The record asks for the newest fix at its own rate (position_hz), on the
// io thread; nothing here touches the control loop.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "daemon_config.hpp"
#include "rt_loop.hpp"

namespace sprayd::daemon {

struct PositionFix {
    int mode = 0;  // as gpsd's: 0 or 1 no fix, 2 a 2D fix, 3 a 3D fix
    double lat_deg = 0.0, lon_deg = 0.0;
    std::optional<double> alt_m, track_deg, speed_kmh, hdop;
    std::optional<int> satellites;
    bool has_fix() const { return mode >= 2; }
};

class PositionSource {
  public:
    virtual ~PositionSource() = default;
    virtual void start() {}
    virtual void stop() {}
    /// The newest fix as of the loop's sample `s` (the simulated track advances with its speed).
    virtual PositionFix at(const RtSample& s) = 0;
    virtual std::string describe() const = 0;
};

/// The source `cfg` asks for ([position] source): "auto" is the scenario's [track] on the
/// simulated sprayer (none without one) and gpsd on a real one; "gpsd"; "none" (null).
std::unique_ptr<PositionSource> make_position_source(const DaemonConfig& cfg);

/// A fix as `status` shows it: {"fix": "none"|"2d"|"3d", "lat_deg", ...}.
nlohmann::json fix_json(const PositionFix& f);

}  // namespace sprayd::daemon
