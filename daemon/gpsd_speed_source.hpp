// The ground speed from gpsd (libgps): speed over ground, only while the receiver has a 2D or
// 3D fix. gpsd's own thread (GpsdClient) talks to gpsd, reconnecting when it goes away; the
// control loop only reads the newest speed, without waiting.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "gpsd_client.hpp"
#include "speed/selector.hpp"
#include "speed_mailbox.hpp"
#include "speed_source.hpp"

namespace sprayd::daemon {

class GpsdSpeedSource final : public SpeedSource {
  public:
    explicit GpsdSpeedSource(const GpsdConfig& c);
    ~GpsdSpeedSource() override;
    GpsdSpeedSource(const GpsdSpeedSource&) = delete;
    GpsdSpeedSource& operator=(const GpsdSpeedSource&) = delete;

    void start() override;
    void stop() override;
    /// Real-time safe: the newest speed, stamped with loop time `t_s` when it is new.
    void poll(double t_s, speed::Reading& r) override { box_.poll(t_s, r); }
    std::string describe() const override;

    /// For status and tests: fixes received with a speed, and whether gpsd is connected now.
    std::uint64_t fixes() const { return fixes_.load(); }
    bool connected() const { return connected_.load(); }

  private:
    void report(const gps_data_t& gps);

    SpeedMailbox box_;
    std::atomic<bool> connected_{false};
    std::atomic<std::uint64_t> fixes_{0};
    GpsdClient client_;  // last: its thread stops before the rest goes
};

}  // namespace sprayd::daemon
