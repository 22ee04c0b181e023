// SAE J1939 / ISO 11783 identifiers and the speed messages sprayd reads (README.md, "Where the
// speed comes from"): Wheel-based Speed and Distance (PGN 65096), Ground-based Speed and Distance
// (65097), Machine Selected Speed (61474) and Cruise Control/Vehicle Speed (65265). Pure codecs,
// both ways.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>

namespace sprayd::can::j1939 {

inline constexpr std::uint32_t kPgnWheelBasedSpeed = 65096;       // 0xFE48
inline constexpr std::uint32_t kPgnGroundBasedSpeed = 65097;      // 0xFE49
inline constexpr std::uint32_t kPgnMachineSelectedSpeed = 61474;  // 0xF022
inline constexpr std::uint32_t kPgnCcvs = 65265;                  // 0xFEF1
inline constexpr std::uint8_t kGlobal = 0xFF;

/// A 29-bit identifier taken apart.
struct Id {
    std::uint8_t priority = 6;           // 3 bits
    std::uint32_t pgn = 0;               // 18 bits: EDP, DP, PF and (PDU2 only) PS
    std::uint8_t source = 0;             // SA
    std::uint8_t destination = kGlobal;  // PDU1: PS; PDU2: global
    bool pdu1() const { return ((pgn >> 8) & 0xFF) < 240; }
};

/// Takes a 29-bit identifier apart (PDU1: PS is the destination and not part of the PGN).
Id parse_id(std::uint32_t id29);
/// Builds the 29-bit identifier (for PDU1 the destination goes into PS).
std::uint32_t compose_id(const Id& id);

/// A J1939 two-byte value: valid, error (0xFE00-0xFEFF) or not available (0xFF00-0xFFFF).
enum class Validity : std::uint8_t { valid, error, not_available };
Validity two_byte_validity(std::uint16_t raw);

enum class Direction : std::uint8_t { reverse = 0, forward = 1, error = 2, not_available = 3 };

/// MSS byte 8 bits 3-5.
enum class SpeedSource : std::uint8_t {
    wheel = 0,
    ground = 1,
    navigation = 2,
    blended = 3,
    simulated = 4,
    not_available = 7
};

/// WBSD, GBSD and MSS share this layout: bytes 1-2 speed (0.001 m/s per bit), bytes 3-6
/// distance (0.001 m per bit), byte 8 bits 1-2 direction; MSS adds the source in bits 3-5.
struct SpeedDistance {
    std::uint32_t pgn = kPgnWheelBasedSpeed;
    std::uint8_t source_address = 0;
    Validity speed_validity = Validity::not_available;
    double speed_mps = 0.0;  // when valid
    bool distance_valid = false;
    double distance_m = 0.0;
    Direction direction = Direction::not_available;
    SpeedSource speed_source = SpeedSource::not_available;  // MSS only
};

/// CCVS: bytes 2-3 wheel-based vehicle speed at 1/256 km/h per bit.
struct Ccvs {
    std::uint8_t source_address = 0;
    Validity speed_validity = Validity::not_available;
    double speed_kmh = 0.0;
};

/// Decodes one of the speed messages; nullopt for other PGNs, standard (11-bit) frames,
/// remote or error frames, and frames too short for the field.
std::optional<SpeedDistance> decode_speed_distance(const can_frame& f);
std::optional<Ccvs> decode_ccvs(const can_frame& f);

can_frame encode_speed_distance(const SpeedDistance& m, std::uint8_t priority = 3);
can_frame encode_ccvs(const Ccvs& m, std::uint8_t priority = 6);

/// The forward speed a sprayer may use, km/h: a valid speed whose direction is forward
/// (reverse, error and not available never count). CCVS has no direction field.
std::optional<double> forward_speed_kmh(const SpeedDistance& m);
std::optional<double> forward_speed_kmh(const Ccvs& m);

}  // namespace sprayd::can::j1939
