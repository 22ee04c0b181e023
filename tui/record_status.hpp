// The spray record's lines of `sprayctl status` (docs/RECORD.md): the position and its fix,
// and the running job with its coverage.
#pragma once

#include <nlohmann/json.hpp>

namespace sprayd::tui {

void print_record_status(const nlohmann::json& status);

}  // namespace sprayd::tui
