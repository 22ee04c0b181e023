#include "time_base.hpp"

#include <cmath>

#include "history/schema.hpp"

namespace sprayd::daemon {

std::string TimeBase::iso(double loop_t_s) const {
    return history::iso_ms(ms(loop_t_s));
}

std::optional<std::int64_t> TimeBase::follow_system_clock(double loop_t_s) {
    const std::int64_t step = system_ms() - ms(loop_t_s);
    if (std::llabs(step) <= kStepMs) return std::nullopt;
    start_ms_ += step;
    return step;
}

}  // namespace sprayd::daemon
