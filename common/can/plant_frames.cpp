#include "can/plant_frames.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace sprayd::can {

canid_t wire_id(std::uint32_t id, bool extended) {
    return extended ? ((id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (id & CAN_SFF_MASK);
}

bool matches(const can_frame& f, std::uint32_t id, bool extended) {
    if (f.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) return false;
    const bool eff = (f.can_id & CAN_EFF_FLAG) != 0;
    if (eff != extended) return false;
    return (f.can_id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK)) == id;
}

namespace {
std::uint32_t read_uint(const std::uint8_t* p, int n, bool big_endian) {
    std::uint32_t v = 0;
    for (int i = 0; i < n; ++i) {
        const int k = big_endian ? i : n - 1 - i;
        v = (v << 8) | p[k];
    }
    return v;
}
void write_uint(std::uint8_t* p, int n, bool big_endian, std::uint32_t v) {
    for (int i = 0; i < n; ++i) {
        const int k = big_endian ? n - 1 - i : i;
        p[k] = static_cast<std::uint8_t>(v & 0xFFu);
        v >>= 8;
    }
}
}  // namespace

std::optional<double> decode_pressure(const can_frame& f, const PlantFrameLayout& l) {
    if (!matches(f, l.pressure_id, l.pressure_extended)) return std::nullopt;
    if (f.can_dlc < l.pressure_byte + l.pressure_length) return std::nullopt;
    const std::uint32_t raw =
        read_uint(f.data + l.pressure_byte, l.pressure_length, l.pressure_big_endian);
    double v = static_cast<double>(raw);
    if (l.pressure_signed && l.pressure_length < 4) {
        const std::uint32_t sign = 1u << (8 * l.pressure_length - 1);
        if (raw & sign) v -= static_cast<double>(sign) * 2.0;
    } else if (l.pressure_signed) {
        v = static_cast<double>(static_cast<std::int32_t>(raw));
    }
    return (v * l.pressure_scale_bar + l.pressure_offset_bar) * 1e5;
}

can_frame encode_pressure(double pressure_pa, const PlantFrameLayout& l) {
    can_frame f{};
    f.can_id = wire_id(l.pressure_id, l.pressure_extended);
    f.can_dlc = 8;
    const double bits =
        std::round((pressure_pa * 1e-5 - l.pressure_offset_bar) / l.pressure_scale_bar);
    const int n = l.pressure_length;
    const double hi =
        l.pressure_signed ? std::ldexp(1.0, 8 * n - 1) - 1.0 : std::ldexp(1.0, 8 * n) - 1.0;
    const double lo = l.pressure_signed ? -std::ldexp(1.0, 8 * n - 1) : 0.0;
    const auto v = static_cast<std::int64_t>(std::clamp(bits, lo, hi));
    write_uint(f.data + l.pressure_byte, n, l.pressure_big_endian,
               static_cast<std::uint32_t>(static_cast<std::uint64_t>(v) & 0xFFFFFFFFu));
    return f;
}

can_frame encode_motor(double voltage_v, const PlantFrameLayout& l) {
    can_frame f{};
    f.can_id = wire_id(l.motor_id, l.motor_extended);
    f.can_dlc = 2;
    const double bits = std::clamp(std::round(voltage_v / l.motor_scale_v), -32768.0, 32767.0);
    const auto v = static_cast<std::int16_t>(bits);
    write_uint(f.data, 2, false, static_cast<std::uint16_t>(v));
    return f;
}

std::optional<double> decode_motor(const can_frame& f, const PlantFrameLayout& l) {
    if (!matches(f, l.motor_id, l.motor_extended) || f.can_dlc < 2) return std::nullopt;
    const auto raw = static_cast<std::uint16_t>(read_uint(f.data, 2, false));
    return static_cast<double>(static_cast<std::int16_t>(raw)) * l.motor_scale_v;
}

can_frame encode_sections(std::uint32_t mask, const PlantFrameLayout& l) {
    can_frame f{};
    f.can_id = wire_id(l.sections_id, l.sections_extended);
    f.can_dlc = 4;
    write_uint(f.data, 4, false, mask);
    return f;
}

std::optional<std::uint32_t> decode_sections(const can_frame& f, const PlantFrameLayout& l) {
    if (!matches(f, l.sections_id, l.sections_extended) || f.can_dlc < 4) return std::nullopt;
    return read_uint(f.data, 4, false);
}

}  // namespace sprayd::can
