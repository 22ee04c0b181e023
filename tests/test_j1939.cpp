// J1939 identifiers and speed messages, against byte vectors worked out by hand from the
// layouts of README.md, "Where the speed comes from".
#include <gtest/gtest.h>

#include "can/j1939.hpp"

using namespace sprayd::can::j1939;

namespace {
can_frame frame(std::uint32_t id29, std::initializer_list<std::uint8_t> bytes) {
    can_frame f{};
    f.can_id = id29 | CAN_EFF_FLAG;
    f.can_dlc = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (auto b : bytes)
        f.data[i++] = b;
    return f;
}
}  // namespace

TEST(J1939, Pdu2IdentifierCarriesTheGroupExtension) {
    // 0x18FEF100: priority 6, DP 0, PF 0xFE (>= 240: PDU2), PS 0xF1, SA 0x00 -> PGN 65265 (CCVS).
    const Id id = parse_id(0x18FEF100);
    EXPECT_EQ(id.priority, 6);
    EXPECT_EQ(id.pgn, 65265u);
    EXPECT_EQ(id.source, 0x00);
    EXPECT_EQ(id.destination, kGlobal);
    EXPECT_FALSE(id.pdu1());
    EXPECT_EQ(compose_id(id), 0x18FEF100u);
    // WBSD from the tractor ECU 0x80 at priority 3: 0x0CFE4880.
    const Id w = parse_id(0x0CFE4880);
    EXPECT_EQ(w.pgn, kPgnWheelBasedSpeed);
    EXPECT_EQ(w.priority, 3);
    EXPECT_EQ(w.source, 0x80);
}

TEST(J1939, Pdu1IdentifierCarriesTheDestination) {
    // 0x18EA2680: PF 0xEA (< 240: PDU1), PS 0x26 is the destination; PGN 59904 (request).
    const Id id = parse_id(0x18EA2680);
    EXPECT_TRUE(id.pdu1());
    EXPECT_EQ(id.pgn, 0xEA00u);
    EXPECT_EQ(id.destination, 0x26);
    EXPECT_EQ(id.source, 0x80);
    EXPECT_EQ(compose_id(id), 0x18EA2680u);
    // Machine Selected Speed, PGN 61474 = 0xF022: PF 0xF0 is PDU2.
    EXPECT_FALSE(parse_id(0x0CF02280).pdu1());
    EXPECT_EQ(parse_id(0x0CF02280).pgn, kPgnMachineSelectedSpeed);
    // The data page bit: PGN 0x1FE48 would be DP 1.
    EXPECT_EQ(parse_id(0x0DFE4880).pgn, 0x1FE48u);
}

TEST(J1939, WheelBasedSpeedForward) {
    // 3.000 m/s = 3000 = 0x0BB8; 1234.567 m = 1234567 = 0x0012D687; byte 8 = 0xFD: direction
    // bits 1-2 = 01 (forward), the rest not available.
    const auto m =
        decode_speed_distance(frame(0x0CFE4880, {0xB8, 0x0B, 0x87, 0xD6, 0x12, 0x00, 0xFF, 0xFD}));
    ASSERT_TRUE(m);
    EXPECT_EQ(m->pgn, kPgnWheelBasedSpeed);
    EXPECT_EQ(m->source_address, 0x80);
    EXPECT_EQ(m->speed_validity, Validity::valid);
    EXPECT_DOUBLE_EQ(m->speed_mps, 3.0);
    EXPECT_TRUE(m->distance_valid);
    EXPECT_NEAR(m->distance_m, 1234.567, 1e-9);
    EXPECT_EQ(m->direction, Direction::forward);
    EXPECT_NEAR(*forward_speed_kmh(*m), 10.8, 1e-9);
    // Encoding the decoded message gives the same bytes back.
    const can_frame again = encode_speed_distance(*m);
    EXPECT_EQ(again.can_id, 0x0CFE4880u | CAN_EFF_FLAG);
    const std::uint8_t want[8] = {0xB8, 0x0B, 0x87, 0xD6, 0x12, 0x00, 0xFF, 0xFD};
    for (int i = 0; i < 8; ++i)
        EXPECT_EQ(again.data[i], want[i]) << i;
}

TEST(J1939, ReverseIsNeverForwardSpeed) {
    const auto m = decode_speed_distance(
        frame(0x0CFE4980, {0xB8, 0x0B, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC}));  // GBSD, reverse
    ASSERT_TRUE(m);
    EXPECT_EQ(m->pgn, kPgnGroundBasedSpeed);
    EXPECT_EQ(m->direction, Direction::reverse);
    EXPECT_FALSE(m->distance_valid);  // 0xFFFFFFFF
    EXPECT_FALSE(forward_speed_kmh(*m).has_value());
    // Direction "not available" (11) and "error" (10) do not count either.
    EXPECT_FALSE(forward_speed_kmh(*decode_speed_distance(
                                       frame(0x0CFE4980, {0xB8, 0x0B, 0, 0, 0, 0, 0xFF, 0xFF})))
                     .has_value());
    EXPECT_FALSE(forward_speed_kmh(*decode_speed_distance(
                                       frame(0x0CFE4980, {0xB8, 0x0B, 0, 0, 0, 0, 0xFF, 0xFE})))
                     .has_value());
}

