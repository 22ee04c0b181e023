// A technician's mistakes in sprayd.toml, as `sprayd --check-config` reports them: each problem
// names the file and line, the key, what the file gives and what is allowed; a misspelt key
// gets the nearest known one.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "daemon_process.hpp"

using sprayd::test::make_temp_dir;
using sprayd::test::run_command;

namespace {

struct Checked {
    int rc = -1;
    std::string err;
    std::string file;
    int line = 0;  // of the changed key in the file
};

// The shipped etc/sprayd.toml with the line that starts with `from` replaced by `to`, checked.
Checked check_with(const std::string& dir, const std::string& from, const std::string& to) {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::ostringstream out;
    std::string text;
    Checked c;
    int n = 0;
    while (std::getline(in, text)) {
        ++n;
        if (c.line == 0 && text.rfind(from, 0) == 0) {
            text = to;
            c.line = n;
        }
        out << text << "\n";
    }
    c.file = dir + "/sprayd.toml";
    std::ofstream(c.file) << out.str();
    std::string ignored;
    c.rc = run_command({SPRAYD_BIN_DIR "/sprayd", "--check-config", c.file}, &ignored, &c.err, dir);
    return c;
}

struct TempDir {
    std::string path = make_temp_dir();
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

}  // namespace

TEST(WalkConfig, AMisspeltKeyIsNamedWithItsLineAndTheNearestKnownKey) {
    TempDir t;
    const Checked c = check_with(t.path, "max_bar = 5.0", "max_barr = 5.0");
    ASSERT_GT(c.line, 0);
    EXPECT_EQ(c.rc, 1);
    EXPECT_NE(c.err.find(c.file + ":" + std::to_string(c.line) +
                         ": regulation.max_barr is not a known key here; did you mean max_bar?"),
              std::string::npos)
        << c.err;
}

TEST(WalkConfig, AWrongTypeSaysWhatTheFileGivesAndWhatIsAllowed) {
    TempDir t;
    const Checked c = check_with(t.path, "max_bar = 5.0", "max_bar = \"five\"");
    EXPECT_EQ(c.rc, 1);
    EXPECT_NE(c.err.find(c.file + ":" + std::to_string(c.line) +
                         ": regulation.max_bar is \"five\" (text); must be a number between 0.1 "
                         "and 20 bar"),
              std::string::npos)
        << c.err;
    const Checked flag = check_with(t.path, "max_bar = 5.0", "max_bar = true");
    EXPECT_NE(flag.err.find("regulation.max_bar is true; must be a number"), std::string::npos)
        << flag.err;
}

TEST(WalkConfig, AnOutOfRangeValueIsNamedWithItsLine) {
    TempDir t;
    const Checked c = check_with(t.path, "max_bar = 5.0", "max_bar = 500");
    EXPECT_EQ(c.rc, 1);
    EXPECT_NE(c.err.find(c.file + ":" + std::to_string(c.line) +
                         ": regulation.max_bar is 500; must be between 0.1 and 20 bar"),
              std::string::npos)
        << c.err;
}
