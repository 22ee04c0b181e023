#include "systemd_notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstring>

#include "log.hpp"

namespace sprayd::daemon {

SystemdNotifier::SystemdNotifier(boost::asio::io_context& ioc, const RtLoop& rt,
                                 double status_period_s, std::function<std::string()> status)
    : rt_(rt),
      status_period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(status_period_s))),
      status_(std::move(status)),
      status_timer_(ioc),
      wd_timer_(ioc),
      check_timer_(ioc) {}

void SystemdNotifier::start() {
    last_beat_ = rt_.heartbeat();
    plant_failures_ = rt_.plant_failures();
    status_tick();
    if (sd_watchdog_enabled(0, &wd_usec_) > 0 && wd_usec_ > 0) {
        wd_timer_.expires_after(std::chrono::microseconds(wd_usec_ / 2));
        wd_timer_.async_wait([this](boost::system::error_code ec) {
            if (!ec) watchdog_tick();
        });
    }
    check_tick();
}

void SystemdNotifier::stop() {
    status_timer_.cancel();
    wd_timer_.cancel();
    check_timer_.cancel();
}

void SystemdNotifier::status_tick() {
    sd_notify(0, ("STATUS=" + status_()).c_str());
    status_timer_.expires_after(status_period_);
    status_timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec) status_tick();
    });
}

void SystemdNotifier::watchdog_tick() {
    // WATCHDOG=1 only while the control loop is alive: its heartbeat must have moved.
    const std::uint64_t beat = rt_.heartbeat();
    if (beat != last_beat_) {
        sd_notify(0, "WATCHDOG=1");
        stalled_logged_ = false;
    } else if (!stalled_logged_) {
        log::error("control loop stalled: withholding the watchdog");
        stalled_logged_ = true;
    }
    last_beat_ = beat;
    wd_timer_.expires_after(std::chrono::microseconds(wd_usec_ / 2));
    wd_timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec) watchdog_tick();
    });
}

void SystemdNotifier::check_tick() {
    if (!warned_ && rt_.running() && !rt_.startup_warnings().empty()) {
        log::warning(rt_.startup_warnings());
        warned_ = true;
    }
    check_plant();
    check_timer_.expires_after(std::chrono::milliseconds(100));
    check_timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec) check_tick();
    });
}

void SystemdNotifier::check_plant() {
    const std::uint64_t n = rt_.plant_failures();
    const bool failing = n != plant_failures_;
    if (failing && !plant_failing_) {
        const PlantStatus st = rt_.last_plant_failure();
        log::error("plant I/O failing: " + std::string(plant_fault_text(st.fault)) +
                   (st.error != 0 ? std::string(" (") + std::strerror(st.error) + ")" : "") +
                   "; regulation stopped, the valve held (alarm pressure_lost)");
    } else if (!failing && plant_failing_) {
        log::notice("plant I/O working again after " + std::to_string(n) +
                    " failed periods in all");
    }
    plant_failing_ = failing;
    plant_failures_ = n;
}

}  // namespace sprayd::daemon
