// The sprayer's own CAN frames: the pressure transducer's reading in, the motor driver's
// voltage and the section valves out. Identifiers, byte layout and scaling come from the
// configuration ([can] in sprayd.toml); these are the pure codecs.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>
#include <string>

namespace sprayd::can {

struct PlantFrameLayout {
    std::string interface = "can0";
    std::uint32_t pressure_id = 0x18FF1080;  // transducer frame
    bool pressure_extended = true;           // 29-bit identifier
    int pressure_byte = 0;                   // first byte of the value
    int pressure_length = 2;                 // 1, 2 or 4 bytes
    bool pressure_signed = false;
    bool pressure_big_endian = false;
    double pressure_scale_bar = 0.001;  // bar per bit
    double pressure_offset_bar = 0.0;
    std::uint32_t motor_id = 0x18FF1180;  // motor driver: int16 little-endian in bytes 0-1
    bool motor_extended = true;
    double motor_scale_v = 0.001;            // volts per bit
    std::uint32_t sections_id = 0x18FF1280;  // section valves: uint32 mask in bytes 0-3; 0 = none
    bool sections_extended = true;
};

/// The identifier as it appears in can_frame::can_id (with CAN_EFF_FLAG for 29 bits).
canid_t wire_id(std::uint32_t id, bool extended);
/// Whether `f` is the frame with that identifier (data frame, same width).
bool matches(const can_frame& f, std::uint32_t id, bool extended);

/// The pressure in Pa from a transducer frame; nullopt if it is not one or is too short.
std::optional<double> decode_pressure(const can_frame& f, const PlantFrameLayout& l);
/// A transducer frame for `pressure_pa` (for test peers and simulators).
can_frame encode_pressure(double pressure_pa, const PlantFrameLayout& l);

/// The motor driver frame for `voltage_v` (saturated to the int16 range).
can_frame encode_motor(double voltage_v, const PlantFrameLayout& l);
std::optional<double> decode_motor(const can_frame& f, const PlantFrameLayout& l);

can_frame encode_sections(std::uint32_t mask, const PlantFrameLayout& l);
std::optional<std::uint32_t> decode_sections(const can_frame& f, const PlantFrameLayout& l);

}  // namespace sprayd::can
