// The binary time log of ISO 11783-10 task data (TLGnnnnn.BIN, docs/RECORD.md): one record per
// logged position, little endian, in the order its TLGnnnnn.XML header declares. Pure code.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace sprayd::record::isoxml {

/// The record's time as the standard has it: local time, as milliseconds since midnight and
/// days since 1980-01-01.
struct LocalStamp {
    std::uint32_t ms_of_day = 0;
    std::uint16_t days_since_1980 = 0;
};

/// `unix_ms` in the local time zone (TZ, as localtime_r has it).
LocalStamp local_stamp(std::int64_t unix_ms);

/// The position slots the header declares beside north and east (always there).
struct PositionSlots {
    bool up = false, status = true, hdop = false, satellites = false;
};

struct TlgPosition {
    std::int32_t north_1e7deg = 0, east_1e7deg = 0;  // 0 and 0 with status 0: no fix
    std::int32_t up_mm = 0;
    std::uint8_t status = 0;  // 0 no GPS fix, 1 GNSS fix
    std::uint16_t hdop_0_1 = 0;
    std::uint8_t satellites = 0;
};

struct TlgRecord {
    LocalStamp time;
    TlgPosition position;
    std::vector<std::pair<std::uint8_t, std::int32_t>> values;  // DLV index in the header, value
};

/// Appends `r` to `bin`: time (uint32 ms, uint16 days), north and east (int32 1e-7 deg), then
/// the slots of `slots` (up int32 mm, status uint8, HDOP uint16 0.1, satellites uint8), the
/// count of values (uint8) and each value's index (uint8) and value (int32).
void append_record(std::string& bin, const PositionSlots& slots, const TlgRecord& r);

}  // namespace sprayd::record::isoxml
