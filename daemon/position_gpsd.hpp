// The position from gpsd (libgps): latitude, longitude, altitude, track, fix mode, HDOP and
// satellites, only with a 2D or 3D fix. gpsd's own thread (GpsdClient, as the gpsd speed
// source has) talks to gpsd, reconnecting when it goes away; a fix older than 2 s counts as
// none.
#pragma once

#include <chrono>
#include <mutex>

#include "gpsd_client.hpp"
#include "position_source.hpp"

namespace sprayd::daemon {

class GpsdPositionSource final : public PositionSource {
  public:
    explicit GpsdPositionSource(const GpsdConfig& c);
    ~GpsdPositionSource() override;
    GpsdPositionSource(const GpsdPositionSource&) = delete;
    GpsdPositionSource& operator=(const GpsdPositionSource&) = delete;

    void start() override;
    void stop() override;
    PositionFix at(const RtSample& s) override;
    std::string describe() const override;

  private:
    void publish(const PositionFix& f);

    std::mutex m_;
    PositionFix latest_;
    std::chrono::steady_clock::time_point latest_at_{};
    GpsdClient client_;  // last: its thread stops before the rest goes
};

}  // namespace sprayd::daemon
