#include "time_base.hpp"

#include <chrono>
#include <cstdlib>

#include "history/schema.hpp"

namespace sprayd::daemon {

std::int64_t TimeBase::system_clock_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::int64_t TimeBase::steady_clock_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

TimeBase::TimeBase(ClockMs system_ms, ClockMs steady_ms)
    : system_ms_(system_ms),
      steady_ms_(steady_ms),
      start_ms_(system_ms()),
      offset_ms_(start_ms_ - steady_ms()) {}

std::string TimeBase::iso(double loop_t_s) const {
    return history::iso_ms(ms(loop_t_s));
}

void TimeBase::anchor(double loop_t_s) {
    const std::int64_t now = system_ms_();
    start_ms_ = now - static_cast<std::int64_t>(std::llround(loop_t_s * 1000.0));
    offset_ms_ = now - steady_ms_();
}

std::optional<std::int64_t> TimeBase::follow_system_clock() {
    const std::int64_t offset = system_ms_() - steady_ms_();
    const std::int64_t step = offset - offset_ms_;
    if (std::llabs(step) <= kStepMs) return std::nullopt;
    offset_ms_ = offset;
    start_ms_ += step;
    return step;
}

}  // namespace sprayd::daemon
