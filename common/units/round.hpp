// Rounding for what people and files see: the one definition the daemon, the history and the
// export share.
#pragma once

#include <cmath>

namespace sprayd::units {

/// Rounds `v` to a multiple of `step`; dividing by the inverse step keeps 3.3 as 3.3 in JSON.
inline double round_to(double v, double step) {
    return std::round(v / step) / std::round(1.0 / step);
}

}  // namespace sprayd::units
