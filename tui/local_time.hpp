// Times as a person reads them: local time with its zone ("2026-12-13 09:12:45 +01:00"), from
// the ISO 8601 UTC times of the protocol and the history.
#pragma once

#include <cstdint>
#include <string>

namespace sprayd::tui {

/// Milliseconds since 1970 as local time with the offset from UTC, to the second.
std::string local_time_text(std::int64_t t_ms);
/// The same for an ISO 8601 time the daemon sent; the text unchanged if it is not one.
std::string local_time_text(const std::string& iso);

}  // namespace sprayd::tui
