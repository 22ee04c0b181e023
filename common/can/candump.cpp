#include "can/candump.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace sprayd::can {

namespace {
int hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}
std::optional<LoggedFrame> fail(std::string* error, const char* why) {
    if (error) *error = why;
    return std::nullopt;
}
}  // namespace

std::optional<LoggedFrame> parse_candump_line(std::string_view line, std::string* error) {
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
        line.remove_suffix(1);
    if (line.size() < 3 || line.front() != '(')
        return fail(error, "does not start with (timestamp)");
    const auto close = line.find(')');
    if (close == std::string_view::npos) return fail(error, "no closing ) after the timestamp");
    LoggedFrame f;
    const std::string ts(line.substr(1, close - 1));
    char* end = nullptr;
    f.t_s = std::strtod(ts.c_str(), &end);
    if (end == ts.c_str() || *end != '\0') return fail(error, "the timestamp is not a number");
    std::string_view rest = line.substr(close + 1);
    while (!rest.empty() && rest.front() == ' ')
        rest.remove_prefix(1);
    const auto sp = rest.find(' ');
    if (sp == std::string_view::npos)
        return fail(error, "no interface and frame after the timestamp");
    f.interface = std::string(rest.substr(0, sp));
    std::string_view fr = rest.substr(sp + 1);
    const auto hash = fr.find('#');
    if (hash == std::string_view::npos)
        return fail(error, "the frame has no # between id and data");
    const std::string_view id = fr.substr(0, hash);
    if (id.size() != 3 && id.size() != 8)
        return fail(error, "the id is not 3 (11-bit) or 8 (29-bit) hex digits");
    std::uint32_t v = 0;
    for (char c : id) {
        const int h = hex(c);
        if (h < 0) return fail(error, "the id is not hexadecimal");
        v = (v << 4) | static_cast<std::uint32_t>(h);
    }
    f.frame.can_id = id.size() == 8 ? ((v & CAN_EFF_MASK) | CAN_EFF_FLAG) : (v & CAN_SFF_MASK);
    std::string_view data = fr.substr(hash + 1);
    if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
        f.frame.can_id |= CAN_RTR_FLAG;
        return f;
    }
    if (data.size() % 2 != 0 || data.size() > 16)
        return fail(error, "the data is not 0 to 8 hex bytes");
    for (std::size_t i = 0; i < data.size(); i += 2) {
        const int a = hex(data[i]), b = hex(data[i + 1]);
        if (a < 0 || b < 0) return fail(error, "the data is not hexadecimal");
        f.frame.data[i / 2] = static_cast<std::uint8_t>(a * 16 + b);
    }
    f.frame.can_dlc = static_cast<std::uint8_t>(data.size() / 2);
    return f;
}

std::string format_candump_line(const LoggedFrame& f) {
    // Each piece is formatted on its own into a buffer that holds its longest form (a double
    // in %.6f is at most 317 characters): nothing from the line, the interface name least of
    // all, can make a piece longer than its buffer.
    char buf[400];
    std::string s = "(";
    const int n = std::snprintf(buf, sizeof buf, "%.6f", f.t_s);
    s.append(buf, static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(sizeof buf) - 1)));
    s += ") ";
    s += f.interface;
    s += ' ';
    const bool eff = f.frame.can_id & CAN_EFF_FLAG;
    std::snprintf(buf, sizeof buf, eff ? "%08X#" : "%03X#",
                  f.frame.can_id & (eff ? CAN_EFF_MASK : CAN_SFF_MASK));
    s += buf;
    if (f.frame.can_id & CAN_RTR_FLAG) return s + "R";  // as candump writes a remote frame
    for (int i = 0; i < f.frame.can_dlc && i < 8; ++i) {
        std::snprintf(buf, sizeof buf, "%02X", f.frame.data[i]);
        s += buf;
    }
    return s;
}

}  // namespace sprayd::can
