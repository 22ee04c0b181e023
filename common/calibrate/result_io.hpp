// A calibration result as the protocol shows it (JSON, docs/PROTOCOL.md) and as sprayd keeps it
// (calibration.toml in the state directory, docs/CALIBRATE.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "calibrate/identify.hpp"

namespace sprayd::calibrate {

/// Every estimate as `key` and `key_sd`; a refused one is left out and its reason given under
/// "refused"; then e_max, suggested {E, a, hhat}, angle_reference, lag_at_bar, duration_s, notes.
nlohmann::json to_json(const Result& r);
/// The inverse of to_json (unknown keys ignored; missing estimates come back refused).
Result result_from_json(const nlohmann::json& j);

/// A confirmed calibration: the result, when and by whom.
struct Stored {
    Result result;
    std::string when;  // ISO 8601, UTC
    std::string by;
};
/// calibration.toml's text.
std::string to_toml(const Stored& s);
/// Reads calibration.toml; throws std::runtime_error saying what is wrong with the file.
Stored load_stored(const std::string& path);

}  // namespace sprayd::calibrate
