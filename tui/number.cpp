#include "number.hpp"

#include <charconv>
#include <cmath>
#include <string>

namespace sprayd::tui {

std::optional<double> parse_decimal(std::string_view text) {
    std::string s(text);
    std::size_t separators = 0, digits = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        char& c = s[i];
        if (c == ',' || c == '.') {
            c = '.';
            ++separators;
        } else if (c >= '0' && c <= '9') {
            ++digits;
        } else if (!(c == '-' && i == 0)) {
            return std::nullopt;
        }
    }
    if (digits == 0 || separators > 1) return std::nullopt;
    double v = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
}

}  // namespace sprayd::tui
