// sprayd given a configuration file it cannot read, as a technician types the path: with
// --check-config and when it starts, the message names the file, says what is wrong with it
// (missing, a directory, not readable) and what to do, as every other configuration error does.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "daemon_process.hpp"

using sprayd::test::make_temp_dir;
using sprayd::test::run_command;

namespace {

struct TempDir {
    std::string path = make_temp_dir();
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

struct Ran {
    int rc = -1;
    std::string out, err;
};

Ran run_sprayd(const std::string& dir, std::vector<std::string> args,
               std::vector<std::string> prefix = {}) {
    std::vector<std::string> argv = std::move(prefix);
    argv.push_back(SPRAYD_BIN_DIR "/sprayd");
    argv.insert(argv.end(), args.begin(), args.end());
    Ran r;
    r.rc = run_command(argv, &r.out, &r.err, dir);
    return r;
}

// sprayd as it would start, on the simulator in `dir`, with the configuration `file`.
Ran start_with(const std::string& dir, const std::string& file) {
    return run_sprayd(dir, {"--sim", "--no-rt", "--config", file, "--socket", dir + "/s.sock",
                            "--db", dir + "/history.db"});
}

}  // namespace

TEST(Walk2Config, AMissingFileIsNamedAsMissingWithWhatToDo) {
    TempDir t;
    const std::string file = t.path + "/sprayd.tmol";
    const std::string said =
        file +
        ": cannot read the configuration file: there is no such file: give the path of "
        "an existing sprayd.toml";
    const Ran check = run_sprayd(t.path, {"--check-config", file});
    EXPECT_EQ(check.rc, 2);  // the option's value, as cli.usage_exits_2 has it
    EXPECT_NE(check.err.find(said), std::string::npos) << check.err;
    EXPECT_EQ(check.err.find("File does not exist"), std::string::npos) << check.err;
    // Started with it: the same words, and sprayd does not run.
    const Ran start = start_with(t.path, file);
    EXPECT_EQ(start.rc, 1);
    EXPECT_NE(start.err.find(said), std::string::npos) << start.err;
    EXPECT_FALSE(std::filesystem::exists(t.path + "/s.sock"));
}

TEST(Walk2Config, ADirectoryIsNamedSoWithTheFileInIt) {
    TempDir t;
    const Ran check = run_sprayd(t.path, {"--check-config", t.path});
    EXPECT_EQ(check.rc, 2);  // the option's value, as cli.usage_exits_2 has it
    EXPECT_NE(check.err.find(t.path +
                             ": cannot read the configuration file: is a directory, not "
                             "a configuration file: give the path of the sprayd.toml in "
                             "it (for example " +
                             t.path + "/sprayd.toml)"),
              std::string::npos)
        << check.err;
    const Ran start = start_with(t.path, t.path);
    EXPECT_EQ(start.rc, 1);
    EXPECT_NE(start.err.find("is a directory, not a configuration file"), std::string::npos)
        << start.err;
}

TEST(Walk2Config, AFileSpraydMayNotReadSaysWhoMustReadIt) {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to run sprayd as another user";
    TempDir t;
    const std::string file = t.path + "/sprayd.toml";
    std::filesystem::copy_file(SPRAYD_SOURCE_DIR "/etc/sprayd.toml", file);
    ::chmod(file.c_str(), 0600);  // root's alone
    const std::vector<std::string> nobody = {"setpriv", "--reuid=65534", "--regid=65534",
                                             "--clear-groups", "--"};
    const Ran check = run_sprayd(t.path, {"--check-config", file}, nobody);
    EXPECT_EQ(check.rc, 2);  // the option's value, as cli.usage_exits_2 has it
    EXPECT_NE(check.err.find(file +
                             ": cannot read the configuration file: Permission denied: "
                             "the file must be readable by the user sprayd runs as (ls "
                             "-l " +
                             file + ")"),
              std::string::npos)
        << check.err;
    // Readable, the same file checks out.
    ::chmod(file.c_str(), 0644);
    const Ran ok = run_sprayd(t.path, {"--check-config", file}, nobody);
    EXPECT_EQ(ok.rc, 0) << ok.err;
    EXPECT_NE(ok.out.find(file + ": ok"), std::string::npos) << ok.out;
}

TEST(Walk2Config, AMissingScenarioOrReplayLogIsNamedWithWhatTheOptionTakes) {
    TempDir t;
    const std::string none = t.path + "/none.toml";
    const Ran scenario = run_sprayd(t.path, {"--sim", "--no-rt", "--scenario", none});
    EXPECT_EQ(scenario.rc, 2);
    EXPECT_NE(scenario.err.find(none + ": there is no such file: give the path of a scenario file "
                                       "(examples in /usr/share/sprayd/scenarios/)"),
              std::string::npos)
        << scenario.err;
    EXPECT_EQ(scenario.err.find("File does not exist"), std::string::npos) << scenario.err;
    const Ran replay = run_sprayd(t.path, {"--sim", "--no-rt", "--speed-replay", t.path});
    EXPECT_EQ(replay.rc, 2);
    EXPECT_NE(replay.err.find(t.path + ": is not a file: give the path of a candump -l log"),
              std::string::npos)
        << replay.err;
}
