// The daemon's one clock for what it records: the wall time at the loop's start plus the
// control loop's time. Samples, operator events, alarms and jobs are all stamped from it, so
// they stay in order with each other. A step of the system clock (GPS or NTP setting the time
// after boot) is seen against the monotonic clock; the base then follows the system clock and
// the step is returned for the caller to record as an event.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

namespace sprayd::daemon {

class TimeBase {
  public:
    using ClockMs = std::int64_t (*)();
    /// The clocks, milliseconds: the system's (since 1970) and a monotonic one. Tests pass
    /// their own.
    explicit TimeBase(ClockMs system_ms = system_clock_ms, ClockMs steady_ms = steady_clock_ms);

    /// Milliseconds since 1970 of a loop time (seconds since the loop started).
    std::int64_t ms(double loop_t_s) const {
        return start_ms_ + static_cast<std::int64_t>(std::llround(loop_t_s * 1000.0));
    }
    std::string iso(double loop_t_s) const;

    /// At the loop's first period (t = `loop_t_s`, just now): the loop starts after the daemon
    /// opened its history, and its time 0 is then, not when this base was made.
    void anchor(double loop_t_s);

    /// The system clock's step since the last call (system minus base, ms) when it is more
    /// than kStepMs; the base then follows the system clock.
    std::optional<std::int64_t> follow_system_clock();

    static constexpr std::int64_t kStepMs = 1000;  // beyond jitter, within what a user notices

    static std::int64_t system_clock_ms();
    static std::int64_t steady_clock_ms();

  private:
    ClockMs system_ms_, steady_ms_;
    std::int64_t start_ms_;
    std::int64_t offset_ms_;  // system minus monotonic, when last seen
};

}  // namespace sprayd::daemon
