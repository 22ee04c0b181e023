#include "local_time.hpp"

#include <cstdio>
#include <ctime>

#include "history/schema.hpp"

namespace sprayd::tui {

std::string local_time_text(std::int64_t t_ms) {
    const std::time_t t = static_cast<std::time_t>(t_ms / 1000);
    std::tm tm{};
    if (localtime_r(&t, &tm) == nullptr) return history::iso_ms(t_ms);
    char text[40];
    std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &tm);
    // %z gives +0100; ISO 8601 and people read +01:00.
    const long off_min = tm.tm_gmtoff / 60;
    const long a = off_min < 0 ? -off_min : off_min;
    char zone[48];
    std::snprintf(zone, sizeof zone, " %c%02ld:%02ld", off_min < 0 ? '-' : '+', a / 60, a % 60);
    return std::string(text) + zone;
}

std::string local_time_text(const std::string& iso) {
    const auto t = history::parse_time_ms(iso);
    return t ? local_time_text(*t) : iso;
}

}  // namespace sprayd::tui
