// What the parts of the ISOXML export share (docs/RECORD.md): the DDIs written (ISO 11783-11
// data dictionary, in their resolutions), the device elements' ids, and the time log.
#pragma once

#include <cstdint>
#include <string>

#include "record/as_applied.hpp"
#include "record/isoxml_bin.hpp"
#include "record/isoxml_xml.hpp"
#include "record/job_data.hpp"

namespace sprayd::record::isoxml {

// DDIs and the factor from sprayd's unit to the DDI's resolution.
constexpr std::uint16_t kSetpointVolumePerArea = 1;     // 0.01 mm^3/m^2
constexpr std::uint16_t kActualVolumePerArea = 2;       // 0.01 mm^3/m^2
constexpr std::uint16_t kSetpointMassPerArea = 6;       // 1 mg/m^2
constexpr std::uint16_t kActualWorkingWidth = 67;       // 1 mm
constexpr std::uint16_t kTotalVolume = 80;              // 1 L
constexpr std::uint16_t kTotalArea = 116;               // 1 m^2
constexpr std::uint16_t kOffsetX = 134;                 // 1 mm, forward
constexpr std::uint16_t kOffsetY = 135;                 // 1 mm, right
constexpr std::uint16_t kActualWorkState = 141;         // 0 off, 1 on
constexpr std::uint16_t kCondensedWorkState1_16 = 161;  // 2 bits a section, section 1 lowest
constexpr std::uint16_t kActualSpeed = 397;             // 1 mm/s
// Actual condensed work state (1-16) is 161, (17-32) 162, ... (241-256) 176: sixteen sections
// a DDI, `group` from 0. A boom has at most 32 sections (boom.sections), so 161 and 162.
constexpr std::uint16_t condensed_work_state_ddi(int group) {
    return static_cast<std::uint16_t>(kCondensedWorkState1_16 + group);
}
constexpr int condensed_work_state_groups(int sections) {
    return (sections + 15) / 16;
}
// 1 l/ha = 1e6 mm^3 / 1e4 m^2 = 100 mm^3/m^2 = 10000 x 0.01 mm^3/m^2.
constexpr double kRaw_per_lha = 10000.0;
// 1 kg/ha = 1e6 mg / 1e4 m^2 = 100 mg/m^2.
constexpr double kRaw_per_kgha = 100.0;

// The device elements: the sprayer, its boom, the GNSS antenna and the sections.
inline const std::string kDetDevice = "DET-1";
inline const std::string kDetBoom = "DET-2";
inline const std::string kDetAntenna = "DET-3";
inline std::string det_section(int section) {  // from 0
    return "DET-" + std::to_string(4 + section);
}
inline const std::string kTimeLogName = "TLG00001";

struct TimeLog {
    Element header{"TIM"};
    std::string bin;
    std::size_t records = 0;
};

/// The time log of `job`: a record per stored position, its values those of the position and
/// the running totals measured in `map`'s plane.
TimeLog time_log(const JobData& job, const AsApplied& map);

/// TASKDATA.XML's root, the time log `bin_bytes` long.
Element task_data(const JobData& job, std::size_t bin_bytes);

/// A value rounded to the nearest integer and held to int32's range.
std::int32_t to_int32(double v);

}  // namespace sprayd::record::isoxml
