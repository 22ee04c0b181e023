#include "position_gpsd.hpp"

#include <gps.h>

#include <cmath>


namespace sprayd::daemon {

namespace {
constexpr auto kStale = std::chrono::seconds(2);

std::optional<double> finite(double v) {
    return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

PositionFix from_gps(const gps_data_t& g) {
    PositionFix f;
    f.mode = g.fix.mode;
    if (!f.has_fix() || !std::isfinite(g.fix.latitude) || !std::isfinite(g.fix.longitude)) {
        f.mode = 0;
        return f;
    }
    f.lat_deg = g.fix.latitude;
    f.lon_deg = g.fix.longitude;
    if (g.fix.mode >= MODE_3D) f.alt_m = finite(g.fix.altMSL);
    f.track_deg = finite(g.fix.track);
    if (const auto v = finite(g.fix.speed)) f.speed_kmh = *v * 3.6;
    if (g.dop.hdop > 0.0) f.hdop = finite(g.dop.hdop);
    if (g.satellites_used > 0) f.satellites = g.satellites_used;
    return f;
}
}  // namespace

GpsdPositionSource::GpsdPositionSource(const GpsdConfig& c)
    : client_(c, "position", [this](const gps_data_t& g) { publish(from_gps(g)); }) {}

GpsdPositionSource::~GpsdPositionSource() {
    stop();
}

std::string GpsdPositionSource::describe() const {
    return "GNSS position from gpsd at " + client_.where();
}

void GpsdPositionSource::start() {
    client_.start();
}

void GpsdPositionSource::stop() {
    client_.stop();
}

PositionFix GpsdPositionSource::at(const RtSample&) {
    std::lock_guard lk(m_);
    if (std::chrono::steady_clock::now() - latest_at_ > kStale) return {};
    return latest_;
}

void GpsdPositionSource::publish(const PositionFix& f) {
    std::lock_guard lk(m_);
    latest_ = f;
    latest_at_ = std::chrono::steady_clock::now();
}

}  // namespace sprayd::daemon
