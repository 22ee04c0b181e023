#include "can/j1939.hpp"

#include <cmath>

namespace sprayd::can::j1939 {

Id parse_id(std::uint32_t id29) {
    Id id;
    id.priority = static_cast<std::uint8_t>((id29 >> 26) & 0x7);
    const std::uint32_t edp_dp = (id29 >> 24) & 0x3;
    const std::uint32_t pf = (id29 >> 16) & 0xFF;
    const std::uint32_t ps = (id29 >> 8) & 0xFF;
    id.source = static_cast<std::uint8_t>(id29 & 0xFF);
    if (pf < 240) {
        id.pgn = (edp_dp << 16) | (pf << 8);
        id.destination = static_cast<std::uint8_t>(ps);
    } else {
        id.pgn = (edp_dp << 16) | (pf << 8) | ps;
        id.destination = kGlobal;
    }
    return id;
}

std::uint32_t compose_id(const Id& id) {
    const std::uint32_t pf = (id.pgn >> 8) & 0xFF;
    const std::uint32_t ps = pf < 240 ? id.destination : (id.pgn & 0xFF);
    return (static_cast<std::uint32_t>(id.priority & 0x7) << 26) | (((id.pgn >> 16) & 0x3) << 24) |
           (pf << 16) | (ps << 8) | id.source;
}

Validity two_byte_validity(std::uint16_t raw) {
    if (raw >= 0xFF00) return Validity::not_available;
    if (raw >= 0xFE00) return Validity::error;
    if (raw > 0xFAFF) return Validity::error;  // 0xFB00-0xFDFF: reserved, not a speed
    return Validity::valid;
}

namespace {
bool extended_data(const can_frame& f) {
    return (f.can_id & CAN_EFF_FLAG) && !(f.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG));
}
std::uint16_t u16(const can_frame& f, int at) {
    return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::uint32_t u32(const can_frame& f, int at) {
    return static_cast<std::uint32_t>(f.data[at]) |
           (static_cast<std::uint32_t>(f.data[at + 1]) << 8) |
           (static_cast<std::uint32_t>(f.data[at + 2]) << 16) |
           (static_cast<std::uint32_t>(f.data[at + 3]) << 24);
}
}  // namespace

std::optional<SpeedDistance> decode_speed_distance(const can_frame& f) {
    if (!extended_data(f)) return std::nullopt;
    const Id id = parse_id(f.can_id & CAN_EFF_MASK);
    if (id.pgn != kPgnWheelBasedSpeed && id.pgn != kPgnGroundBasedSpeed &&
        id.pgn != kPgnMachineSelectedSpeed)
        return std::nullopt;
    if (f.can_dlc < 2) return std::nullopt;
    SpeedDistance m;
    m.pgn = id.pgn;
    m.source_address = id.source;
    const std::uint16_t raw = u16(f, 0);
    m.speed_validity = two_byte_validity(raw);
    if (m.speed_validity == Validity::valid) m.speed_mps = raw * 0.001;
    if (f.can_dlc >= 6) {
        const std::uint32_t d = u32(f, 2);
        m.distance_valid = d <= 0xFAFFFFFFu;
        if (m.distance_valid) m.distance_m = d * 0.001;
    }
    if (f.can_dlc >= 8) {
        m.direction = static_cast<Direction>(f.data[7] & 0x3);
        if (id.pgn == kPgnMachineSelectedSpeed) {
            const auto src = static_cast<std::uint8_t>((f.data[7] >> 2) & 0x7);
            m.speed_source = src <= 4 ? static_cast<SpeedSource>(src) : SpeedSource::not_available;
        }
    }
    return m;
}

std::optional<Ccvs> decode_ccvs(const can_frame& f) {
    if (!extended_data(f)) return std::nullopt;
    const Id id = parse_id(f.can_id & CAN_EFF_MASK);
    if (id.pgn != kPgnCcvs || f.can_dlc < 3) return std::nullopt;
    Ccvs m;
    m.source_address = id.source;
    const std::uint16_t raw = u16(f, 1);
    m.speed_validity = two_byte_validity(raw);
    if (m.speed_validity == Validity::valid) m.speed_kmh = raw / 256.0;
    return m;
}

can_frame encode_speed_distance(const SpeedDistance& m, std::uint8_t priority) {
    can_frame f{};
    Id id;
    id.priority = priority;
    id.pgn = m.pgn;
    id.source = m.source_address;
    f.can_id = compose_id(id) | CAN_EFF_FLAG;
    f.can_dlc = 8;
    std::uint16_t raw = 0xFFFF;
    if (m.speed_validity == Validity::error) raw = 0xFE00;
    if (m.speed_validity == Validity::valid)
        raw = static_cast<std::uint16_t>(
            std::lround(std::fmin(std::fmax(m.speed_mps, 0.0), 64.255) * 1000.0));
    f.data[0] = static_cast<std::uint8_t>(raw & 0xFFu);
    f.data[1] = static_cast<std::uint8_t>(raw >> 8);
    const std::uint32_t d = m.distance_valid ? static_cast<std::uint32_t>(std::llround(
                                                   std::fmin(m.distance_m, 4211081.215) * 1000.0))
                                             : 0xFFFFFFFFu;
    for (int i = 0; i < 4; ++i)
        f.data[2 + i] = static_cast<std::uint8_t>(d >> (8 * i));
    f.data[6] = 0xFF;
    std::uint8_t b8 = 0xC0 | static_cast<std::uint8_t>(m.direction);  // bits 7-8 not used here
    b8 |= static_cast<std::uint8_t>(
        (m.pgn == kPgnMachineSelectedSpeed ? static_cast<std::uint8_t>(m.speed_source) : 0x7) << 2);
    b8 |= 0x20;  // bit 6 not used: not available
    f.data[7] = b8;
    return f;
}

can_frame encode_ccvs(const Ccvs& m, std::uint8_t priority) {
    can_frame f{};
    Id id;
    id.priority = priority;
    id.pgn = kPgnCcvs;
    id.source = m.source_address;
    f.can_id = compose_id(id) | CAN_EFF_FLAG;
    f.can_dlc = 8;
    for (auto& b : f.data)
        b = 0xFF;
    std::uint16_t raw = 0xFFFF;
    if (m.speed_validity == Validity::error) raw = 0xFE00;
    if (m.speed_validity == Validity::valid)
        raw = static_cast<std::uint16_t>(
            std::lround(std::fmin(std::fmax(m.speed_kmh, 0.0), 250.996) * 256.0));
    f.data[1] = static_cast<std::uint8_t>(raw & 0xFFu);
    f.data[2] = static_cast<std::uint8_t>(raw >> 8);
    return f;
}

std::optional<double> forward_speed_kmh(const SpeedDistance& m) {
    if (m.speed_validity != Validity::valid) return std::nullopt;
    // Only a speed the tractor says is forward: reverse, error and "not available" never count.
    if (m.direction != Direction::forward) return std::nullopt;
    return m.speed_mps * 3.6;
}

std::optional<double> forward_speed_kmh(const Ccvs& m) {
    if (m.speed_validity != Validity::valid) return std::nullopt;
    return m.speed_kmh;
}

}  // namespace sprayd::can::j1939