TEST(J1939, NotAvailableErrorAndTheMaximum) {
    auto speed = [](std::uint8_t lo, std::uint8_t hi) {
        return *decode_speed_distance(frame(0x0CFE4880, {lo, hi, 0, 0, 0, 0, 0xFF, 0xFD}));
    };
    EXPECT_EQ(speed(0xFF, 0xFF).speed_validity, Validity::not_available);  // 0xFFFF
    EXPECT_EQ(speed(0x00, 0xFF).speed_validity, Validity::not_available);  // 0xFF00
    EXPECT_EQ(speed(0x00, 0xFE).speed_validity, Validity::error);          // 0xFE00
    EXPECT_EQ(speed(0xFF, 0xFE).speed_validity, Validity::error);          // 0xFEFF
    const auto top = speed(0xFF, 0xFA);                                    // 0xFAFF
    EXPECT_EQ(top.speed_validity, Validity::valid);
    EXPECT_DOUBLE_EQ(top.speed_mps, 64.255);
    EXPECT_FALSE(forward_speed_kmh(speed(0xFF, 0xFF)).has_value());
}

TEST(J1939, MachineSelectedSpeedSource) {
    // byte 8 = 0xE9 = 111 010 01: direction forward, source 010 = navigation.
    const auto m = decode_speed_distance(
        frame(0x0CF02280, {0x10, 0x27, 0, 0, 0, 0, 0xFF, 0xE9}));  // 10.000 m/s
    ASSERT_TRUE(m);
    EXPECT_EQ(m->pgn, kPgnMachineSelectedSpeed);
    EXPECT_EQ(m->speed_source, SpeedSource::navigation);
    EXPECT_DOUBLE_EQ(m->speed_mps, 10.0);
    SpeedDistance e = *m;
    e.speed_source = SpeedSource::simulated;
    EXPECT_EQ((encode_speed_distance(e).data[7] >> 2) & 0x7, 4);
}

TEST(J1939, ShortFramesDecodeWhatTheyHold) {
    // DLC 2: the speed, no distance, no direction (so not usable as forward speed).
    const auto two = decode_speed_distance(frame(0x0CFE4880, {0xB8, 0x0B}));
    ASSERT_TRUE(two);
    EXPECT_DOUBLE_EQ(two->speed_mps, 3.0);
    EXPECT_FALSE(two->distance_valid);
    EXPECT_EQ(two->direction, Direction::not_available);
    // DLC 6: distance too.
    const auto six = decode_speed_distance(frame(0x0CFE4880, {0xB8, 0x0B, 0xE8, 0x03, 0, 0}));
    ASSERT_TRUE(six);
    EXPECT_NEAR(six->distance_m, 1.0, 1e-12);
    // DLC 1: not even the speed.
    EXPECT_FALSE(decode_speed_distance(frame(0x0CFE4880, {0xB8})).has_value());
}

TEST(J1939, CcvsAt1Over256KmhPerBit) {
    // 10 km/h = 2560 = 0x0A00 in bytes 2-3.
    const auto m = decode_ccvs(frame(0x18FEF100, {0xFF, 0x00, 0x0A, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
    ASSERT_TRUE(m);
    EXPECT_DOUBLE_EQ(m->speed_kmh, 10.0);
    EXPECT_DOUBLE_EQ(*forward_speed_kmh(*m), 10.0);
    EXPECT_EQ(decode_ccvs(frame(0x18FEF100, {0xFF, 0xFF, 0xFF})).value().speed_validity,
              Validity::not_available);
    EXPECT_FALSE(decode_ccvs(frame(0x18FEF100, {0xFF, 0x00})).has_value());  // too short
    Ccvs c;
    c.speed_validity = Validity::valid;
    c.speed_kmh = 12.5;
    const can_frame f = encode_ccvs(c);
    EXPECT_EQ(f.data[1], 0x80);  // 3200 = 0x0C80
    EXPECT_EQ(f.data[2], 0x0C);
}

TEST(J1939, OtherFramesAreNotSpeed) {
    can_frame sff{};
    sff.can_id = 0x123;  // 11-bit
    sff.can_dlc = 8;
    EXPECT_FALSE(decode_speed_distance(sff).has_value());
    EXPECT_FALSE(decode_ccvs(sff).has_value());
    can_frame rtr = frame(0x0CFE4880, {0xB8, 0x0B, 0, 0, 0, 0, 0xFF, 0xFD});
    rtr.can_id |= CAN_RTR_FLAG;
    EXPECT_FALSE(decode_speed_distance(rtr).has_value());
    EXPECT_FALSE(decode_speed_distance(frame(0x18FEF100, {0, 0, 0, 0, 0, 0, 0, 0})).has_value());
    EXPECT_FALSE(decode_ccvs(frame(0x0CFE4880, {0, 0, 0, 0, 0, 0, 0, 0})).has_value());
}
