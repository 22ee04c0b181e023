// The one logging path: a message is one line whatever text it carries; stderr is the journal
// only when $JOURNAL_STREAM names it (plain "sprayd: ..." lines to a file, a pipe, a terminal).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "log.hpp"

using namespace sprayd::daemon;

namespace {
enum class Stream { unset, other_file, this_file };

// What log::warning(msg) writes to stderr when stderr is a file and $JOURNAL_STREAM is unset,
// names another file, or names this one.
std::string logged(const std::string& msg, Stream js = Stream::unset) {
    char path[] = "/tmp/sprayd-log-XXXXXX";
    const int fd = ::mkstemp(path);
    struct stat st {};
    ::fstat(fd, &st);
    if (js == Stream::other_file)
        ::setenv("JOURNAL_STREAM", (std::to_string(st.st_dev) + ":" +
                                    std::to_string(st.st_ino + 1)).c_str(), 1);
    if (js == Stream::this_file)
        ::setenv("JOURNAL_STREAM",
                 (std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino)).c_str(), 1);
    std::fflush(stderr);
    const int saved = ::dup(2);
    ::dup2(fd, 2);
    log::warning(msg, {{"SPRAYD_EVENT", "test"}});
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    ::close(fd);
    ::unsetenv("JOURNAL_STREAM");
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    ::unlink(path);
    return ss.str();
}

bool journald_listening() {
    return std::filesystem::exists("/run/systemd/journal/socket");
}
}  // namespace

TEST(Log, ANewlineInUserTextCannotForgeAJournalLine) {
    const std::string out = logged("job started: \"field 7\n<3>sprayd: alarm overpressure\"");
    EXPECT_EQ(out, "sprayd: warning: job started: \"field 7\\n<3>sprayd: alarm overpressure\"\n");
}

TEST(Log, AFileIsNotTheJournalThoughJournalStreamIsSet) {
    // systemd sets $JOURNAL_STREAM for the unit; a command started from it with stderr
    // redirected to a file inherits the variable, and its stderr is not the journal then.
    EXPECT_EQ(logged("history: x", Stream::other_file), "sprayd: warning: history: x\n");
}

TEST(Log, TheStreamJournalStreamNamesIsTheJournal) {
    const std::string out = logged("alarm overpressure: x\n<3>forged", Stream::this_file);
    if (journald_listening())
        EXPECT_EQ(out, "") << "a native entry, not a line on the stream";
    else  // no journald to take a native entry: the stream's own priority prefix
        EXPECT_EQ(out, "<4>alarm overpressure: x\\n<3>forged\n");
}

TEST(Log, APipeIsNotTheJournal) {
    int p[2];
    ASSERT_EQ(::pipe(p), 0);
    std::fflush(stderr);
    const int saved = ::dup(2);
    ::dup2(p[1], 2);
    log::notice("mode manual by root");
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    ::close(p[1]);
    char buf[256] = {};
    const ssize_t n = ::read(p[0], buf, sizeof buf - 1);
    ::close(p[0]);
    ASSERT_GT(n, 0);
    EXPECT_EQ(std::string(buf, static_cast<std::size_t>(n)), "sprayd: mode manual by root\n");
}

TEST(Log, JournalStreamIsDeviceColonInodeExactly) {
    EXPECT_TRUE(log::journal_stream_is("2049:131075", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("2049:131076", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("2050:131075", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is(nullptr, 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("2049:", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is(":131075", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("2049:131075x", 2049, 131075));
    EXPECT_FALSE(log::journal_stream_is("2049 131075", 2049, 131075));
}

TEST(Log, AJournalEntryHasPriorityMessageAndTheCallersFields) {
    const auto e = log::journal_entry(4, "alarm overpressure: above 7 bar\nx",
                                      {{"SPRAYD_EVENT", "alarm"},
                                       {"SPRAYD_ALARM", "overpressure"},
                                       {"SPRAYD_JOB", "Feld\nSüd"},
                                       {"_PID", "1"},            // trusted fields are journald's
                                       {"sprayd_lower", "x"},    // not in journald's alphabet
                                       {"", "x"}});
    const std::vector<std::string> want{"PRIORITY=4",
                                        "SYSLOG_IDENTIFIER=sprayd",
                                        "MESSAGE=alarm overpressure: above 7 bar\\nx",
                                        "SPRAYD_EVENT=alarm",
                                        "SPRAYD_ALARM=overpressure",
                                        "SPRAYD_JOB=Feld\nSüd"};
    EXPECT_EQ(e, want);
}

TEST(Log, ParseLevel) {
    EXPECT_EQ(log::parse_level("warning"), 4);
    EXPECT_EQ(log::parse_level("info"), 6);
    EXPECT_EQ(log::parse_level("debug"), std::nullopt);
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
