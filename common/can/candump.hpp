// candump's log format (`candump -l`), as technicians record a field day:
//   (1700000000.123456) can0 18FE4803#AE08000000000000
#pragma once

#include <linux/can.h>

#include <optional>
#include <string>
#include <string_view>

namespace sprayd::can {

struct LoggedFrame {
    double t_s = 0.0;       // the timestamp in the log, seconds
    std::string interface;  // e.g. "can0"
    can_frame frame{};
};

/// One line of a candump log; nullopt (and `error` says why) for a line that is not one.
std::optional<LoggedFrame> parse_candump_line(std::string_view line, std::string* error = nullptr);

/// The line for a frame, as candump -l writes it.
std::string format_candump_line(const LoggedFrame& f);

}  // namespace sprayd::can
