// The one place sprayd opens SocketCAN: a non-blocking CAN_RAW socket bound to an interface,
// with its kernel filters. Everything after this reads and writes struct can_frame, so the tests
// can hand the same code a socketpair instead.
#pragma once

#include <linux/can.h>

#include <span>
#include <string>

namespace sprayd::daemon {

/// Throws std::system_error naming the interface when it cannot be opened.
int open_can_raw(const std::string& interface, const can_filter& filter);
/// The same with several filters: a frame passes when it matches any of them.
int open_can_raw(const std::string& interface, std::span<const can_filter> filters);

}  // namespace sprayd::daemon
