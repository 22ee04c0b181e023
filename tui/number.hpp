// The one number syntax of sprayd's clients: what sprayctl takes on its command line and what
// spraytop takes from the keyboard.
#pragma once

#include <optional>
#include <string_view>

namespace sprayd::tui {

/// "3", "2.5", "-1.5", and with a decimal comma "2,5" (as typed where the comma is the decimal
/// sign). Not a number: "", "1,000.5" (two separators), "3.5.1", "1e3", "nan", " 3".
std::optional<double> parse_decimal(std::string_view text);

}  // namespace sprayd::tui
