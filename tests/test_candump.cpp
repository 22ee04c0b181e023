#include <gtest/gtest.h>

#include "can/candump.hpp"
#include "can/j1939.hpp"

using namespace sprayd::can;

TEST(Candump, ParsesAnExtendedFrame) {
    const auto f = parse_candump_line("(1700000000.123456) can0 0CFE4880#B80B87D61200FFFD\n");
    ASSERT_TRUE(f);
    EXPECT_DOUBLE_EQ(f->t_s, 1700000000.123456);
    EXPECT_EQ(f->interface, "can0");
    EXPECT_EQ(f->frame.can_id, 0x0CFE4880u | CAN_EFF_FLAG);
    EXPECT_EQ(f->frame.can_dlc, 8);
    const auto m = j1939::decode_speed_distance(f->frame);
    ASSERT_TRUE(m);
    EXPECT_DOUBLE_EQ(m->speed_mps, 3.0);
    EXPECT_EQ(format_candump_line(*f), "(1700000000.123456) can0 0CFE4880#B80B87D61200FFFD");
}

TEST(Candump, StandardShortAndRemoteFrames) {
    const auto s = parse_candump_line("(1.5) vcan0 123#DEAD");
    ASSERT_TRUE(s);
    EXPECT_EQ(s->frame.can_id, 0x123u);
    EXPECT_EQ(s->frame.can_dlc, 2);
    EXPECT_EQ(s->frame.data[1], 0xAD);
    const auto r = parse_candump_line("(2.0) can0 18FEF100#R");
    ASSERT_TRUE(r);
    EXPECT_TRUE(r->frame.can_id & CAN_RTR_FLAG);
    const auto e = parse_candump_line("(2.0) can0 18FEF100#");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->frame.can_dlc, 0);
}

TEST(Candump, BadLinesSayWhy) {
    std::string why;
    EXPECT_FALSE(parse_candump_line("can0 123#00", &why));
    EXPECT_NE(why.find("timestamp"), std::string::npos);
    EXPECT_FALSE(parse_candump_line("(1.0) can0 12345#00", &why));
    EXPECT_NE(why.find("3 (11-bit) or 8"), std::string::npos);
    EXPECT_FALSE(parse_candump_line("(1.0) can0 123#0", &why));
    EXPECT_FALSE(parse_candump_line("(1.0) can0 123#00112233445566778899", &why));
    EXPECT_FALSE(parse_candump_line("(x) can0 123#00", &why));
    EXPECT_FALSE(parse_candump_line("(1.0) can0 12G#00", &why));
}

// An interface name longer than the line buffer once was: the line must still be whole (it
// used to be cut short and padded with what lay beyond the buffer).
TEST(Candump, LongInterfaceNamesAndTimestampsFormatWhole) {
    const std::string name(200, 'i');
    const std::string line = "(1700000000.123456) " + name + " 18FE4803#AE08000000000000";
    const auto f = parse_candump_line(line);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->interface, name);
    EXPECT_EQ(format_candump_line(*f), line);

    LoggedFrame big;
    big.t_s = 1e300;
    big.interface = "can0";
    big.frame.can_id = 0x123;
    const std::string s = format_candump_line(big);
    EXPECT_EQ(s.substr(0, 2), "(1");
    const std::string tail = ".000000) can0 123#";
    ASSERT_GT(s.size(), 300u);
    EXPECT_EQ(s.substr(s.size() - tail.size()), tail);
    const auto back = parse_candump_line(s);
    ASSERT_TRUE(back);
    EXPECT_DOUBLE_EQ(back->t_s, 1e300);
}

TEST(Candump, RemoteFramesFormatAsCandumpWritesThem) {
    const auto r = parse_candump_line("(2.000000) can0 18FEF100#R");
    ASSERT_TRUE(r);
    EXPECT_EQ(format_candump_line(*r), "(2.000000) can0 18FEF100#R");
}

// Found by fuzzing: the interface name was written with %s, so a NUL in it cut the line.
TEST(Candump, AnInterfaceNameWithANulFormatsWhole) {
    const std::string line = std::string("(1.500000) vcan0\0x", 18) + " 214#DEAD";
    const auto f = parse_candump_line(line);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->interface.size(), 7u);
    EXPECT_EQ(format_candump_line(*f), line);
}
