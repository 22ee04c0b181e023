// What sprayd tells systemd while it runs, on the io thread: STATUS= at the configured period,
// WATCHDOG=1 only while the control loop's heartbeat moves, and the log lines for what the
// loop cannot log itself (real-time features it did not get, a plant I/O that fails).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "asio.hpp"
#include "rt_loop.hpp"

namespace sprayd::daemon {

class SystemdNotifier {
  public:
    /// `status` gives the STATUS= text (the server's one-line summary).
    SystemdNotifier(boost::asio::io_context& ioc, const RtLoop& rt, double status_period_s,
                    std::function<std::string()> status);
    void start();
    void stop();

  private:
    void status_tick();
    void watchdog_tick();
    void check_tick();
    void check_plant();

    const RtLoop& rt_;
    std::chrono::steady_clock::duration status_period_;
    std::function<std::string()> status_;
    boost::asio::steady_timer status_timer_, wd_timer_, check_timer_;
    std::uint64_t wd_usec_ = 0;
    std::uint64_t last_beat_ = 0;
    bool stalled_logged_ = false;
    bool warned_ = false;
    std::uint64_t plant_failures_ = 0;
    bool plant_failing_ = false;
};

}  // namespace sprayd::daemon
