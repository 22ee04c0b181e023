#include "position_sim.hpp"

namespace sprayd::daemon {

SimPositionSource::SimPositionSource(sim::Scenario scenario)
    : scenario_(std::move(scenario)),
      track_(scenario_.track.value_or(record::FieldTrack{})),
      proj_(track_.start) {}

std::string SimPositionSource::describe() const {
    return "the scenario's field track (" + std::to_string(track_.rows) + " rows of " +
           std::to_string(static_cast<int>(track_.row_length_m)) + " m)";
}

PositionFix SimPositionSource::at(const RtSample& s) {
    // The distance grows with the loop's speed, as the wheels would.
    if (last_t_s_ >= 0.0 && s.t_s > last_t_s_)
        distance_m_ += s.speed_kmh / 3.6 * (s.t_s - last_t_s_);
    last_t_s_ = s.t_s;
    PositionFix f;
    if (scenario_.fault_active(sim::FaultKind::gps_lost, s.t_s)) return f;
    const record::TrackPoint p = record::track_point(track_, distance_m_);
    const record::LatLon g = proj_.to_geo(p.pose.at);
    f.mode = 3;
    f.lat_deg = g.lat_deg;
    f.lon_deg = g.lon_deg;
    f.alt_m = 10.0;
    f.track_deg = p.pose.heading_deg;
    f.speed_kmh = p.finished ? 0.0 : s.speed_kmh;
    f.hdop = 0.8;
    f.satellites = 12;
    return f;
}

}  // namespace sprayd::daemon
