// The position from gpsd (libgps): latitude, longitude, altitude, track, fix mode, HDOP and
// satellites, only with a 2D or 3D fix. A thread of its own talks to gpsd, reconnecting when
// it goes away, as the gpsd speed source does; a fix older than 2 s counts as none.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "gpsd_speed_source.hpp"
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
    void run();
    void publish(const PositionFix& f);

    GpsdConfig cfg_;
    std::thread thread_;
    std::atomic<bool> running_{false};
    std::mutex m_;
    PositionFix latest_;
    std::chrono::steady_clock::time_point latest_at_{};
};

}  // namespace sprayd::daemon
