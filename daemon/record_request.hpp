// The job's record fields of a `job start` request (docs/PROTOCOL.md): field, crop, operator
// (default: the connecting user), water_lha, note and products [{name, dose, unit}].
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "daemon_config.hpp"
#include "history/job_record.hpp"

namespace sprayd::daemon {

/// Fills `rec` (its name already set) from `req`; the error reply when a field is wrong.
std::optional<nlohmann::json> read_job_record(const nlohmann::json& req, const std::string& user,
                                              const DaemonConfig& cfg, history::JobRecord& rec,
                                              const nlohmann::json& id);

}  // namespace sprayd::daemon
