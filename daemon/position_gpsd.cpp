#include "position_gpsd.hpp"

#include <gps.h>

#include <cmath>

#include "log.hpp"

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

GpsdPositionSource::GpsdPositionSource(const GpsdConfig& c) : cfg_(c) {}

GpsdPositionSource::~GpsdPositionSource() {
    stop();
}

std::string GpsdPositionSource::describe() const {
    return "GNSS position from gpsd at " + cfg_.host + ":" + cfg_.port;
}

void GpsdPositionSource::start() {
    if (running_.exchange(true)) return;
    thread_ = std::thread([this] { run(); });
}

void GpsdPositionSource::stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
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

void GpsdPositionSource::run() {
    const std::string where = cfg_.host + ":" + cfg_.port;
    bool told_down = false;
    while (running_) {
        gps_data_t gps{};
        if (gps_open(cfg_.host.c_str(), cfg_.port.c_str(), &gps) != 0) {
            if (!told_down)
                log::warning("position: cannot connect to gpsd at " + where +
                             "; retrying every second");
            told_down = true;
            for (int i = 0; i < 10 && running_; ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            continue;
        }
        gps_stream(&gps, WATCH_ENABLE | WATCH_JSON, nullptr);
        log::info("position: connected to gpsd at " + where);
        told_down = false;
        bool connected = true;
        while (running_) {
            if (!gps_waiting(&gps, 100000)) continue;
            if (gps_read(&gps, nullptr, 0) < 0) {
                log::warning("position: lost gpsd at " + where + "; reconnecting");
                connected = false;
                break;
            }
            // A TPV carries the mode; an SKY between them only the satellites and DOPs, which
            // libgps keeps in `gps` for the next TPV.
            if ((gps.set & MODE_SET) == 0) continue;
            publish(from_gps(gps));
        }
        if (connected && !running_) gps_stream(&gps, WATCH_DISABLE, nullptr);
        gps_close(&gps);
    }
}

}  // namespace sprayd::daemon
