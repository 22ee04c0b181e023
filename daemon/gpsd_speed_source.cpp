#include "gpsd_speed_source.hpp"

#include <cmath>

namespace sprayd::daemon {

GpsdSpeedSource::GpsdSpeedSource(const GpsdConfig& c)
    : client_(
          c, "speed source gpsd", [this](const gps_data_t& g) { report(g); },
          [this](bool up) { connected_ = up; }) {}

GpsdSpeedSource::~GpsdSpeedSource() {
    stop();
}

std::string GpsdSpeedSource::describe() const {
    return "GPS speed over ground from gpsd at " + client_.where();
}

void GpsdSpeedSource::start() {
    client_.start();
}

void GpsdSpeedSource::stop() {
    client_.stop();
}

void GpsdSpeedSource::report(const gps_data_t& gps) {
    if (gps.fix.mode >= MODE_2D && (gps.set & SPEED_SET) != 0 && std::isfinite(gps.fix.speed) &&
        gps.fix.speed >= 0.0) {
        box_.publish(gps.fix.speed * 3.6, true);
        fixes_.fetch_add(1);
    } else if (gps.fix.mode < MODE_2D) {
        box_.publish(0.0, false);  // no fix: no speed from here
    }
}

}  // namespace sprayd::daemon
