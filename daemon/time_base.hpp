// The daemon's one clock for what it records: the wall time at start plus the control loop's
// time. Samples, operator events, alarms and jobs are all stamped from it, so they stay in
// order whatever the system clock does; a step of the system clock (GPS setting the time after
// boot) moves the base once and is recorded as an event.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

namespace sprayd::daemon {

class TimeBase {
  public:
    TimeBase() : start_ms_(system_ms()) {}

    /// Milliseconds since 1970 of a loop time (seconds since the loop started).
    std::int64_t ms(double loop_t_s) const {
        return start_ms_ + static_cast<std::int64_t>(std::llround(loop_t_s * 1000.0));
    }
    std::string iso(double loop_t_s) const;

    /// At the loop's first period (t = `loop_t_s`, just now): the loop starts after the daemon
    /// opened its history, and its time 0 is then, not when this base was made.
    void anchor(double loop_t_s) {
        start_ms_ = system_ms() - static_cast<std::int64_t>(std::llround(loop_t_s * 1000.0));
    }

    /// Compares the system clock with the base at loop time `loop_t_s` (the newest period).
    /// When they differ by more than `kStepMs`, the base follows the system clock and the step
    /// (system minus base, ms) is returned for the caller to record.
    std::optional<std::int64_t> follow_system_clock(double loop_t_s);

    static constexpr std::int64_t kStepMs = 2000;  // beyond jitter and a slow first period

  private:
    static std::int64_t system_ms() {
        return std::chrono::duration_cast<std::chrono::milliseconds>(
                   std::chrono::system_clock::now().time_since_epoch())
            .count();
    }
    std::int64_t start_ms_;
};

}  // namespace sprayd::daemon
