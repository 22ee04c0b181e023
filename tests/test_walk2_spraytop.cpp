// spraytop at 80x24 in tmux against the real sprayd, as a new operator reads it: an
// acknowledgement in the recent events in words, and the field view's note on where the
// area comes from whole in its column.
#include <gtest/gtest.h>

#include <string>

#include "daemon_process.hpp"
#include "sprayctl_run.hpp"
#include "tmux_session.hpp"

using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::have_tmux;
using sprayd::test::sprayctl;
using sprayd::test::Tmux;

TEST(Walk2Spraytop, AnAcknowledgementIsShownInWords) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d;
    Tmux t(d.socket(), 80, 24, "UTC");
    ASSERT_TRUE(t.shows({"sprayd 0.1.0", "recent events"}));
    // From sprayctl (spraytop's Space sends nothing without an alarm): the event comes through.
    const CliRun ack = sprayctl(d, {"ack"});
    ASSERT_EQ(ack.rc, 0) << ack.err;
    ASSERT_TRUE(t.shows({"alarms acknowledged: nothing to clear  by root"}));
    EXPECT_EQ(t.capture().find("ack []"), std::string::npos) << t.capture();
}

TEST(Walk2Spraytop, TheFieldViewSaysWhereTheAreaComesFromInItsColumn) {
    if (!have_tmux()) GTEST_SKIP() << "tmux is not installed";
    DaemonProcess d;  // the shipped configuration: no position source
    const CliRun job = sprayctl(d, {"job", "start", "North", "--field", "Achterveld 3"});
    ASSERT_EQ(job.rc, 0) << job.err;
    Tmux t(d.socket(), 80, 24, "UTC");
    ASSERT_TRUE(t.shows({"sprayd 0.1.0", "North"}));
    t.key("f");
    ASSERT_TRUE(t.shows({"coverage, north up", "position  no source"}));
    // The row under the volume, up to the map's border: the whole note.
    const std::string screen = t.capture();
    const auto at = screen.find("volume ");
    ASSERT_NE(at, std::string::npos) << screen;
    const auto next = screen.find('\n', at) + 1;
    const std::string row = screen.substr(next, screen.find('\n', next) - next);
    EXPECT_EQ(row.substr(0, 31), "           from speed x width  ") << screen;
}
