// A job's data on the control socket (docs/PROTOCOL.md, job_export): the record as one JSON
// object, the positions as arrays, the events and alarms as objects. Every number goes as
// stored, so that a job rebuilt from the wire is the one the history holds, to the bit, and
// its exports are the same bytes as those written from the file.
#pragma once

#include <nlohmann/json.hpp>

#include "record/job_data.hpp"

namespace sprayd::record {

/// The record without positions, events and alarms.
nlohmann::json record_to_wire(const JobData& job);
/// Throws std::runtime_error for an object that is not a job's record.
JobData record_from_wire(const nlohmann::json& j);

/// [t_ms, fix, lat_deg, lon_deg, alt_m, track_deg, speed_kmh, hdop, satellites, sections,
/// target_rate_lha, actual_rate_lha], null where there is no value.
nlohmann::json position_to_wire(const history::PositionRow& p);
history::PositionRow position_from_wire(const nlohmann::json& a);

nlohmann::json event_to_wire(const JobEvent& e);
JobEvent event_from_wire(const nlohmann::json& j);
nlohmann::json alarm_to_wire(const JobAlarm& a);
JobAlarm alarm_from_wire(const nlohmann::json& j);

}  // namespace sprayd::record
