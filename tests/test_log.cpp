// The one logging path: a message is one journal line whatever text it carries.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "log.hpp"

using namespace sprayd::daemon;

namespace {
// What log::warning(msg) writes to stderr (a file here, so the journal's form: "<4>...").
std::string logged(const std::string& msg) {
    char path[] = "/tmp/sprayd-log-XXXXXX";
    const int fd = ::mkstemp(path);
    std::fflush(stderr);
    const int saved = ::dup(2);
    ::dup2(fd, 2);
    log::warning(msg);
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    ::close(fd);
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    ::unlink(path);
    return ss.str();
}
}  // namespace

TEST(Log, ANewlineInUserTextCannotForgeAJournalLine) {
    const std::string out = logged("job started: \"field 7\n<3>sprayd: alarm overpressure\"");
    EXPECT_EQ(out, "<4>job started: \"field 7\\n<3>sprayd: alarm overpressure\"\n");
}

TEST(Log, ControlCharactersAreEscaped) {
    EXPECT_EQ(log::escape("a\rb\tc\x1b[2Jd\x7f"), "a\\rb\\tc\\x1b[2Jd\\x7f");
    EXPECT_EQ(log::escape(std::string("nul\0end", 7)), "nul\\x00end");
    EXPECT_EQ(log::escape("back\\slash"), "back\\\\slash");  // so that "\n" cannot be faked
    EXPECT_EQ(log::escape("csi \xC2\x9B"
                          "31m"),
              "csi \\u009b31m");                                           // a C1 control in UTF-8
    EXPECT_EQ(log::escape("Feld Süd, 12 ° — ok"), "Feld Süd, 12 ° — ok");  // text stays text
}
