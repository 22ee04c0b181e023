#include "gpsd_speed_source.hpp"

#include <gps.h>

#include <chrono>
#include <cmath>

#include "log.hpp"

namespace sprayd::daemon {

GpsdSpeedSource::GpsdSpeedSource(const GpsdConfig& c) : cfg_(c) {}

GpsdSpeedSource::~GpsdSpeedSource() {
    stop();
}

std::string GpsdSpeedSource::describe() const {
    return "GPS speed over ground from gpsd at " + cfg_.host + ":" + cfg_.port;
}

void GpsdSpeedSource::start() {
    if (running_.exchange(true)) return;
    thread_ = std::thread([this] { run(); });
}

void GpsdSpeedSource::stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
}

void GpsdSpeedSource::run() {
    const std::string where = cfg_.host + ":" + cfg_.port;
    bool told_down = false;
    while (running_) {
        gps_data_t gps{};
        if (gps_open(cfg_.host.c_str(), cfg_.port.c_str(), &gps) != 0) {
            if (!told_down)
                log::warning("speed source gpsd: cannot connect to gpsd at " + where +
                             "; retrying every second");
            told_down = true;
            for (int i = 0; i < 10 && running_; ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            continue;
        }
        gps_stream(&gps, WATCH_ENABLE | WATCH_JSON, nullptr);
        connected_ = true;
        log::info("speed source gpsd: connected to gpsd at " + where);
        told_down = false;
        while (running_) {
            // Wake at least every 100 ms so that stop() is prompt.
            if (!gps_waiting(&gps, 100000)) continue;
            if (gps_read(&gps, nullptr, 0) < 0) {
                log::warning("speed source gpsd: lost gpsd at " + where + "; reconnecting");
                break;
            }
            // Only a report that carries the fix mode (a TPV) says anything about the speed.
            if ((gps.set & MODE_SET) == 0) continue;
            if (gps.fix.mode >= MODE_2D && (gps.set & SPEED_SET) != 0 &&
                std::isfinite(gps.fix.speed) && gps.fix.speed >= 0.0) {
                box_.publish(gps.fix.speed * 3.6, true);
                fixes_.fetch_add(1);
            } else if (gps.fix.mode < MODE_2D) {
                box_.publish(0.0, false);  // no fix: no speed from here
            }
        }
        // Say goodbye only to a gpsd that is still there: writing to a closed socket would
        // raise SIGPIPE (sprayd ignores it, a program embedding this source may not).
        if (connected_ && !running_) gps_stream(&gps, WATCH_DISABLE, nullptr);
        connected_ = false;
        gps_close(&gps);
    }
}

}  // namespace sprayd::daemon
