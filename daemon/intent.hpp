// What the operator has asked for: requests are checked and built against this, not against
// the newest sample (which is up to 10 ms old), so requests sent back to back build on each
// other.
#pragma once

#include <cstddef>
#include <cstdint>

#include "control/supervisor.hpp"

namespace sprayd::daemon {

struct Intent {
    control::Mode mode = control::Mode::off;
    std::uint32_t sections = 0;
    double setpoint_bar = 2.0;
    double rate_lha = 200.0;
    std::size_t controller = 0;
    // paper-smc's gains as last accepted
    double E = 0.0, a = 0.0, hhat_s = 0.0, ud = 0.0;
    // The last nudge of each value, so that its opposite restores what was there before it
    // (200 -> 220 -> 200 L/ha), also where a limit clipped it.
    struct Nudge {
        int direction = 0;  // +1 up, -1 down, 0 none yet
        double before = 0.0, after = 0.0;
    };
    Nudge setpoint_nudge, rate_nudge;
};

}  // namespace sprayd::daemon
